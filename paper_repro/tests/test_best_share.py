"""run --reading stores only the traces that differ from the literal run (issue 8 item 10: keep results/ small)."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd

from paper_repro.sweep.best_run import share_traces


def test_identical_traces_are_shared_and_the_others_kept(tmp_path):
    lit, run = tmp_path / "traces", tmp_path / "best" / "traces"
    lit.mkdir()
    run.mkdir(parents=True)
    t = np.arange(5) * 1e-3
    same = pd.DataFrame({"t": t, "f": np.sin(t)})
    same.to_parquet(lit / "a.parquet")
    same.to_parquet(run / "a.parquet")
    pd.DataFrame({"t": t, "f": np.sin(t)}).to_parquet(lit / "b.parquet")
    pd.DataFrame({"t": t, "f": np.sin(t) + 1e-16 * (t > 2e-3)}).to_parquet(run / "b.parquet")  # one ulp-ish
    lat = pd.DataFrame({"t": t, "step_ms": np.ones(5)})
    lat.to_parquet(lit / "latency_x.parquet")
    lat.to_parquet(run / "latency_x.parquet")  # wall-clock: always kept
    pd.DataFrame({"t": t}).to_parquet(run / "only_here.parquet")
    names = share_traces(run, lit)
    assert names == ["a.parquet"]
    assert sorted(p.name for p in run.glob("*.parquet")) == ["b.parquet", "latency_x.parquet", "only_here.parquet"]
    assert json.loads((run / "SHARED.json").read_text())["names"] == ["a.parquet"]
