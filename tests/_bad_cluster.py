"""Set-ups of the cache and dask-cluster rows of docs/BAD_INPUTS.md (used by ``tests/_bad_surfaces.py``): the
cache key and entry schema, and a loopback-only scheduler with bounded timeouts (no worker, a worker on another
checkout, a worker that dies)."""
from __future__ import annotations

import io
import os
import re
import shutil
import socket
import subprocess
import sys
import time
from contextlib import redirect_stderr
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SWEEP_ARGS = ["sweep", "--exploratory", "--quiet", "--fig10-only", "--backend", "force1d", "--design", "oat",
              "--axes", "xd_entry"]
TINY = dict(design="oat", axes=["xd_entry"], plants=("force1d",), with_literal_only=False, exploratory=True,
            progress=False, executor="serial")

# ------------------------------------------------------------------ the cache
def _task():
    from paper_repro.sweep import engine
    from paper_repro.sweep.space import load_space

    space = load_space()
    per, _ = engine.plan_tasks(space, [space.literal()], ["fig10/force1d"])
    return per[space.literal().rid]["fig10/force1d"]


def _bad_entry(text):
    def run(mp, tmp):
        from paper_repro.sweep import engine

        t = _task()
        p = engine._cache_path(tmp, t)
        p.parent.mkdir(parents=True)
        p.write_text(text)
        err = io.StringIO()
        with redirect_stderr(err):
            assert engine.cached(tmp, t) is None  # not used: recomputed
        assert str(p) in err.getvalue() and "discarded cache entry" in err.getvalue(), err.getvalue()
        assert not p.exists()
    return run


def _copy_project(tmp: Path) -> Path:
    dst = tmp / "copy"
    for pkg in ("core", "backends", "paper_repro"):
        shutil.copytree(ROOT / pkg, dst / pkg, ignore=shutil.ignore_patterns("__pycache__", "tests"))
    return dst


def _input_edit(rel, edit):
    def run(mp, tmp):
        from paper_repro.sweep.cache import code_version

        root = _copy_project(tmp)
        before = code_version(root)
        assert code_version(root) == before  # deterministic
        p = root / rel
        p.write_text(edit(p.read_text()))
        assert code_version(root) != before, f"editing {rel} did not change the cache key"
    return run


def _version_bump(mp, tmp):
    import importlib.metadata

    from paper_repro.sweep.cache import code_version

    before = code_version()
    real = importlib.metadata.version
    mp.setattr(importlib.metadata, "version", lambda d: "0.0-other" if d == "numba" else real(d))
    assert code_version() != before


def _urdf_edit_misses(mp, tmp):
    """A URDF mass edited in a copy of the project: the sweep's cache misses (every run recomputed)."""
    from paper_repro.sweep import code_version as code_version_mod
    from paper_repro.sweep.run import run_sweep

    lines = []
    one = {**TINY, "design": "random", "n": 1, "axes": None}  # the literal reading only: one 1-DOF run
    m1 = run_sweep(tmp / "s", announce=lines.append, **one)
    assert m1["computed"] == 1 and m1["cached"] == 0
    assert re.fullmatch(r"design random: 1 readings, 1 distinct runs \(0 cached, 1 to compute\); estimated .* on "
                        r"1 worker\(s\) \(.*\)", lines[0]), lines
    m2 = run_sweep(tmp / "s", announce=lines.append, **one)
    assert m2["computed"] == 0 and m2["cached"] == 1  # same inputs: all from the cache
    assert "measured run times of 1 cached runs" in lines[1]
    root = _copy_project(tmp)
    urdf = root / "core" / "robots" / "ur5_grinder.urdf"
    text = urdf.read_text()
    new = re.sub(r'(<mass value=")([0-9.]+)(")', lambda m: f"{m[1]}{float(m[2]) * 1.1!r}{m[3]}", text, count=1)
    assert new != text
    urdf.write_text(new)
    mp.setattr(code_version_mod, "ROOT", root)  # the one cache key reads the project from here
    m3 = run_sweep(tmp / "s", announce=lines.append, **one)
    assert m3["code_version"] != m1["code_version"] and m3["computed"] == 1 and m3["cached"] == 0


# ------------------------------------------------------------------ the cluster
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _scheduler(n_workers: int):
    """A dask scheduler in this process on 127.0.0.1 (any free port) with ``n_workers`` in-process workers."""
    from dask.distributed import LocalCluster

    return LocalCluster(n_workers=n_workers, processes=False, threads_per_worker=1, protocol="tcp://",
                        host="127.0.0.1", scheduler_port=0, dashboard_address=None)


def _no_worker_scheduler(mp, tmp):
    """A scheduler on 127.0.0.1 with no worker: the sweep stops within its worker timeout, one line."""
    from paper_repro.executor import ClusterError
    from paper_repro.sweep.run import run_sweep

    with _scheduler(0) as cl:
        t0 = time.monotonic()
        with pytest.raises(ClusterError, match=r"no dask worker joined the scheduler at tcp://127\.0\.0\.1:\d+ "
                                               r"within 2 s"):
            run_sweep(tmp / "s", **{**TINY, "executor": "dask"}, scheduler=cl.scheduler_address, worker_timeout=2)
        assert time.monotonic() - t0 < 60
    assert not (tmp / "s" / "sweep" / "readings.csv").exists()


def _unreachable_scheduler(mp, tmp, cli):
    from paper_repro import executor

    mp.setattr(executor, "CONNECT_TIMEOUT", 2.0)
    t0 = time.monotonic()
    cli([*SWEEP_ARGS, "--scheduler", f"tcp://127.0.0.1:{_free_port()}",
         "--out", "{tmp}/s"], 2, r"error: no dask scheduler answers at 'tcp://127\.0\.0\.1:\d+' within 2 s")(mp, tmp)
    assert time.monotonic() - t0 < 120


def _start_worker(addr: str, pythonpath: Path, cwd: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(pythonpath)}
    return subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", addr, "--nthreads", "1",
                             "--no-nanny", "--no-dashboard", "--host", "127.0.0.1", "--death-timeout", "30"],
                            cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _stop(p: subprocess.Popen) -> None:
    p.kill()
    p.wait(timeout=30)


def _other_code_worker(mp, tmp):
    """One worker on this checkout (in-process) and one on a copy with an edited module: the copy's worker
    is refused by name, the jobs go to the other one only."""
    from paper_repro.sweep import engine
    from paper_repro.sweep.executor import make_executor

    root = _copy_project(tmp)
    (root / "core" / "__init__.py").write_text((root / "core" / "__init__.py").read_text() + "# another checkout\n")
    with _scheduler(1) as cl:
        p = _start_worker(cl.scheduler_address, root, tmp)
        try:
            cl.get_client().wait_for_workers(2, timeout=90)
            ex = make_executor("dask", 1, cl.scheduler_address, worker_timeout=10)
            try:
                assert len(ex.refused) == 1
                (w, why), = ex.refused.items()
                assert w.startswith("tcp://127.0.0.1:") and re.fullmatch(r"code version '[0-9a-f]{12}'", why)
                assert why != f"code version {engine.code_version()!r}"
                ok = [f.result() for f in ex.as_completed([ex.submit(engine.code_version) for _ in range(4)])]
                assert ok == [engine.code_version()] * 4 and ex.workers == 1
            finally:
                ex.close()
        finally:
            _stop(p)


def _only_other_code(mp, tmp):
    from paper_repro.executor import ClusterError
    from paper_repro.sweep.executor import make_executor

    root = _copy_project(tmp)
    (root / "core" / "__init__.py").write_text((root / "core" / "__init__.py").read_text() + "# another checkout\n")
    with _scheduler(0) as cl:
        p = _start_worker(cl.scheduler_address, root, tmp)
        try:
            with pytest.raises(ClusterError, match=r"every dask worker at tcp://.* runs other code than this client "
                                                   r"\(version '[0-9a-f]{12}'\): tcp://127\.0\.0\.1:\d+: code version"):
                make_executor("dask", 1, cl.scheduler_address, worker_timeout=90)
        finally:
            _stop(p)


def _workers_gone(mp, tmp):
    """The only worker dies in the middle of the jobs: ClusterError within the worker timeout, not a hang."""
    from paper_repro.executor import ClusterError, DaskExecutor

    with _scheduler(0) as cl:
        p = _start_worker(cl.scheduler_address, ROOT, ROOT)
        try:
            cl.get_client().wait_for_workers(1, timeout=90)  # the worker's start-up is not the timeout under test
            ex = DaskExecutor(address=cl.scheduler_address, worker_timeout=3)
            try:
                futs = [ex.submit(time.sleep, 120) for _ in range(2)]
                time.sleep(1.0)
                _stop(p)
                t0 = time.monotonic()
                with pytest.raises(ClusterError, match=r"every dask worker left tcp://.* with 2 of 2 jobs not done"):
                    list(ex.as_completed(futs))
                assert time.monotonic() - t0 < 30
            finally:
                ex.close()
        finally:
            if p.poll() is None:
                _stop(p)
