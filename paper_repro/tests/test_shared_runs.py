"""Seed ensembles share their seed-independent sub-runs (paper_repro.shared_runs) and stay bitwise per seed.

``sweep --seeds N`` runs the N seeds of one job under one reading in one task (``engine.run_seeds``): Fig. 10's
AIC runs read no seed stream, so they are computed once.  Each seed's rows must be bitwise what a separate
run of that seed gives (``engine.run_task``, no sharing), and a sub-run that does read a stream, or a reuse
under another context, must fail loudly instead of being shared.
"""
from __future__ import annotations

import pytest

from paper_repro import calibration, seeds, shared_runs
from paper_repro.scenarios.context import RunContext
from paper_repro.sweep import engine
from paper_repro.sweep.space import load_space


def _rows(res):
    return [(r["claim_id"], r["backend"], r["variant"], r["measured"]) for r in res["rows"]]


@pytest.mark.parametrize("job", ["fig10/force1d", "fig10/reference"])
def test_grouped_seeds_are_bitwise_the_separate_runs(job):
    space, cal = load_space(), calibration.load()
    items = space.projection(space.literal(), job).items
    before = shared_runs.stats()
    grouped = engine.run_seeds(job, items, cal, None, (0, 1, 2))
    after = shared_runs.stats()
    assert after["computed"] - before["computed"] == 4  # the four AIC cases, once
    assert after["reused"] - before["reused"] == 8  # ... reused by seeds 1 and 2
    for s in (0, 1, 2):
        alone = engine.run_task(job, items, cal, seed=s)  # no scope: every sub-run computed
        assert alone["error"] is None and grouped[s]["error"] is None
        assert _rows(grouped[s]) == _rows(alone), s  # == on floats: bit for bit (no NaN: None when missing)
        assert grouped[s]["seed_streams"] == ["network"]
    assert _rows(grouped[1]) != _rows(grouped[0])  # the seed does move the AVIC rows


def test_a_sub_run_that_draws_is_refused():
    ctx = RunContext()
    with shared_runs.scope():
        with pytest.raises(RuntimeError, match="network"):
            shared_runs.once(ctx, ("x",), lambda: seeds.seed(ctx, "network"))
    seeds.reset_consumed()
    with shared_runs.scope():
        seeds.seed(ctx, "sensor")
        assert shared_runs.once(ctx, ("y",), lambda: 3) == 3
        assert seeds.consumed() == ("sensor",)  # what the run consumed before stays recorded


def test_a_reuse_under_another_context_is_refused():
    a, b = RunContext(), RunContext(cal={"k": 1.0})
    with shared_runs.scope():
        assert shared_runs.once(a, ("z",), lambda: [1]) == [1]
        assert shared_runs.once(a.replace(seeds=seeds.Draw(3).context_seeds()), ("z",), lambda: [2]) == [1]
        with pytest.raises(RuntimeError, match="another context"):
            shared_runs.once(b, ("z",), lambda: [2])
    assert shared_runs.once(a, ("z",), lambda: [5]) == [5]  # outside a scope: always computed


def test_compute_runs_the_seeds_of_a_reading_as_one_task_and_caches_each(tmp_path):
    from paper_repro.sweep.executor import SerialExecutor

    space, cal = load_space(), calibration.load()
    per, _ = engine.plan_tasks(space, [space.literal()], ["fig10/force1d"])
    (t0,) = per[space.literal().rid].values()
    tasks = [t0] + engine.seed_tasks(per, 3)[space.literal().rid]["fig10/force1d"]
    res, stats = engine.compute(tasks, tmp_path, SerialExecutor(), cal, progress=False)
    assert stats["computed"] == 3 and not stats["errors"]
    assert all(engine.cached(tmp_path, t) is not None for t in tasks)  # one cache entry per seed
    for t in tasks:
        assert _rows(res[t.key]) == _rows(engine.run_task(t.job, t.reading.items, cal, seed=t.seed))
    again, st2 = engine.compute(tasks, tmp_path, SerialExecutor(), cal, progress=False)
    assert st2["cached"] == 3 and st2["computed"] == 0


def test_seeded_sub_runs_are_shared_only_in_a_seeded_scope_and_per_seed():
    ctx, other = RunContext(), RunContext(seeds=seeds.Draw(2).context_seeds())
    calls = []

    def draw(c):
        calls.append(c.seeds)
        return [seeds.seed(c, "sensor")]

    with shared_runs.scope():  # the seeds of one reading: a seeded sub-run is a plain call
        shared_runs.once(ctx, ("s",), lambda: draw(ctx), seeded=True)
        shared_runs.once(ctx, ("s",), lambda: draw(ctx), seeded=True)
    assert len(calls) == 2
    seeds.reset_consumed()
    with shared_runs.scope(seeded=True):  # a group of readings: once per key and seeds
        assert shared_runs.once(ctx, ("s",), lambda: draw(ctx), seeded=True) == [7]
        seeds.reset_consumed()
        assert shared_runs.once(ctx, ("s",), lambda: draw(ctx), seeded=True) == [7]
        assert len(calls) == 3 and seeds.consumed() == ("sensor",)  # a hit marks its streams consumed
        assert shared_runs.once(other, ("s",), lambda: draw(other), seeded=True) != [7]  # another seed: computed
        assert len(calls) == 4
        with pytest.raises(RuntimeError, match="another context"):
            shared_runs.once(other.replace(cal={"k": 1.0}), ("s",), lambda: draw(other), seeded=True)


def test_readings_differing_in_the_recovery_window_share_their_grinding_runs_bitwise():
    """A sweep group (engine.run_group): the literal reading and recovery_window=0.5s run the grinding job's
    simulations once; the 0.5 s reading's rows are bit for bit those of its own run, and differ from the
    literal's where the window matters."""
    space, cal = load_space(), calibration.load()
    job = "grinding/reference"
    assert engine.measured_by(job) == ("recovery_window",)
    lit = space.projection(space.literal(), job).items
    half = space.projection(space.literal().replace(recovery_window="0.5s"), job).items
    before = shared_runs.stats()
    g_lit, g_half = engine.run_group(job, [(lit, 0), (half, 0)], cal)
    after = shared_runs.stats()
    assert after["reused"] - before["reused"] == after["computed"] - before["computed"] >= 5  # every run, once
    alone = engine.run_task(job, half, cal)
    assert g_half["error"] is None and alone["error"] is None and g_lit["error"] is None
    latency = {"conclusion.latency"}  # wall-clock time of controller steps: never equal between two runs
    strip = [r for r in _rows(g_half) if r[0] not in latency]
    assert strip == [r for r in _rows(alone) if r[0] not in latency]
    assert g_half["seed_streams"] == alone["seed_streams"] == ["network", "sensor"]
    moved = {r[0] for r, s in zip(_rows(g_lit), _rows(g_half)) if r != s} - latency
    assert "abstract.tracking_error" in moved or "abstract.force_error" in moved, moved
