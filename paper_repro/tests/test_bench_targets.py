"""``python -m paper_repro.bench --targets`` prints one row per figure of issue 25's Targets table, with the ratio.

The structure of the table only (from a synthetic measurement): the numbers are timings, printed by the
benchmark, never asserted."""
from paper_repro import bench_targets as bt


def _res(run):
    h = {"loop_us": 12.0, "engine_us": 5.0, "controller_us": 8.0, "ratio": 12.0 / 13.0}
    a = {"adapter_us": 7.5, "raw_us": 4.8, "adapter_vs_raw": 7.5 / 4.8}
    e = {"job": "force1d AVIC 2 s", "lanes": "prange", "seeds": 20, "single_s": 0.04, "ensemble_s": 0.6,
         "ratio": 0.6 / 0.8}
    return {"load_start": (1.0, 1.0, 1.0), "load_end": (2.0, 1.0, 1.0), "hybrid": {"reference": h, "mujoco": h},
            "adapter": {"reference": a}, "ensembles": [e], "run": run}


def test_every_target_row_is_printed(capsys):
    runs = [{"jobs": j, "wall_s": w, "run_wall_s": w - 5, "cpu_s": 20.0, "compile_s": 0.0, "load_before": 1.0}
            for j, w in ((1, 40.0), (2, 30.0), (1, 42.0))]
    bt.print_targets(_res({"runs": runs, "jobs1_s": 41.0, "jobs2_s": 30.0, "ratio": 30.0 / 41.0, "warm": True}))
    out = capsys.readouterr().out
    assert "load average" in out
    for what in ("reference loop / (engine + controller) [whole loop]", "mujoco loop / (engine + controller)",
                 "reference adapter / raw", "ensemble / (20 x 1 seed): force1d AVIC 2 s [prange]",
                 "warm reference-only run --jobs 2 / --jobs 1"):
        line = next(ln for ln in out.splitlines() if ln.startswith(what))
        assert line.rstrip().endswith(("ok", "MISSED"))
    assert "<= 1.1" in out and "<= 1.2" in out and "<= 1.5" in out and "<= 0.6" in out
    assert "0.73" in out  # 30 / 41, the ratio column
    assert out.count("run --jobs ") == 4 and "not the warm ratio" not in out


def test_a_cold_run_is_flagged(capsys):
    runs = [{"jobs": j, "wall_s": 40.0, "run_wall_s": 35.0, "cpu_s": 20.0, "compile_s": c, "load_before": 1.0}
            for j, c in ((1, 50.0), (2, 0.0), (1, 0.0))]
    bt.print_targets(_res({"runs": runs, "jobs1_s": 40.0, "jobs2_s": 40.0, "ratio": 1.0, "warm": False}))
    assert "not the warm ratio" in capsys.readouterr().out


def test_the_run_line_is_parsed():
    """The regex reads the line ``python -m paper_repro run`` prints at its end (paper_repro/cli.py)."""
    line = ("wall time 26.5 s (jobs=2); numba compilation 0.0 s (summed over the jobs; 0 when every kernel came "
            "from the cache)")
    m = bt._WALL.search(line)
    assert m and m.groups() == ("26.5", "2", "0.0")
    src = (bt.Path(bt.__file__).parent / "cli.py").read_text()
    assert 'print(f"wall time {s[\'wall\']:.1f} s (jobs={a.jobs}); numba compilation' in src
