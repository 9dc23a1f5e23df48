"""PyBullet-specific tests: loader normalisations, native contact, options, any URDF.

The engine-neutral checks (model terms, trajectories, energy, determinism) are in
tests/test_conformance.py; numbers quoted here are in docs/backends/pybullet.md.
"""
from __future__ import annotations

import numpy as np
import pytest

pb = pytest.importorskip("pybullet")

import pinocchio as pin  # noqa: E402

import backends  # noqa: E402
from backends.base import Contact  # noqa: E402
from core.errors import InvalidParameter  # noqa: E402
from core.force.contact import Plane, SplineSurface  # noqa: E402
from core.model import RobotModel  # noqa: E402
from core.plant_models import FrictionParams  # noqa: E402

Q0 = np.array([0.0, -1.2, 1.4, -1.8, -1.5708, 0.0])
R_DOWN = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])  # tool z axis pointing down


@pytest.fixture(scope="module")
def model() -> RobotModel:
    return RobotModel()


@pytest.fixture(scope="module")
def q_down(model) -> np.ndarray:
    p0, _ = model.fk(Q0)
    q, ok = model.ik_dls(p0, Q0, R_DOWN)
    assert ok
    return q


def _make(**kw):
    return backends.make("pybullet", **kw)


def _excite(plant, model, n, q0=Q0, qd0=None):
    plant.reset(q0, qd0)
    out = np.empty((n, model.dof))
    amp = np.array([3.0, 4.0, 2.0, 0.8, 0.5, 0.3])
    for k in range(n):
        st = plant.state()
        plant.step(model.gravity(st.q) + amp * np.sin(2.0 * np.pi * st.t + np.arange(model.dof)))
        out[k] = plant.state().q
    return out


# ------------------------------------------------------------------ loader normalisations
def test_inertia_from_file(model):
    plant = _make()
    try:
        cid, rid = plant._cid, plant._rid
        dyn = pb.getDynamicsInfo(rid, plant._jidx[2], physicsClientId=cid)  # forearm_link
        assert dyn[0] == pytest.approx(2.275, rel=0, abs=0)
        np.testing.assert_array_equal(dyn[2], [0.049443313556, 0.049443313556, 0.004095])
        np.testing.assert_array_equal(dyn[3], [0.0, 0.0, 0.25])
        # without the flag PyBullet would recompute the inertia from the collision cylinder
        cid2 = pb.connect(pb.DIRECT)
        try:
            rid2 = pb.loadURDF(plant.urdf_path, useFixedBase=True, physicsClientId=cid2)
            assert not np.allclose(pb.getDynamicsInfo(rid2, 2, physicsClientId=cid2)[2], dyn[2], rtol=1e-3)
        finally:
            pb.disconnect(cid2)
        assert np.allclose(plant.mass_matrix(Q0), model.mass(Q0), rtol=0, atol=1e-13)
    finally:
        plant.close()


def test_fixed_root_and_no_motors(model):
    """Zero torque under gravity: the arm falls exactly like the reference (velocity motors off), base stays put."""
    plant, ref = _make(), backends.make("reference")
    try:
        for p in (plant, ref):
            p.reset(Q0)
            for _ in range(300):
                p.step(np.zeros(model.dof))
        assert np.max(np.abs(plant.state().q - Q0)) > 0.1
        np.testing.assert_allclose(plant.state().q, ref.state().q, rtol=0, atol=1e-10)
        pos, orn = pb.getBasePositionAndOrientation(plant._rid, physicsClientId=plant._cid)
        assert pos == (0.0, 0.0, 0.0) and orn == (0.0, 0.0, 0.0, 1.0)
    finally:
        plant.close()


def test_no_damping_no_velocity_clamp(model):
    """Fast free spin (wrist 3 at 150 rad/s, above Bullet's default 100 rad/s clamp), no link damping."""
    plant = _make(gravity=(0.0, 0.0, 0.0), qd_max=1000.0)
    ref = backends.make("reference", gravity=(0.0, 0.0, 0.0), qd_max=1000.0)
    qd0 = np.array([0.5, -0.4, 0.6, 0.8, -0.7, 150.0])
    try:
        a = [], []
        for p, rec in ((plant, a[0]), (ref, a[1])):
            p.reset(Q0, qd0)
            for _ in range(500):
                p.step(np.zeros(model.dof))
                rec.append(p.state().qd)
        assert abs(plant.state().qd[5]) > 140.0
        np.testing.assert_allclose(np.array(a[0]), np.array(a[1]), rtol=0, atol=1e-8)
    finally:
        plant.close()


def test_no_effort_clamp(model):
    """60 N m on the wrist (URDF effort limit 28 N m) is applied unclamped."""
    plant, ref = _make(), backends.make("reference")
    tau = model.gravity(Q0) + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 60.0])
    try:
        for p in (plant, ref):
            p.reset(Q0)
            p.step(tau)
        assert plant.state().qd[5] > 10.0
        np.testing.assert_allclose(plant.state().qd, ref.state().qd, rtol=1e-12, atol=1e-12)
    finally:
        plant.close()


def test_joint_limits_option(model):
    tau = np.array([0.0, 0.0, 5.0, 0.0, 0.0, 0.0])
    q0 = np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0])
    for enforce, check in ((False, lambda q: q > 4.0), (True, lambda q: abs(q - np.pi) < 1e-3)):
        plant = _make(gravity=(0.0, 0.0, 0.0), joint_limits=enforce)
        try:
            plant.reset(q0)
            for _ in range(1000):
                plant.step(tau)
            assert check(plant.state().q[2]), (enforce, plant.state().q[2])
        finally:
            plant.close()


# ------------------------------------------------------------------ any URDF
_TWO_LINK = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
  </inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="5" velocity="2"/></joint>
  <link name="l1"><inertial><origin xyz="0 0 0.2"/><mass value="1.3"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.021" iyz="0" izz="0.003"/></inertial>
    <collision><origin xyz="0 0 0.2"/><geometry><box size="0.05 0.05 0.4"/></geometry></collision></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.4"/>
    <axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="5" velocity="2"/></joint>
  <link name="l2"><inertial><origin xyz="0 0.01 0.15"/><mass value="0.7"/>
    <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.007" iyz="0" izz="0.001"/></inertial></link>
  <joint name="tip" type="fixed"><parent link="l2"/><child link="tool_tip"/><origin xyz="0 0 0.3"/></joint>
  <link name="tool_tip"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0"
    izz="1e-7"/></inertial><collision><origin xyz="0 0 -0.01"/><geometry><sphere radius="0.01"/></geometry>
    </collision></link>
  <joint name="s" type="fixed"><parent link="l2"/><child link="ft_sensor_frame"/><origin xyz="0 0 0.25"/></joint>
  <link name="ft_sensor_frame"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0"
    izz="1e-7"/></inertial></link>
</robot>
"""


def test_any_urdf_path(tmp_path):
    """A 2-link arm (it needs the frames tool_tip and ft_sensor_frame, which Plant's RobotModel looks up)."""
    path = tmp_path / "two_link.urdf"
    path.write_text(_TWO_LINK)
    m2 = RobotModel(path)
    plant, ref = backends.make("pybullet", robot=path), backends.make("reference", robot=path)
    try:
        assert plant.dof == 2
        rng = np.random.default_rng(3)
        for _ in range(5):
            q, qd, qdd = rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
            np.testing.assert_allclose(plant.mass_matrix(q), m2.mass(q), rtol=1e-12, atol=1e-14)
            np.testing.assert_allclose(plant.inverse_dynamics(q, qd, qdd), m2.inverse_dynamics(q, qd, qdd),
                                       rtol=1e-12, atol=1e-13)
        trajs = []
        for p in (plant, ref):
            p.reset(np.array([0.3, -0.5]))
            out = []
            for _ in range(500):
                st = p.state()
                p.step(0.5 * np.sin(np.array([3.0, 5.0]) * st.t))
                out.append(p.state().q)
            trajs.append(np.array(out))
        assert np.max(np.abs(trajs[0] - trajs[1])) < 1e-9
        assert np.max(np.abs(trajs[1][-1] - trajs[1][0])) > 0.1
    finally:
        plant.close()


# ------------------------------------------------------------------ options
def test_options_validated():
    with pytest.raises(TypeError):
        _make(substeps=2)
    with pytest.raises(TypeError):
        _make(bogus=1)
    for kw in ({"joint_limits": "yes"}, {"native_friction": 1}, {"solver_iterations": 0},
               {"solver_iterations": 2.5}, {"dt": -1e-3}, {"native_friction": True, "friction": "x"}):
        with pytest.raises(InvalidParameter):
            _make(**kw)


def test_native_contact_needs_plane(model):
    x = np.linspace(-1, 1, 5)
    surf = SplineSurface(x, x, np.zeros((5, 5)))
    with pytest.raises(InvalidParameter):
        _make(contact=Contact(surf, mode="native"))
    # analytic mode accepts any surface
    _make(contact=Contact(surf, mode="analytic")).close()


def test_close_idempotent_and_foreign_snapshot():
    a, b = _make(), _make()
    a.reset(Q0)
    b.reset(Q0)
    with pytest.raises(InvalidParameter):
        a.restore(b.snapshot())
    a.close()
    a.close()
    b.close()


# ------------------------------------------------------------------ native friction
def test_native_viscous_friction_equals_base(model):
    fv = FrictionParams(f_v=[0.8, 0.8, 0.5, 0.15, 0.15, 0.15])
    nat = _make(friction=fv, native_friction=True)
    try:
        assert nat.friction.is_zero and not nat.engine_friction.is_zero
        a = _excite(nat, model, 300)
        b = _excite(backends.make("reference", friction=fv), model, 300)
        assert np.max(np.abs(a - b)) < 1e-12
        # model terms stay the rigid-body ones
        np.testing.assert_allclose(nat.inverse_dynamics(Q0, Q0, Q0), model.inverse_dynamics(Q0, Q0, Q0),
                                   rtol=0, atol=1e-12)
    finally:
        nat.close()


def test_native_coulomb_friction_is_stiction():
    plant = _make(gravity=(0.0, 0.0, 0.0), friction=FrictionParams(f_c=1.0), native_friction=True)
    try:
        plant.reset(Q0)
        for _ in range(200):
            plant.step(np.full(6, 0.9))
        assert np.max(np.abs(plant.state().q - Q0)) < 1e-3  # holds (the motor constraint creeps ~1e-4 rad)
        for _ in range(200):
            plant.step(np.full(6, 1.1))
        assert np.max(np.abs(plant.state().q - Q0)) > 0.1  # breaks away
    finally:
        plant.close()


# ------------------------------------------------------------------ native contact
def _press(model, q_down, k_e, forces, b_e=0.0, T=1.5, gap=0.0):
    """Static press: gravity compensation + J^T [Cartesian PD in x, y, R; constant -F along z]."""
    p_s, R_s = model.fk(q_down)
    surf = Plane([0.0, 0.0, p_s[2] - gap], [0.0, 0.0, -1.0])
    plant = _make(contact=Contact(surf, k_e=k_e, b_e=b_e, mode="native"))
    out = []
    try:
        plant.reset(q_down)
        Dz = 2.0 * np.sqrt(5.0 * k_e)
        for F in forces:
            for _ in range(int(T / plant.dt)):
                st = plant.state()
                p, R = model.fk(st.q)
                J = model.jacobian(st.q)
                v = J @ st.qd
                w = np.empty(6)
                w[:2] = 2000.0 * (p_s[:2] - p[:2]) - 60.0 * v[:2]
                w[2] = -F - Dz * v[2]
                w[3:] = 20.0 * pin.log3(R_s @ R.T) - 0.5 * v[3:]
                plant.step(model.gravity(st.q) + J.T @ w)
            d = surf.signed_distance(model.fk(plant.state().q)[0])
            out.append((F, d, plant.contact_force_true()))
    finally:
        plant.close()
    return out


@pytest.mark.parametrize("k_e", [3500.0, 10000.0])
def test_native_contact_static_stiffness(model, q_down, k_e):
    """Measured k = f / d equals k_e (measured ratio 1.00000 for both, docs/backends/pybullet.md)."""
    res = _press(model, q_down, k_e, [10.0, 30.0])
    for F, d, f in res:
        assert d > 0.0
        np.testing.assert_allclose(f[:2], 0.0, atol=1e-9)
        assert f[2] < 0.0  # the tool pushes the workpiece down (into the material, normal (0, 0, -1))
        assert -f[2] == pytest.approx(F, rel=1e-3)
        assert (-f[2] / d) / k_e == pytest.approx(1.0, abs=1e-3)
    (F1, d1, f1), (F2, d2, f2) = res
    assert ((f1[2] - f2[2]) / (d2 - d1)) / k_e == pytest.approx(1.0, abs=1e-3)  # incremental stiffness


def test_native_contact_zero_when_free_and_deterministic(model, q_down):
    p_s, R_s = model.fk(q_down)
    surf = Plane([0.0, 0.0, p_s[2] - 0.003], [0.0, 0.0, -1.0])
    plant = _make(contact=Contact(surf, k_e=3500.0, b_e=20.0, mode="native"))

    def run(n):
        rec = []
        for _ in range(n):
            st = plant.state()
            p, R = model.fk(st.q)
            J = model.jacobian(st.q)
            v = J @ st.qd
            w = np.r_[2000.0 * (p_s[:2] - p[:2]) - 60.0 * v[:2], -20.0 - 5.0 * v[2],
                      20.0 * pin.log3(R_s @ R.T) - 0.5 * v[3:]]
            plant.step(model.gravity(st.q) + J.T @ w)
            plant.mass_matrix(st.q + 0.1)  # queries must not disturb the simulation
            plant.inverse_dynamics(st.q, st.qd, st.qd)
            rec.append(np.r_[plant.state().q, plant.state().qd, plant.contact_force_true()])
        return np.array(rec)

    try:
        plant.reset(q_down)
        a = run(300)
        assert np.all(a[:5, 12:] == 0.0)  # 3 mm gap: no force at first
        assert np.max(-a[:, 14]) > 5.0  # then contact
        plant.reset(q_down)
        assert np.array_equal(run(300), a)
        plant.reset(q_down)
        run(150)
        snap = plant.snapshot()
        b1 = run(100)
        plant.restore(snap)
        assert np.array_equal(run(100), b1)
        assert np.array_equal(b1, a[150:250])
    finally:
        plant.close()
