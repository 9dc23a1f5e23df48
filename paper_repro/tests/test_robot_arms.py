"""Issue 24 on the scenarios: a 7-joint arm (the Panda, fingers locked), the null-space posture task, arms
with fewer than 6 joints, the robot options of ``run --robot``.  Short horizons and model-level checks only
(the full scenario runs are ``python -m paper_repro.robot_table``'s, docs/ROBOT.md).

example-robot-data's Panda; skipped when absent unless ``HFPC_REQUIRE_ROBOTS=1`` (as test_robot_cli.py).
"""
from __future__ import annotations

import numpy as np
import pytest

from core.errors import InvalidParameter
from paper_repro.cli import main
from paper_repro.robot_plan import preflight
from paper_repro.robot_task import load_robot
from paper_repro.scenarios.context import RunContext
from paper_repro.tests.test_robot_cli import _one_line_error, _robot

PANDA = "panda_description/urdf/panda.urdf"
T_NS = 2.0  # s of the grinding task: the approach, first contact (the error peak, t ~ 0.1-0.3 s), path start


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("HFPC_ROBOT_CACHE", str(tmp_path_factory.getbasetemp() / "robots"))


def _grind(spec, q0, nullspace_gain=None, posture=None):
    """The grinding task's first T_NS s on the reference plant: (max tangential tool position error [m],
    max tool rotation error [rad], final |q - posture|max [rad] or None)."""
    import backends
    from core._linalg import log3
    from core.hybrid import HybridController
    from core.params import DOBParams, NFTSMCParams
    from core.plant_models import FrictionParams, SensorParams
    from core.runner import run_closed_loop
    from paper_repro import calibration
    from paper_repro.robot_options import per_joint
    from paper_repro.scenarios import grinding_setup as gs
    from paper_repro.scenarios.common import force_controller, make_plant

    ctx = RunContext(robot=spec)
    model = spec.model()
    tk = gs.task("straight", ctx)
    ctrl = HybridController(model, tk, force_controller("avic", gs.DT, "inverse", calibration.load()),
                            per_joint(ctx, NFTSMCParams.paper_fig8()), per_joint(ctx, DOBParams()), dt=gs.DT,
                            nullspace_gain=nullspace_gain, posture=posture)
    with make_plant("reference", ctx, dt=gs.DT, contact=backends.Contact(tk.surface, gs.KE, 0.0),
                    sensor=SensorParams.ideal(), friction=per_joint(ctx, FrictionParams.ur5_like())) as plant:
        df = run_closed_loop(plant, ctrl, T_NS, q0)
    Q = df[[f"q{j + 1}" for j in range(model.dof)]].to_numpy()
    ep, er, e3 = 0.0, 0.0, np.zeros(3)
    for t, q in zip(df["t"].to_numpy()[::5], Q[::5]):
        p, R = model.fk(q)
        d = p - tk.path(t)[0]
        ep = max(ep, float(np.linalg.norm(d - (d @ tk.normal) * tk.normal)))
        log3(tk.orientation @ R.T, e3)
        er = max(er, float(np.linalg.norm(e3)))
    return ep, er, None if posture is None else float(np.max(np.abs(Q[-1] - posture)))


@pytest.fixture(scope="module")
def panda():
    """(the 7-joint Panda, fingers locked; the same arm with joint 3 also locked at its grinding start value: 6
    joints, the same start tool pose), their grinding start poses solved."""
    s7 = preflight(load_robot(_robot(PANDA), "panda_hand_tcp"), {"grinding"})
    q7 = np.array(s7.homes["grinding"])
    s6 = preflight(load_robot(_robot(PANDA), "panda_hand_tcp", lock={"panda_joint3": float(q7[2])},
                              task_scale=s7.scale), {"grinding"})
    return s7, q7, s6, np.array(s6.homes["grinding"])


@pytest.fixture(scope="module")
def tool_errors(panda):
    """(6-joint run, 7-joint run with the default null-space task, 7-joint run with the task holding the start
    pose, 7-joint run without the task): (max tangential position error [m], max rotation error [rad], ...) of the
    grinding task's first T_NS s (the tool task: the hybrid controller position-controls the tangential position
    and all three rotations; the normal is force-controlled)."""
    s7, q7, s6, q6 = panda
    assert s7.dof == 7 and s6.dof == 6 and s7.roles == (0, 1, 2, 2, 3, 4, 5)
    np.testing.assert_allclose(np.delete(q7, 2), q6, atol=1e-6)  # the same start pose, joint 3 held
    return _grind(s6, q6), _grind(s7, q7), _grind(s7, q7, posture=q7), _grind(s7, q7, nullspace_gain=0.0)


def test_seven_joint_tool_error_within_the_six_joint_bound(tool_errors):
    """Issue 24's Done-when: the 7-joint arm's null-space task (the default: core.robot_nullspace's posture, the
    descent of the tool's predicted deflection under the contact wrench along the start pose's self-motion
    manifold) keeps the whole tool task error, the tangential position and the rotation, within the 6-joint run's
    bound on the same task from the same start configuration (docs/ROBOT.md, n > 6: measured 1.358 mm and
    1.950e-2 rad against 1.397 mm and 1.991e-2 rad; holding the start pose instead gives 2.000e-2 rad)."""
    e6, e7, _, _ = tool_errors
    assert e7[0] <= e6[0] and e7[1] <= e6[1], (e7, e6)


def test_posture_task_at_the_start_pose_does_not_disturb_the_tool_task(panda, tool_errors):
    s7, q7, _, _ = panda
    e6, e7, hold, off = tool_errors
    # a posture task holding the start pose leaves the whole tool task error (position and rotation) as without
    # the task, to 1e-4 relative (measured: 4e-6 and 2e-6), and it cannot bring the rotation within the 6-joint
    # bound (the free joint's own deflection at the same configuration, docs/ROBOT.md): the default's gain is
    # the posture it moves to
    assert abs(hold[0] - off[0]) <= 1e-4 * off[0] and abs(hold[1] - off[1]) <= 1e-4 * off[1], (hold, off)
    assert hold[1] > e6[1] > e7[1], (hold, e6, e7)
    # ... and the task does work: with a posture 0.3 rad away on joint 3 the arm moves toward it (not without it)
    post = q7.copy()
    post[2] += 0.3
    on_p, off_p = _grind(s7, q7, posture=post), _grind(s7, q7, nullspace_gain=0.0, posture=post)
    assert on_p[2] < 0.9 * off_p[2], (on_p, off_p)


def test_compliance_posture_lowers_the_index_on_the_self_motion_manifold(panda):
    """core.robot_nullspace's rule: the same tool pose, a lower index, inside the limits' margin, at most MAX_ARC."""
    from core.robot_nullspace import MARGIN, MAX_ARC, compliance_index, compliance_posture
    from paper_repro.scenarios import grinding_setup as gs

    s7, q7, _, _ = panda
    m, nrm, Y = s7.model(), gs.task("straight", RunContext(robot=s7)).normal, np.eye(7) * 20.0
    qp = compliance_posture(m, q7, nrm, Y)
    (p0, R0), (p1, R1) = m.fk(q7), m.fk(qp)
    np.testing.assert_allclose(p1, p0, atol=1e-10)
    np.testing.assert_allclose(R1, R0, atol=1e-10)
    Yi = np.linalg.inv(Y)
    assert compliance_index(m, qp, nrm, Yi) < 0.95 * compliance_index(m, q7, nrm, Yi)
    assert np.all(qp >= m.lower + MARGIN) and np.all(qp <= m.upper - MARGIN)
    assert 0.1 < np.linalg.norm(qp - q7) <= 1.05 * MAX_ARC
    with pytest.raises(InvalidParameter, match="more than 6 joints"):
        compliance_posture(m, q7[:6], nrm, Y)


def test_nullspace_gain_is_off_and_refused_on_six_joints():
    from core.hybrid import HybridController
    from core.model import RobotModel
    from core.params import DOBParams, NFTSMCParams
    from paper_repro.scenarios import grinding_setup as gs
    from paper_repro.scenarios.common import force_controller

    m, tk = RobotModel(), gs.task("straight")
    fc = force_controller("avic", gs.DT, "inverse", None)
    assert HybridController(m, tk, fc, NFTSMCParams.paper_fig8(), DOBParams(), dt=gs.DT).nullspace_gain == 0.0
    with pytest.raises(InvalidParameter, match="nullspace_gain"):
        HybridController(m, tk, fc, NFTSMCParams.paper_fig8(), DOBParams(), dt=gs.DT, nullspace_gain=1.0)


def test_panda_scenarios_build_on_seven_joints(panda):
    """Every home of Figs. 8-9, the press and grinding solved on the 7-joint Panda, the joint laws built with
    7-joint gains by the role rule (the full runs: python -m paper_repro.robot_table)."""
    from paper_repro.scenarios import fig8_9

    s7 = preflight(panda[0], {"fig8_9", "fig10", "grinding"})
    assert set(s7.homes) == {"fig8_9", "fig10", "grinding"} and all(len(q) == 7 for q in s7.homes.values())
    m = s7.model()
    for name in fig8_9.CTRLS:
        c = fig8_9._controller(name, m, None, None, None, np.array(s7.homes["fig8_9"]), s7)
        assert c.dof == 7 and c.params.dof == 7 and c.dob_params.Y.shape == (7, 7)
    d = s7.as_dict()["description"]
    assert [x["joint"] for x in d["locked"]] == ["panda_finger_joint1", "panda_finger_joint2"]


def test_five_joint_arm_runs_fig8_and_names_the_scenarios_needing_a_full_pose(capsys, tmp_path):
    from core.hybrid import HybridController
    from paper_repro.pipeline import plan, robot_skipped

    spec = load_robot(_robot(PANDA), "panda_hand_tcp", lock={"panda_joint3": 0.0, "panda_joint5": 0.0})
    assert spec.dof == 5 and spec.roles == (0, 1, 2, 4, 5)
    jobs = plan(None, ["reference"], spec)
    assert {m for m, _, _ in jobs} == {"fig8_9"}
    why = dict(robot_skipped(None, ["reference"], spec))
    assert "full 6-D tool pose" in why["fig10/press"] and "5 joints" in why["grinding/grinding"]
    s = preflight(spec, {"fig8_9"})  # the Fig. 8 home: the tool position only on < 6 joints
    assert len(s.homes["fig8_9"]) == 5
    with pytest.raises(InvalidParameter, match="at least 6 joints"):
        HybridController(spec.model(), None, None, None, None)
    rc = main(["run", "--robot", _robot(PANDA), "--tool-frame", "panda_hand_tcp", "--lock", "panda_joint3=0",
               "--lock", "panda_joint5=0", "--figure", "fig10", "--backend", "reference", "--out",
               str(tmp_path / "o")])
    out = capsys.readouterr()
    assert rc == 2 and "full 6-D tool pose" in out.out and out.err.startswith("error: no job runs")


@pytest.mark.parametrize("argv, words", [(["--lock", "panda_joint3"], "JOINT=VALUE"),
                                         (["--lock", "panda_joint4=1"], "limits"),
                                         (["--regularise-inertia", "2"], "regularise_inertia"),
                                         (["--robot-profile", "/nonexistent.toml"], "robot_profile")])
def test_robot_option_misuse_is_one_line_exit_2(argv, words, capsys, tmp_path):
    rc = main(["run", "--robot", _robot(PANDA), "--tool-frame", "panda_hand_tcp", *argv, "--figure", "fig8",
               "--out", str(tmp_path / "o")])
    assert words in _one_line_error(capsys, rc)


def test_robot_profile_roles_and_locks(tmp_path):
    from types import SimpleNamespace

    from paper_repro.robot_options import load_from_args

    prof = tmp_path / "panda.toml"
    prof.write_text('roles = [0, 1, 1, 2, 3, 4, 5]\n[lock]\npanda_finger_joint1 = 0.01\n')
    a = SimpleNamespace(robot=_robot(PANDA), tool_frame="panda_hand_tcp", task_scale=None, lock=None,
                        lock_outside_chain=None, regularise_inertia=None, robot_profile=str(prof))
    spec = load_from_args(a)
    assert spec.roles == (0, 1, 1, 2, 3, 4, 5) and "robot profile" in spec.roles_source
    assert {x["joint"]: x["value"] for x in spec.derivation["locked"]} == {"panda_finger_joint1": 0.01,
                                                                           "panda_finger_joint2": 0.0}
    prof.write_text("rolez = [0]\n")
    with pytest.raises(InvalidParameter, match="unknown"):
        load_from_args(a)
