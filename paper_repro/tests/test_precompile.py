"""paper_repro.precompile starts its helper only for a cold 1-DOF kernel in a plan with 1-DOF jobs."""
from paper_repro import precompile

JOBS_6 = [("grinding", "reference", "grinding")]
JOBS_1 = JOBS_6 + [("fig10", "force1d", "inverse")]


def test_no_helper_without_1dof_jobs_or_when_disabled(monkeypatch):
    assert precompile.start(JOBS_6) is None
    monkeypatch.setenv("HFPC_NO_PRECOMPILE", "1")
    assert precompile.start(JOBS_1) is None
    precompile.finish(None)


def test_no_helper_when_the_kernel_is_cached(monkeypatch):
    monkeypatch.delenv("HFPC_NO_PRECOMPILE", raising=False)
    precompile.warm_force1d()  # compiles or loads: the cache index exists afterwards
    assert precompile._cached()
    assert precompile.start(JOBS_1) is None


def test_helper_runs_when_cold(monkeypatch):
    monkeypatch.delenv("HFPC_NO_PRECOMPILE", raising=False)
    monkeypatch.setattr(precompile, "_cached", lambda: False)
    monkeypatch.setattr(precompile, "WAIT_S", 0.01)
    p = precompile.start(JOBS_1)
    assert p is not None
    precompile.finish(p)  # terminated if still running
    assert p.returncode is not None
