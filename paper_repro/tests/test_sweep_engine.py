"""The sweep on dask.distributed (a LocalCluster, and a scheduler + two workers started as
subprocesses on 127.0.0.1) gives the same metric rows as a serial run; the cache resumes."""
from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from paper_repro import calibration
from paper_repro.registry import load_claims
from paper_repro.sweep import engine, tables
from paper_repro.sweep.executor import ROOT, DaskExecutor, SerialExecutor
from paper_repro.sweep.run import run_sweep
from paper_repro.sweep.space import load_space

JOBS = ["fig10/force1d"]
TINY = dict(design="oat", axes=["xd_entry"], plants=("force1d",), with_literal_only=False, exploratory=True,
            progress=False)


def _rows(results):
    out = []
    for key in sorted(results):
        for r in results[key]["rows"]:
            out.append((key, r["claim_id"], r["backend"], r["variant"], r["measured"]))
    return out


@pytest.fixture(scope="module")
def tasks():
    space = load_space()
    readings = [space.literal(), space.literal().replace(xd_entry="stiffness")]
    per, not_run = engine.plan_tasks(space, readings, JOBS)
    assert not not_run
    engine.warm(JOBS)
    return [t for d in per.values() for t in d.values()]


@pytest.fixture(scope="module")
def serial(tasks, tmp_path_factory):
    res, stats = engine.compute(tasks, tmp_path_factory.mktemp("serial"), SerialExecutor(), calibration.load(),
                                progress=False)
    assert stats["computed"] == 2 and not stats["errors"]
    return _rows(res)


def test_local_cluster_matches_serial(tasks, serial, tmp_path):
    ex = DaskExecutor(jobs=2)
    try:
        assert ex.workers == 2
        res, stats = engine.compute(tasks, tmp_path, ex, calibration.load(), progress=False)
    finally:
        ex.close()
    assert not stats["errors"]
    assert _rows(res) == serial
    assert all(pid != os.getpid() for pid in stats["pids"])


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_external_scheduler_and_two_workers_match_serial(tasks, serial, tmp_path):
    dask = str(Path(sys.executable).with_name("dask"))
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen([dask, "worker", addr, "--nthreads", "1", "--no-dashboard",
                                           "--host", "127.0.0.1"], cwd=ROOT, env=env,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.monotonic() + 90
        ex = None
        while ex is None:
            try:
                ex = DaskExecutor(address=addr, timeout=10)
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        try:
            ex.client.wait_for_workers(2, timeout=90)
            res, stats = engine.compute(tasks, tmp_path, ex, calibration.load(), progress=False)
            assert len(set(stats["pids"])) == 2  # both workers took a task
        finally:
            ex.close()
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
    assert not stats["errors"]
    assert _rows(res) == serial


def test_sweep_files_and_cache_resume(tmp_path):
    m1 = run_sweep(tmp_path, executor="serial", **TINY)
    assert m1["computed"] == 2 and m1["cached"] == 0 and m1["exploratory"]
    d = tmp_path / "sweep"
    cbr1 = tables.read(d, "claims_by_reading")
    assert not (d / "claims_by_reading.csv").exists()  # stored as parquet only (paper_repro/sweep/tables.py)
    m2 = run_sweep(tmp_path, executor="serial", **TINY)  # resumes: nothing recomputed
    assert m2["computed"] == 0 and m2["cached"] == 2
    pd.testing.assert_frame_equal(cbr1, tables.read(d, "claims_by_reading"))
    for name in tables.PARQUET:  # a folder of the CSV format (before sweep/tables.py): converted, not refused
        tables.read(d, name, dtype=str, keep_default_na=False).to_csv(d / f"{name}.csv", index=False)
        (d / f"{name}.parquet").unlink()
    run_sweep(tmp_path, executor="serial", **TINY)
    assert not any((d / f"{name}.csv").exists() for name in tables.PARQUET)
    pd.testing.assert_frame_equal(cbr1, tables.read(d, "claims_by_reading"))
    readings = pd.read_csv(d / "readings.csv")
    space = load_space()
    assert list(readings.columns[:1 + len(space.axes)]) == ["reading_id", *space.names]
    rob = pd.read_csv(d / "robust.csv", keep_default_na=False)
    assert list(rob.columns[:8]) == ["claim_id", "backend", "literal_verdict", "n_readings", "n_reproduced",
                                     "best_verdict", "robust_verdict", "readings"]
    role = {c.claim_id: c.role for c in load_claims()}
    assert set(rob[rob.claim_id.map(role).isin(["calibrate", "calibrate-derived"])].robust_verdict) <= {"calibration"}
    for f in ("reach.parquet", "not_run.parquet", "calibration_reach.csv", "calibration_chosen.csv",
              "holdout_folds.csv", "holdout.csv",
              "keyclaims.md", "curves/fig10a.png"):
        assert (d / f).is_file(), f
    assert "Specification curves" in (d / "SWEEP.md").read_text()
    # an axis of this tiny design leaves others unexplored: nothing may be promoted to deviates-everywhere
    # while a declared option that can move the claim was not run
    dev = rob[rob.robust_verdict == "deviates-everywhere"]
    assert dev.empty or (dev.not_run == "").all()
    assert (d / "heatmap.png").stat().st_size > 0 and "Reconstruction sweep" in (d / "SWEEP.md").read_text()


def test_results_folder_refused_when_preregistered_files_are_dirty(monkeypatch):
    from core.errors import InvalidParameter
    from paper_repro.sweep import run

    monkeypatch.setattr(run, "preregistration", lambda: {"space_toml": {"dirty": True, "blob": "x", "path": "p"},
                                                         "calibration_set": {"dirty": False, "blob": "y", "path": "q"}})
    with pytest.raises(InvalidParameter, match="pre-registration"):
        run.run_sweep(ROOT / "results", **{**TINY, "exploratory": False})
