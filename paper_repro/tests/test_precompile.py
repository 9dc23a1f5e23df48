"""paper_repro.precompile starts its helper only for a cold kernel family the plan needs (6-DOF, 1-DOF)."""
from core import _hybrid_kernel as K
from paper_repro import precompile

JOBS_6 = [("grinding", "reference", "grinding")]
JOBS_1 = JOBS_6 + [("fig10", "force1d", "inverse")]
JOBS_MODEL = [("theory", "model", "theory")]


def test_no_helper_without_a_cold_family_or_when_disabled(monkeypatch):
    monkeypatch.delenv("HFPC_NO_PRECOMPILE", raising=False)
    monkeypatch.setattr(precompile, "idle_workers", lambda: 2)
    monkeypatch.setattr(precompile, "_cached6", lambda: True)
    assert precompile.start(JOBS_6) is None  # 6-DOF warm, no 1-DOF job
    monkeypatch.setattr(precompile, "_cached", lambda: False)
    assert precompile.start(JOBS_MODEL) is None  # neither family planned
    monkeypatch.setattr(precompile, "_cached6", lambda: False)
    assert precompile.start(JOBS_MODEL) is None
    monkeypatch.setattr(precompile, "idle_workers", lambda: 1)
    assert precompile.start(JOBS_1) is None  # cold, but no idle core
    monkeypatch.setattr(precompile, "idle_workers", lambda: 2)
    monkeypatch.setenv("HFPC_NO_PRECOMPILE", "1")
    assert precompile.start(JOBS_1) is None
    precompile.finish(None)


def test_no_helper_when_the_kernels_are_cached(monkeypatch):
    monkeypatch.delenv("HFPC_NO_PRECOMPILE", raising=False)
    precompile.warm_force1d()  # compiles or loads: the cache index exists afterwards
    assert precompile._cached()
    monkeypatch.setattr(precompile, "_cached6", lambda: True)
    assert precompile.start(JOBS_1) is None


def test_helper_runs_when_cold(monkeypatch):
    monkeypatch.delenv("HFPC_NO_PRECOMPILE", raising=False)
    monkeypatch.setattr(precompile, "idle_workers", lambda: 2)
    monkeypatch.setattr(precompile, "_cached", lambda: False)
    monkeypatch.setattr(precompile, "WAIT_S", 0.01)
    p = precompile.start(JOBS_1)
    assert p is not None
    precompile.finish(p)  # terminated if still running
    assert p.returncode is not None


def test_warm_6dof_runs(monkeypatch):
    """The helper's 6-DOF work runs in this process (compiles or loads; no main process to wait for): the stages it
    compiles ahead have their signature afterwards.  Whether a main process then finds them in the cache instead of
    compiling them is a timing, measured on a fresh NUMBA_CACHE_DIR (README Timings), not asserted here."""
    from core.compiled_loop import closed_loop_for
    from core.force.registry import entry
    from core.plant_step import post_engine, pre_engine

    monkeypatch.setattr(precompile, "WAIT_DEP_S", 0.01)
    precompile.warm_6dof(laws=("basic",))
    assert K.joint_dispatch.signatures and pre_engine.signatures and post_engine.signatures
    assert closed_loop_for(entry("basic")).signatures
