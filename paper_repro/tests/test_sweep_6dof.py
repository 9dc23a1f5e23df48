"""The 6-DOF axes of the reconstruction space (issue 8): fig8_metric, fig8_trajectory, dob_gain, control_rate_6dof.

Each option must change the scenario input it names (a test per option that fails if the option
were ignored), and the sweep must plan these axes on the reference plant's jobs.
"""
from __future__ import annotations

import numpy as np
import pytest

from core.errors import InvalidParameter
from core.model import RobotModel
from core.params import DOBParams
from paper_repro import calibration
from paper_repro.scenarios import fig8_9, fig10
from paper_repro.scenarios.context import RunContext
from paper_repro.sweep import engine
from paper_repro.sweep.space import load_space, oat

NEW_AXES = ("fig8_metric", "fig8_trajectory", "dob_gain", "control_rate_6dof")
CONV_CLAIMS = ("fig8.nftsmc.fastest", "fig8.nftsmc_vs_smc.faster_pct", "abstract.convergence_vs_smc")


@pytest.fixture(scope="module")
def space():
    return load_space()


@pytest.fixture(scope="module")
def model():
    return RobotModel()


def test_new_axes_are_implemented_with_their_declared_options(space):
    declared = {"fig8_metric": ("initial_convergence", "recovery", "rms"),
                "fig8_trajectory": ("sinusoid", "regulation", "grinding_path"),
                "dob_gain": ("Y20", "beta5", "beta20", "beta50"), "control_rate_6dof": ("1kHz", "5kHz")}
    for name, opts in declared.items():
        a = space.axis(name)
        assert a.implemented and a.options == opts
    assert fig8_9.METRICS == declared["fig8_metric"] and fig8_9.TRAJECTORIES == declared["fig8_trajectory"]


def test_fig8_ctx_maps_every_option(space):
    lit = space.literal()
    cal = {"marker": 1}
    def rd(r):
        part, ctx = fig8_9.sweep_reading(r, cal, "reference", "fig8_9")
        assert part == "fig8_9" and ctx.cal is cal
        return ctx.reading

    base = rd(lit)
    assert (base.metric, base.trajectory, base.dob_beta) == ("initial_convergence", "sinusoid", None)
    for m in ("recovery", "rms"):
        assert rd(lit.replace(fig8_metric=m)).metric == m
    for tr in ("regulation", "grinding_path"):
        assert rd(lit.replace(fig8_trajectory=tr)).trajectory == tr
    for opt, beta in (("beta5", 5.0), ("beta20", 20.0), ("beta50", 50.0)):
        assert rd(lit.replace(dob_gain=opt)).dob_beta == beta


def test_fig10_ctx_press_rate_and_dob(space):
    lit = space.literal()
    cal = calibration.load()
    _, ctx = fig10.sweep_reading(lit, cal, "reference", None)
    assert ctx.reading.press_dt == 1e-3 and ctx.reading.dob_beta is None
    _, ctx = fig10.sweep_reading(lit.replace(control_rate_6dof="5kHz", dob_gain="beta20"), cal, "reference", None)
    assert ctx.reading.press_dt == 2e-4 and ctx.reading.dob_beta == 20.0
    part, ctx1 = fig10.sweep_reading(lit.replace(control_rate_6dof="5kHz"), cal, "force1d", None)
    # the 1-DOF plant runs at the paper's 0.2 ms whatever the 6-DOF rate (the press fields stay at their default)
    assert ctx1.reading.press_dt == fig10.Fig10Reading().press_dt


def test_trajectories_differ_and_grinding_path_is_the_spoke_path(model):
    from core.task import GrindingTask

    q_reg, qd_reg, _ = fig8_9.reference_of(fig8_9.Fig8Reading(trajectory="regulation"), model)(2.3)
    assert np.array_equal(q_reg, fig8_9.Q_HOME) and not qd_reg.any()
    assert fig8_9.reference_of(fig8_9.Fig8Reading(), model) is fig8_9.reference
    ref = fig8_9.reference_of(fig8_9.Fig8Reading(trajectory="grinding_path"), model)
    task = GrindingTask.spoke(t_approach=0.0)
    for t in (0.0, 1.234, 4.2, 6.0):  # 1.234 s lies between two 10 ms IK knots
        p, _ = model.fk(ref(t)[0])
        target = task.path(t)[0] - task.standoff * task.normal
        assert np.linalg.norm(p - target) < 1e-6  # tool on the path: 1 um, against a 37 mm traverse
    assert np.abs(ref(3.0)[1]).max() > 0  # it moves
    with pytest.raises(InvalidParameter, match="fig8_trajectory"):
        fig8_9.Fig8Reading(trajectory="circle")


def test_dob_params_from_bounds_along_the_reference(model):
    assert np.array_equal(fig8_9.dob_params(model, fig8_9.reference, 6.0, None).Y, DOBParams().Y)
    ys = [fig8_9.dob_params(model, fig8_9.reference, 6.0, b).Y[0, 0] for b in (5.0, 20.0, 50.0)]
    assert ys[0] < ys[1] < ys[2]
    # static reference: zeta_M = 0 and Y = beta * lambda_max(M(q))
    y = fig8_9.dob_params(model, fig8_9.regulation, 1.0, 20.0).Y
    lam = np.linalg.eigvalsh(model.mass(fig8_9.Q_HOME))[-1]
    np.testing.assert_allclose(y, 20.0 * lam * np.eye(6), rtol=1e-12)


@pytest.fixture
def short_fig8(monkeypatch):
    # a few control steps around a disturbance: enough to build every measurement of the scenario
    monkeypatch.setattr(fig8_9, "T", 0.03)
    monkeypatch.setattr(fig8_9, "T_DIST", 0.02)
    monkeypatch.setattr(fig8_9, "D_DIST", 0.005)


def _f8(cal, **reading):
    return RunContext(cal=cal, reading=fig8_9.Fig8Reading(**reading))


def _conv_measurements(res):
    return [m for m in res.measurements if m.claim_id in CONV_CLAIMS]


def test_fig8_metric_changes_the_recipe(short_fig8):
    cal = calibration.load()
    lit = _conv_measurements(fig8_9.run("reference", "fig8_9", RunContext(cal=cal)))
    assert {m.metric for m in lit} == {"time_to_reach_window"} and all(m.signals[0].startswith("emax_") for m in lit)
    assert all(m.trace == "fig8_9_reference" for m in lit)
    res = fig8_9.run("reference", "fig8_9", _f8(cal, metric="recovery"))
    rec = _conv_measurements(res)
    assert all(m.trace == "fig8_9_reference_recovery" for m in rec)
    seg = res.traces["fig8_9_reference_recovery"]
    full = res.traces["fig8_9_reference"]
    assert seg["t"].iloc[0] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_array_equal(seg["emax_smc"].to_numpy(), full["emax_smc"].to_numpy()[-len(seg):])
    assert len(seg) < len(full)
    rms = _conv_measurements(fig8_9.run("reference", "fig8_9", _f8(cal, metric="rms")))
    assert {m.metric for m in rms} == {"rms_error"} and all(m.signals[0].startswith("erms_") for m in rms)
    with pytest.raises(InvalidParameter, match="fig8_metric"):
        fig8_9.run("reference", "fig8_9", _f8(cal, metric="peak"))


def test_fig8_trajectory_and_dob_reach_the_controllers(short_fig8, monkeypatch):
    from core.position import controller as pc

    seen = []
    real = pc.DOBTrackingController

    def spy(model, law, params, dob, reference, **kw):
        seen.append((law, dob.Y[0, 0], reference))
        return real(model, law, params, dob, reference, **kw)

    monkeypatch.setattr(fig8_9, "DOBTrackingController", spy)
    cal = calibration.load()
    fig8_9.run("reference", "fig8_9", _f8(cal, trajectory="regulation", dob_beta=5.0))
    assert len(seen) == len(fig8_9.CTRLS) and all(r is fig8_9.regulation for _, _, r in seen)
    assert {y for _, y, _ in seen} != {20.0}
    seen.clear()
    fig8_9.run("reference", "fig8_9", RunContext(cal=cal))
    assert all(r is fig8_9.reference and y == 20.0 for _, y, r in seen)


def test_press_rate_and_dob_reach_the_hybrid_controller(monkeypatch):
    import core.hybrid as hy

    monkeypatch.setattr(fig10, "T", 0.003)
    seen = []
    real = hy.HybridController

    def spy(model, task, fc, joint, dob, dt):
        seen.append((dt, fc.dt, dob.Y[0, 0]))
        return real(model, task, fc, joint, dob, dt=dt)

    monkeypatch.setattr(fig10, "HybridController", spy)
    cal = calibration.load()
    rd = fig10.Fig10Reading(press_dt=2e-4, dob_beta=5.0)
    t, _, _ = fig10._press_run("reference", "a", "aic", RunContext(cal=cal, reading=rd))
    assert seen[-1][:2] == (2e-4, 2e-4) and seen[-1][2] != 20.0
    assert np.diff(t)[:3] == pytest.approx([2e-4] * 3)
    fig10._press_run("reference", "a", "aic", RunContext(cal=cal))
    assert seen[-1] == (1e-3, 1e-3, 20.0)


def test_oat_runs_the_new_axes_on_the_reference_jobs(space):
    readings = oat(space, NEW_AXES)
    assert len(readings) == 1 + 2 + 2 + 3 + 1
    per, not_run = engine.plan_tasks(space, readings, engine.jobs_for(("force1d", "reference")))
    for r in readings[1:]:
        (axis, opt), = space.deviations(r).items()
        jobs = [j for j in space.axis(axis).jobs if j != "grinding/reference"]
        for j in jobs:  # runs on fig8_9 / the press, and is not the literal computation there
            assert j in per[r.rid] and per[r.rid][j].key != per[readings[0].rid][j].key
    blocked = {(a, o, j) for _, j, a, o, _ in not_run}
    assert blocked == {("dob_gain", o, "grinding/reference") for o in ("beta5", "beta20", "beta50")} | {
        ("control_rate_6dof", "5kHz", "grinding/reference")}
