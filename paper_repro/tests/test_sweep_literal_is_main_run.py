"""The sweep's literal reading is the main run (issue 8: a reading is the same code as `run`).

Bitwise, through the same pipeline worker: the 1-DOF Fig. 10 runs (inverse convention, ideal
steps: the main run's primary variant) under the literal reading, and the 6-DOF press under the
literal reading with ``event_shape = ramp_0.2`` -- the main run's press ramps its events over
0.2 s (``fig10.RAMP``), which is that declared option, not the literal ideal step.  Before this
test the sweep's literal AVIC used another damping floor and per-step rates than the main run
(1-DOF Fig. 10a AVIC peak 23.87 N against 19.08 N); space.toml's avic_start / rate_unit now map
the literal options to the main run's RNNParams defaults.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from paper_repro import calibration
from paper_repro.pipeline import _worker
from paper_repro.sweep import best_run
from paper_repro.sweep.space import load_space


@pytest.mark.parametrize("job, deviation", [(("fig10", "force1d", "inverse"), {}),
                                            (("fig10", "reference", "press"), {"event_shape": "ramp_0.2"})],
                         ids=["force1d", "press"])
def test_literal_reading_is_the_main_run(tmp_path, job, deviation):
    space, cal = load_space(), calibration.load()
    (planned,), app = best_run.plan_reading([job], space.literal().replace(**deviation), cal, space)
    assert all(r["applied"] for r in app)
    main, via = tmp_path / "main", tmp_path / "via"
    main.mkdir()
    via.mkdir()
    r0 = _worker((*job, str(main), cal, None))
    r1 = _worker((*planned[:3], str(via), cal, None, planned[3]))
    assert r0["error"] is None and r1["error"] is None
    common = sorted({p.name for p in main.iterdir()} & {p.name for p in via.iterdir()})
    assert len(common) >= 5, common  # fig10a-d + the steady-state trace at least
    for n in common:
        a, b = pd.read_parquet(main / n), pd.read_parquet(via / n)
        assert list(a.columns) == list(b.columns), n
        for c in a.columns:
            if "latency" in c:  # wall-clock
                continue
            assert np.array_equal(a[c].to_numpy(), b[c].to_numpy(), equal_nan=True), (n, c)
