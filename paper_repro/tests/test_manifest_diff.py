"""The manifest of promised outputs, the report links, trace storage and ``paper_repro diff`` (issue 22)."""
from __future__ import annotations

import csv
import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from paper_repro import diff, manifest, trace_store

RESULTS = Path(os.environ.get("HFPC_RESULTS", Path(__file__).resolve().parents[2] / "results"))


def _committed_has_manifest_outputs() -> bool:
    return (RESULTS / "run.json").is_file()


@pytest.mark.skipif(not _committed_has_manifest_outputs(), reason="no results folder")
def test_committed_results_hold_every_promised_output():
    assert manifest.check(RESULTS) == []


@pytest.mark.skipif(not _committed_has_manifest_outputs(), reason="no results folder")
def test_every_relative_link_of_every_md_under_results_resolves():
    assert manifest.broken_links(RESULTS) == []


@pytest.mark.skipif(not _committed_has_manifest_outputs(), reason="no results folder")
def test_deleting_one_promised_output_fails_the_check_by_name(tmp_path):
    copy = tmp_path / "r"
    shutil.copytree(RESULTS, copy, ignore=shutil.ignore_patterns("best", "profiles", "sweep"))
    assert manifest.check(copy) == []
    (copy / "figures" / "fig8.png").unlink()
    victim = sorted((copy / "traces").glob("grinding_avic_*.parquet"))[0]
    victim.unlink()
    miss = manifest.check(copy)
    assert ("fig8_9", "figures/fig8.png") in miss
    assert any(m == "grinding" and victim.stem in out for m, out in miss)
    with pytest.raises(manifest.MissingOutput, match=r"figures/fig8.png \(scenario 'fig8_9'\)"):
        manifest.require(copy)


def test_broken_link_is_found(tmp_path):
    (tmp_path / "a.md").write_text("[ok](a.md) [bad](traces/none.parquet) [web](https://x.org) [anchor](#h)\n")
    assert manifest.broken_links(tmp_path) == [("a.md", "traces/none.parquet")]


def test_trace_store_roundtrip_stride_float32_provenance_and_delta(tmp_path):
    t = np.arange(1000) * 1e-3
    ref = pd.DataFrame({"t": t, "x": np.sin(t) * 25.0, "y": np.cos(3 * t)})
    eng = ref.assign(x=ref["x"] + 1e-12 * np.arange(1000), y=ref["y"] - 3e-13)
    from paper_repro.scenarios.context import RunContext

    meta = trace_store.provenance("grinding", "mujoco@native", "grinding", RunContext(cal={}), "rid")
    a = trace_store.write(ref, tmp_path / "g_reference.parquet", meta, every=2)
    b = trace_store.write(eng, tmp_path / "g_mujoco.parquet", meta, every=2)
    assert len(a) == 500 and a["t"].dtype == np.float64 and a["x"].dtype == np.float64
    pd.testing.assert_frame_equal(a, trace_store.as_stored(ref, 2))  # what the sweep measures = what is stored
    md = trace_store.metadata(tmp_path / "g_mujoco.parquet")
    assert md["every"] == "2" and float(md["stored_rate_hz"]) == pytest.approx(500.0)
    assert md["plant"] == "mujoco" and md["profile"] == "native" and md["reading"] == "rid" and "Seeds(" in md["seed"]
    assert md["code_version"] and md["job"] == "grinding/mujoco@native/grinding"
    size = (tmp_path / "g_mujoco.parquet").stat().st_size
    assert trace_store.delta_pass(tmp_path, ["mujoco"]) == ["g_mujoco.parquet"]
    assert (tmp_path / "g_mujoco.parquet").stat().st_size < size
    back = trace_store.read(tmp_path / "g_mujoco.parquet")
    pd.testing.assert_frame_equal(back, b)  # exact decoding


def _rows(**over):
    base = [{"claim_id": "fig3.fal.continuous", "backend": "model", "variant": "primary", "measured": "0.5",
             "verdict": "reproduced"},
            {"claim_id": "abstract.force_error", "backend": "reference", "variant": "primary", "measured": "0.8",
             "verdict": "reproduced"}]
    return [{**r, **over.get(r["claim_id"], {})} for r in base]


def test_diff_value_drift_beyond_tolerance_and_round_off():
    a = _rows()
    assert diff.diff_rows(a, _rows(**{"abstract.force_error": {"measured": repr(0.8 * (1 + 1e-7))}})) == []
    ch = diff.diff_rows(a, _rows(**{"abstract.force_error": {"measured": "0.81"}}))
    assert [(c.what, c.key) for c in ch] == [("value", "abstract.force_error/reference/primary")]


def test_diff_missing_row_extra_row_and_verdict_flip():
    a = _rows()
    ch = diff.diff_rows(a, a[:1])
    assert [(c.what, c.key) for c in ch] == [("only-in-a", "abstract.force_error/reference/primary")]
    extra = {**a[0], "backend": "dart"}
    ch = diff.diff_rows(a, a + [extra])
    assert [(c.what, c.key) for c in ch] == [("only-in-b", "fig3.fal.continuous/dart/primary")]
    ch = diff.diff_rows(a, _rows(**{"fig3.fal.continuous": {"verdict": "deviates"}}))
    assert [(c.what, c.a, c.b) for c in ch] == [("verdict", "reproduced", "deviates")]


def _write(folder: Path, rows):
    folder.mkdir(parents=True)
    with open(folder / "claims.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def test_diff_cli_exit_status_table_and_csv(tmp_path, capsys):
    from paper_repro.cli import main

    _write(tmp_path / "a", _rows())
    _write(tmp_path / "b", _rows())
    assert main(["diff", str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    _write(tmp_path / "c", _rows(**{"fig3.fal.continuous": {"verdict": "deviates"}}))
    assert main(["diff", str(tmp_path / "a"), str(tmp_path / "c"), "--csv", str(tmp_path / "d.csv")]) == 1
    out = capsys.readouterr().out
    assert "| verdict | fig3.fal.continuous/model/primary | reproduced | deviates |" in out
    assert "1 verdict difference(s)" in out
    assert list(csv.DictReader(open(tmp_path / "d.csv")))[0]["what"] == "verdict"


def test_diff_reports_provenance_first(tmp_path):
    for name, cv in (("a", "v1"), ("b", "v2")):
        _write(tmp_path / name, _rows())
        (tmp_path / name / "traces").mkdir()
        trace_store.write(pd.DataFrame({"t": [0.0, 1.0], "x": [1.0, 2.0]}), tmp_path / name / "traces" / "x.parquet",
                          {"code_version": cv})
    ch = diff.diff_folders(tmp_path / "a", tmp_path / "b")
    assert [(c.what, c.a, c.b) for c in ch] == [("provenance", "v1", "v2")]


def test_sweep_diff_compares_both_tables(tmp_path):
    for name, verdict in (("a", "reproduced-literal"), ("b", "deviates-everywhere")):
        sw = tmp_path / name / "sweep"
        sw.mkdir(parents=True)
        (sw / "claims_by_reading.csv").write_text("reading_id,claim_id,backend,variant,measured,verdict,job\n"
                                                  "r1,abstract.force_error,reference,primary,0.8,reproduced,g\n")
        (sw / "robust.csv").write_text(f"claim_id,backend,robust_verdict\nabstract.force_error,reference,{verdict}\n")
    ch = diff.diff_sweeps(tmp_path / "a", tmp_path / "b")
    assert [(c.what, c.key) for c in ch] == [("verdict", "robust.csv:abstract.force_error/reference")]


def test_sweep_check_compares_with_the_baseline_read_before_the_sweep(tmp_path, monkeypatch, capsys):
    """``sweep --check``: the baseline tables are copied before the sweep (which may replace them), then diffed."""
    from paper_repro.cli import main
    from paper_repro.sweep import run as sweep_run

    def tables(folder, verdict):
        sw = folder / "sweep"
        sw.mkdir(parents=True, exist_ok=True)
        (sw / "claims_by_reading.csv").write_text("reading_id,claim_id,backend,variant,measured,verdict,job\n"
                                                  "r1,abstract.force_error,reference,primary,0.8,reproduced,g\n")
        (sw / "robust.csv").write_text(f"claim_id,backend,robust_verdict\nabstract.force_error,reference,{verdict}\n")

    tables(tmp_path / "out", "reproduced-literal")  # the baseline is the folder the sweep overwrites
    meta = {"preregistration": {"space_toml": {"blob": "x"}, "calibration_set": {"blob": "y"}}, "n_readings": 1,
            "tasks": 1, "cached": 0, "workers": 1, "seconds_total": 0.0, "exploratory": False, "best": "r1",
            "best_deviations": "", "errors": []}
    for verdict, status in (("reproduced-literal", 0), ("deviates-everywhere", 1)):
        monkeypatch.setattr(sweep_run, "run_sweep", lambda out, verdict=verdict, **kw: tables(Path(out), verdict)
                            or meta)
        args = ["sweep", "--out", str(tmp_path / "out"), "--check", "--baseline", str(tmp_path / "out"), "--quiet"]
        assert main(args) == status
        tables(tmp_path / "out", "reproduced-literal")
    assert "| verdict | robust.csv:abstract.force_error/reference |" in capsys.readouterr().out


def test_diff_compares_wall_clock_claims_by_verdict_only():
    a = [{"claim_id": "conclusion.latency", "backend": "reference", "variant": "primary", "measured": "0.01",
          "verdict": "reproduced", "signal": "step_ms"}]
    assert diff.diff_rows(a, [{**a[0], "measured": "0.07"}]) == []
    assert [c.what for c in diff.diff_rows(a, [{**a[0], "verdict": "deviates"}])] == ["verdict"]
