"""The sweep's literal reading is the main run, on every job of the main run (issue 8; issue 19 item 2).

Bitwise, through the same pipeline worker: each job of ``pipeline.plan`` on the reference plant runs
once as the main run does it and once with the ctx that ``run --reading literal`` / the sweep build
for it (``best_run.plan_reading`` -> ``engine.job_ctx``), and every common trace is compared column
by column.  Where the main run takes a *declared* non-literal option (``@SUITE.add(main_run_options=...)`` of the
scenario module: the press ramps its events over 0.2 s, option ``event_shape = ramp_0.2``), the reading
is the literal one with that option; REPORT.md's headline says so (``report.main_run_line``).
The 1-DOF ``direct`` part is the main run's gain-convention variant: the reading ``gain57 = direct``.

A scenario that takes no reading (``@SUITE.add(reading=None)``: fig3, fig5, fig7, theory, friction) gets the
main run's ctx itself from the sweep: the test asserts that the two ctx are equal (the same deterministic
function on equal inputs), without running it twice.  Grinding (30 s of 1 kHz closed loop, seven runs)
is too slow for a fast test: its validated inputs are compared (the scenario is a function of
``grinding_setup.reading(ctx)`` and the plant), and ``run_one`` -- the function both paths call -- runs
AVIC on a 1 s horizon under both inputs, compared bit for bit.

Before this test the sweep's literal AVIC used another damping floor and per-step rates than the main
run (1-DOF Fig. 10a AVIC peak 23.87 N against 19.08 N); space.toml's avic_start / rate_unit now map
the literal options to the main run's RNNParams defaults.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from paper_repro import calibration, scenarios
from paper_repro.pipeline import _worker, plan
from paper_repro.scenarios.context import RunContext
from paper_repro.sweep import best_run
from paper_repro.sweep.space import load_space

SLOW = {"grinding"}  # compared on its inputs + a short run of the shared run function
DEVIATION = {("fig10", "force1d", "direct"): {"gain57": "direct"}}  # the main run's gain-convention variant


def _jobs():
    return plan(None, ["reference"])


def _reading(space, job):
    opts = dict(scenarios.registry()[job[0]].main_run_options.get(job[2], {}))
    opts.update(DEVIATION.get(job, {}))
    return space.literal().replace(**opts)


def test_every_main_run_job_is_covered():
    mods = {j[0] for j in _jobs()}
    assert mods == set(scenarios.registry()), "a scenario with no job on the reference plant is not compared"


def _same_traces(a_dir, b_dir, min_common=1):
    common = sorted({p.name for p in a_dir.iterdir()} & {p.name for p in b_dir.iterdir()})
    assert len(common) >= min_common, common
    for n in common:
        a, b = pd.read_parquet(a_dir / n), pd.read_parquet(b_dir / n)
        assert list(a.columns) == list(b.columns), n
        for c in a.columns:
            if "latency" in c or c == "step_ms":  # wall-clock
                continue
            assert np.array_equal(a[c].to_numpy(), b[c].to_numpy(), equal_nan=True), (n, c)


def _reads(job) -> bool:
    return scenarios.registry()[job[0]].reading is not None  # the scenario takes a sweep reading


@pytest.mark.parametrize("job", [j for j in _jobs() if not _reads(j)], ids=lambda j: "/".join(j))
def test_scenarios_without_readings_get_the_main_ctx(job):
    space, cal = load_space(), calibration.load()
    (planned,), app = best_run.plan_reading([job], _reading(space, job), cal, space)
    assert all(r["applied"] for r in app) and tuple(planned[:3]) == job
    assert planned[3] == RunContext(cal=cal)  # what pipeline._worker gives the main run


@pytest.mark.parametrize("job", [j for j in _jobs() if _reads(j) and j[0] not in SLOW], ids=lambda j: "/".join(j))
def test_literal_reading_is_the_main_run(tmp_path, job):
    space, cal = load_space(), calibration.load()
    (planned,), app = best_run.plan_reading([job], _reading(space, job), cal, space)
    assert all(r["applied"] for r in app)
    main, via = tmp_path / "main", tmp_path / "via"
    main.mkdir()
    via.mkdir()
    r0 = _worker((*job, str(main), cal, None))
    r1 = _worker((*planned[:3], str(via), cal, None, planned[3]))
    assert r0["error"] is None and r1["error"] is None, (r0["error"], r1["error"])
    _same_traces(main, via, min_common=5 if job[0] == "fig10" and job[2] != "direct" else 1)
    m0 = {(r["m"].claim_id, r["m"].trace): r["value"] for r in r0["rows"] if r["m"].claim_id}
    m1 = {(r["m"].claim_id, r["m"].trace): r["value"] for r in r1["rows"] if r["m"].claim_id}
    common = set(m0) & set(m1)
    assert common
    assert all(m0[k] == m1[k] or (np.isnan(m0[k]) and np.isnan(m1[k])) for k in common)


@pytest.mark.parametrize("job", [j for j in _jobs() if j[0] in SLOW], ids=lambda j: "/".join(j))
def test_literal_reading_is_the_main_run_slow_jobs(job):
    from paper_repro.scenarios import grinding_setup as gs

    space, cal = load_space(), calibration.load()
    (planned,), app = best_run.plan_reading([job], _reading(space, job), cal, space)
    assert all(r["applied"] for r in app) and tuple(planned[:3]) == job
    main_ctx = RunContext(cal=cal)
    assert gs.reading(main_ctx) == gs.reading(planned[3])  # the scenario's reading
    assert planned[3].replace(reading=None) == main_ctx  # and every other input besides the plant
    d0, _ = gs.run_one(job[1], "avic", main_ctx, T=1.0)
    d1, _ = gs.run_one(job[1], "avic", planned[3], T=1.0)
    assert list(d0.columns) == list(d1.columns)
    for c in d0.columns:
        assert np.array_equal(d0[c].to_numpy(), d1[c].to_numpy(), equal_nan=True), c
