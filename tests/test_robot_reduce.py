"""Issue 24: locked joints, degenerate inertias, n-joint arms (core/robot_reduce.py, core/position/joint_roles.py,
the null-space posture task of core/hybrid.py).

Tolerances.  The derived (reduced) URDF against Pinocchio's own reduced model
(``pinocchio.buildReducedModel`` of the unreduced file at the locked values): ``REDUCE_RTOL`` = 1e-10
relative in M and g (measured ~1e-16: the only difference is the rounding of the folded origin's
roll-pitch-yaw).  Every plant loading the derived URDF against that reduced model: 1e-9 relative, the
tolerance of tests/test_robots.py and tests/test_conformance.py (the engines' own recursive algorithms;
PyBullet's M differs by ~3e-11, MuJoCo's and DART's by ~1e-15) -- not bitwise: four different
algorithms never agree bit for bit.  What is bitwise (``test_locking_is_bitwise_on_every_plant``): the
derived file's bytes (a function of the inputs only; the one file every plant is given), and, on each plant,
M and g of the locked robot against the same plant loading the reduced URDF written out by hand.

Robots from example-robot-data (skipped when absent unless ``HFPC_REQUIRE_ROBOTS=1``, as in
tests/test_robots.py); the inertia and role tests use the project arm only.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from test_robots import robot_args

import backends
from core.errors import InvalidParameter
from core.model import RobotModel, default_urdf
from core.position.joint_roles import check_roles, extend, role_rule
from core.robot_reduce import REDUCE_RTOL, derive


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HFPC_ROBOT_CACHE", str(tmp_path / "robots"))


def _rel(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a) - b) / max(np.linalg.norm(b), 1e-12))


PANDA_LOCKS = {"panda_joint3": 0.4, "panda_finger_joint1": 0.03}  # an arm joint and a finger, by hand


def _pin_reduced(path, locks):
    full = pin.buildModelFromUrdf(path)
    q = pin.neutral(full)
    for name, v in locks.items():
        q[full.joints[full.getJointId(name)].idx_q] = v
    return pin.buildReducedModel(full, sorted(full.getJointId(n) for n in locks), q)


@pytest.mark.parametrize("robot, tool", [("panda", "panda_hand_tcp"), ("z1", "gripperMover")])
def test_locked_description_matches_pinocchio_reduced_model_on_every_plant(backend_name, robot, tool, rng):
    path, _ = robot_args(robot)
    if robot == "panda":
        d = derive(path, tool_frame=tool, lock=PANDA_LOCKS, lock_outside_chain=True)
        locks = {**PANDA_LOCKS, "panda_finger_joint2": 0.0}  # off the chain to the TCP: 0, inside its limits
    else:
        locks = {"jointGripper": -0.2}
        d = derive(path, tool_frame=tool, lock=locks)  # the gripper joint carries the tool frame: by --lock
    assert {j: v for j, v, _ in d.locks} == locks and d.changed
    assert d.check_rel_err is not None and d.check_rel_err < REDUCE_RTOL
    ref = _pin_reduced(path, locks)
    rd = ref.createData()
    p = backends.make(backend_name, robot=d.urdf, tool_frame=tool)
    try:
        assert p.dof == ref.nv == (6 if robot == "panda" else 6)
        assert p.model.joint_names == [ref.names[i] for i in range(1, ref.njoints)]
        for _ in range(5):
            q = p.model.random_configuration(rng)
            M = pin.crba(ref, rd, q)
            M = np.triu(M) + np.triu(M, 1).T
            assert _rel(p.mass_matrix(q), M) < 1e-9
            assert _rel(p.gravity(q), pin.computeGeneralizedGravity(ref, rd, q)) < 1e-9
            np.testing.assert_allclose(p.model.fk(q)[0], _frame_pos(ref, rd, q, tool), atol=1e-12)
    finally:
        p.close()


def _frame_pos(model, data, q, frame):
    pin.framesForwardKinematics(model, data, q)
    return np.array(data.oMf[model.getFrameId(frame)].translation)


def _fixed_by_hand(path, joints, out) -> str:
    """The reduced URDF written out directly, without this project's reduction code: the source file's text with
    ``type="..."`` of each of ``joints`` replaced by ``type="fixed"`` (a lock at 0: the joint's origin is its
    fixed transform), and ``package://`` mesh URIs made absolute so that it loads from ``out``."""
    from core._urdf import package_dirs

    text = Path(path).read_text()
    for j in joints:
        head = re.compile(r'(<joint\s+name="' + re.escape(j) + r'"\s+type=")(\w+)(")')
        assert len(head.findall(text)) == 1, j
        text = head.sub(r"\1fixed\3", text)
    for pkg, d in package_dirs(path).items():
        text = text.replace(f"package://{pkg}/", f"{d}/")
    out.write_text(text)
    return str(out)


@pytest.mark.parametrize("robot, tool, lock", [("panda", "panda_hand_tcp", {}), ("z1", "gripperMover",
                                                                               {"jointGripper": 0.0})])
def test_locking_is_bitwise_on_every_plant(backend_name, robot, tool, lock, rng, tmp_path, monkeypatch):
    """What is bitwise about locking (docs/ROBOT.md): (1) the derived description is one file whose bytes depend
    only on the inputs (derived twice into two caches: the same bytes), the one every plant is given; (2) each
    plant reports M(q) and g(q) bit for bit equal to the same plant loading the reduced URDF written out directly
    (:func:`_fixed_by_hand`): locking adds no numerical difference of its own on any plant.  Across plants M and g
    agree to the conformance tolerance only (test above: four engines' own algorithms)."""
    path, _ = robot_args(robot)
    d = derive(path, tool_frame=tool, lock=lock, lock_outside_chain=True)  # the Panda: fingers at 0 (the default)
    monkeypatch.setenv("HFPC_ROBOT_CACHE", str(tmp_path / "again"))
    d2 = derive(path, tool_frame=tool, lock=lock, lock_outside_chain=True)
    assert d2.urdf != d.urdf and Path(d2.urdf).read_bytes() == Path(d.urdf).read_bytes()
    assert d.locks and all(v == 0.0 for _, v, _ in d.locks)
    direct = _fixed_by_hand(path, [j for j, _, _ in d.locks], tmp_path / "by_hand.urdf")
    a = backends.make(backend_name, robot=d.urdf, tool_frame=tool)
    b = backends.make(backend_name, robot=direct, tool_frame=tool)
    try:
        assert a.dof == b.dof == RobotModel(d.urdf, tool_frame=tool, sensor_frame=None).dof
        for k in range(6):
            q = np.zeros(a.dof) if k == 0 else a.model.random_configuration(rng)
            np.testing.assert_array_equal(a.mass_matrix(q), b.mass_matrix(q))
            np.testing.assert_array_equal(a.gravity(q), b.gravity(q))
    finally:
        a.close()
        b.close()


def test_outside_chain_default_locks_the_fingers_only_and_a_6_joint_arm_is_unchanged():
    path, _ = robot_args("panda")
    d = derive(path, tool_frame="panda_hand_tcp", lock_outside_chain=True)
    assert [j for j, _, _ in d.locks] == ["panda_finger_joint1", "panda_finger_joint2"]
    assert all(v == 0.0 and "outside the chain" in why for _, v, why in d.locks)
    assert RobotModel(d.urdf, tool_frame="panda_hand_tcp", sensor_frame=None).dof == 7
    ur10, tool = robot_args("ur10")
    d6 = derive(ur10, tool_frame=tool, lock_outside_chain=True)
    assert not d6.changed and d6.urdf == ur10  # nothing to lock: the file itself (bitwise the same run)


@pytest.mark.parametrize("lock, words", [({"panda_joint33": 0.1}, "Did you mean 'panda_joint3'?"),
                                         ({"panda_joint4": 1.0}, "inside the joint's limits"),
                                         ({"panda_hand_joint": 0.0}, "a moving joint"),
                                         ({"panda_joint1": float("nan")}, "finite")])
def test_bad_locks_are_typed_errors_naming_the_joint(lock, words):
    path, _ = robot_args("panda")
    with pytest.raises(InvalidParameter, match="lock") as e:
        derive(path, tool_frame="panda_hand_tcp", lock=lock)
    assert words in str(e.value)


@pytest.mark.parametrize("items, ok", [(["a=0.1", "b=-2"], {"a": 0.1, "b": -2.0}), (["a"], None), (["=1"], None),
                                       (["a=x"], None), (["a=1", "a=2"], None)])
def test_lock_option_parsing(items, ok):
    from paper_repro.robot_options import parse_locks

    if ok is None:
        with pytest.raises(InvalidParameter, match="lock"):
            parse_locks(items)
    else:
        assert parse_locks(items) == ok


# ---------------------------------------------------------------------------- degenerate inertias
def _rod_urdf(tmp_path) -> str:
    """The project arm with a rod-like upper arm: axial principal moment 0 (Pinocchio, PyBullet, DART simulate it)."""
    text = open(default_urdf()).read()
    old = 'iyy="0.22689067591" iyz="0" izz="0.0151074"'
    assert text.count(old) == 1
    p = tmp_path / "rod_arm.urdf"
    p.write_text(text.replace(old, 'iyy="0.22689067591" iyz="0" izz="0"'))
    return str(p)


def test_degenerate_inertia_is_refused_naming_the_link_and_the_option(tmp_path):
    with pytest.raises(InvalidParameter) as e:
        RobotModel(_rod_urdf(tmp_path))
    assert "upper_arm_link" in str(e.value) and "--regularise-inertia" in str(e.value)


def test_regularised_robot_loads_on_every_plant(backend_name, tmp_path, rng):
    d = derive(_rod_urdf(tmp_path), regularise_inertia=1e-3)
    (link, before, after), = d.inertia
    assert link == "upper_arm_link" and before[0] == 0.0
    np.testing.assert_allclose(after, [1e-3 * before[2], before[1], before[2]], rtol=1e-12)
    m = RobotModel(d.urdf)
    p = backends.make(backend_name, robot=d.urdf)
    try:
        for _ in range(3):
            q = m.random_configuration(rng)
            assert _rel(p.mass_matrix(q), m.mass(q)) < 1e-9 and _rel(p.gravity(q), m.gravity(q)) < 1e-9
        p.reset(np.array([0.1, -1.2, 1.4, -1.7, -1.5, 0.2]))
        for _ in range(20):
            p.step(m.gravity(p.state().q))
        assert np.all(np.isfinite(p.state().q))
    finally:
        p.close()
    for bad in (0.0, 1.0, -1e-3, float("nan")):
        with pytest.raises(InvalidParameter, match="regularise_inertia"):
            derive(default_urdf(), regularise_inertia=bad)


# ---------------------------------------------------------------------------- per-joint values
def test_joint_role_rule():
    assert role_rule(6) == (0, 1, 2, 3, 4, 5)
    assert role_rule(7) == (0, 1, 2, 2, 3, 4, 5) and role_rule(5) == (0, 1, 2, 4, 5) and role_rule(1) == (0,)
    for n in range(2, 12):
        r = role_rule(n)
        assert r[0] == 0 and r[-1] == 5 and all(b >= a for a, b in zip(r, r[1:]))
    with pytest.raises(InvalidParameter, match="roles"):
        check_roles([0, 1, 2], 4)
    with pytest.raises(InvalidParameter, match="roles"):
        check_roles([0, 1, 2, 6], 4)


def test_extend_is_the_identity_on_6_joints_and_maps_vectors_by_role():
    from core.params import DOBParams, NFTSMCParams, PIDParams
    from core.plant_models import FrictionParams

    pid = PIDParams.paper_fig8()
    assert extend(pid, role_rule(6)) is pid
    p7 = extend(pid, role_rule(7))
    assert p7.dof == 7 and p7.Kd.tolist() == [5, 5, 5, 5, 5, 5, 6]
    assert extend(DOBParams(), role_rule(7)).Y.tolist() == (20.0 * np.eye(7)).tolist()
    f = extend(FrictionParams.ur5_like(), (0, 1, 2, 2, 3, 4, 5))
    assert f.f_c.tolist() == [1.5, 1.5, 1.0, 1.0, 0.3, 0.3, 0.03]
    assert extend(NFTSMCParams.paper_fig8(), role_rule(9)).dof == 9
    np.testing.assert_array_equal(extend((10.0, 10.0, 5.0, 2.0, 2.0, 1.0), (0, 2, 5)), [10.0, 5.0, 1.0])
    with pytest.raises(InvalidParameter, match="diagonal"):
        extend(DOBParams(Y=np.eye(6) + 0.1), role_rule(7))


def test_tool_rpy_adds_a_tool_frame_with_z_along_the_tool():
    from core.robot_reduce import TOOL_LINK

    path, tool = robot_args("z1")
    d = derive(path, tool_frame=tool, lock={"jointGripper": 0.0}, tool_rpy=(0.0, np.pi / 2, 0.0))
    m = RobotModel(d.urdf, tool_frame=TOOL_LINK, sensor_frame=None)
    q = np.array([0.3, 1.0, -1.2, 0.2, 0.4, 0.5])
    (p0, R0), (p1, R1) = m.fk(q, tool), m.fk(q)
    np.testing.assert_allclose(p1, p0, atol=1e-14)
    np.testing.assert_allclose(R1[:, 2], R0[:, 0], atol=1e-12)  # the new z is the gripper's x
    assert d.tool_rpy == (0.0, np.pi / 2, 0.0) and d.tool_parent == tool
    for bad in ((0.0, 1.0), (0.0, float("nan"), 0.0)):
        with pytest.raises(InvalidParameter, match="tool_rpy"):
            derive(path, tool_frame=tool, tool_rpy=bad)


def test_compiled_chain_kernel_takes_continuous_joints_as_angles():
    """The Kinova's three continuous joints: the hybrid controller's compiled kernel (core._rbd) equals Pinocchio."""
    from core._rbd import SerialChainKernel

    path, tool = robot_args("kinova")
    m = RobotModel(path, tool_frame=tool, sensor_frame=None)
    k = SerialChainKernel(m.model, m.tool_id)
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, qd = rng.uniform(-4.0, 4.0, 6), rng.uniform(-1.0, 1.0, 6)
        k.terms(q, qd)
        np.testing.assert_allclose(k.M, m.mass(q), atol=1e-12)
        np.testing.assert_allclose(k.nle, m.nle(q, qd), atol=1e-12)
        np.testing.assert_allclose(k.J, m.jacobian(q), atol=1e-12)
        np.testing.assert_allclose(k.p_tool, m.fk(q)[0], atol=1e-12)
