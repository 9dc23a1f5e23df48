"""MuJoCo adapter: loader normalisations, options, any-URDF loading, native contact.

The native-contact static press is the measurement reported in
docs/backends/mujoco.md: the tool is pushed into a plane with a constant force
through ``J^T f`` plus gravity compensation (and a joint-space damping that
vanishes at rest), and the stiffness is read back as contact force over
penetration.
"""
from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import backends  # noqa: E402
from backends.base import Contact  # noqa: E402
from core.errors import InvalidParameter  # noqa: E402
from core.force.contact import Plane, SplineSurface  # noqa: E402
from core.model import RobotModel  # noqa: E402
from core.plant_models import FrictionParams  # noqa: E402

Q0 = np.array([0.0, -1.2, 1.4, -1.8, -1.5708, 0.0])

TWO_LINK = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.0" effort="1.0" velocity="2.0"/>
    <dynamics damping="0.7" friction="0.3"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0 0 0.2" rpy="0.1 0.2 0.3"/><mass value="1.3"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.018" iyz="0.002" izz="0.004"/></inertial>
    <collision><origin xyz="0 0 0.2"/><geometry><box size="0.05 0.05 0.4"/></geometry></collision>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="0.5" velocity="2.0"/>
    <dynamics damping="0.4" friction="0.2"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0 0 0.15"/><mass value="0.8"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="ft_joint" type="fixed"><parent link="l2"/><child link="ft_sensor_frame"/><origin xyz="0 0 0.3"/></joint>
  <link name="ft_sensor_frame"/>
  <joint name="tip_joint" type="fixed"><parent link="ft_sensor_frame"/><child link="tool_tip"/>
    <origin xyz="0 0 0.05"/></joint>
  <link name="tool_tip"><inertial><mass value="0.2"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
</robot>
"""


@pytest.fixture(scope="module")
def model() -> RobotModel:
    return RobotModel()


@pytest.fixture(scope="module")
def press_plane(model) -> tuple[Plane, np.ndarray]:
    """Plane through the tool point at Q0 whose inward normal is the tool z axis."""
    p, R = model.fk(Q0)
    n = R[:, 2]
    return Plane(p, n), n


# --------------------------------------------------------------- loader normalisations
def test_loader_normalisations_in_effect(model):
    p = backends.make("mujoco", dt=2e-3, gravity=(0.1, 0.0, -9.0))
    m = p.mj_model
    assert m.nq == m.nv == m.njnt == 6 and m.nu == 0  # fixed root, no actuators
    assert np.all(m.jnt_type == mujoco.mjtJoint.mjJNT_HINGE)
    assert m.body_mass.sum() == pytest.approx(model.total_mass(), rel=1e-15, abs=0)  # inertia from file
    assert m.body_mass[-1] == pytest.approx(0.1879 + 0.001 + 0.3 + 0.001 + 1.5 + 0.001, rel=1e-15)  # fused tool
    for arr in (m.dof_damping, m.dof_dampingpoly, m.dof_armature, m.dof_frictionloss, m.jnt_stiffness,
                m.jnt_stiffnesspoly):
        assert not np.any(arr)
    assert not np.any(m.jnt_actfrclimited) and not np.any(m.jnt_limited)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER and m.opt.timestep == 2e-3
    assert np.array_equal(m.opt.gravity, [0.1, 0.0, -9.0])
    dis = mujoco.mjtDisableBit
    assert m.opt.disableflags & dis.mjDSBL_CONTACT and m.opt.disableflags & dis.mjDSBL_AUTORESET
    assert not np.any(m.geom_contype) and not np.any(m.geom_conaffinity)


def test_no_force_clamp_above_urdf_effort(model):
    """200 N m on the shoulder (URDF effort 150) acts in full: one step equals the reference plant."""
    tau = model.gravity(Q0) + np.array([200.0, 200.0, 0.0, 60.0, 0.0, 0.0])
    a, b = backends.make("mujoco"), backends.make("reference")
    for pl in (a, b):
        pl.reset(Q0)
        pl.step(tau)
    assert np.max(np.abs(a.state().qd - b.state().qd)) < 1e-12
    assert abs(a.state().qd[0]) > 0.01


def test_joint_limits_option(model):
    q = Q0.copy()
    q[2] = 3.2  # beyond the elbow limit pi
    free, lim = backends.make("mujoco"), backends.make("mujoco", joint_limits=True)
    assert np.all(lim.mj_model.jnt_limited)
    for pl in (free, lim):
        pl.reset(q)
        for _ in range(50):
            pl.step(model.gravity(pl.state().q))
    assert free.state().q[2] > 3.15  # not enforced: drifts freely
    assert lim.state().q[2] < free.state().q[2] - 1e-3  # pushed back towards the range


def test_native_friction_mapping():
    fp = FrictionParams(f_c=0.5, f_v=[0.8, 0.8, 0.5, 0.15, 0.15, 0.15], f_o=0.1)
    p = backends.make("mujoco", friction=fp, native_friction=True)
    assert np.allclose(p.mj_model.dof_damping, fp.f_v) and np.allclose(p.mj_model.dof_frictionloss, 0.6)
    assert p.friction.is_zero and p.native_friction_params is fp  # not applied twice
    q = backends.make("mujoco", friction=fp)
    assert not np.any(q.mj_model.dof_damping) and not q.friction.is_zero


def test_divergence_not_hidden_by_mujoco_autoreset():
    """MuJoCo would silently reset a state with a huge qacc; the adapter must raise."""
    p = backends.make("mujoco")
    p.reset(Q0)
    with pytest.raises(backends.PlantDivergence):
        p.step(np.full(6, 1e14))


def test_model_queries_do_not_touch_state(model, rng):
    p = backends.make("mujoco")
    p.reset(Q0, np.full(6, 0.1))
    p.step(model.gravity(Q0))
    before = p.snapshot()["engine"].copy()
    q = model.random_configuration(rng)
    p.mass_matrix(q), p.gravity(q), p.inverse_dynamics(q, np.ones(6), np.ones(6))
    assert np.array_equal(p.snapshot()["engine"], before)


# ------------------------------------------------------------------------- options
def test_options_validated(press_plane):
    surf, _ = press_plane
    with pytest.raises(TypeError):
        backends.make("mujoco", no_such_option=1)
    for kw in ({"native_friction": "yes"}, {"joint_limits": 1}, {"contact_impedance": 0.0},
               {"contact_impedance": 1.0}, {"contact_impedance": float("nan")}, {"contact_radius": 0.0},
               {"contact_radius": -1e-3}, {"contact_radius": "big"}, {"native_friction": True, "friction": 3}):
        with pytest.raises(InvalidParameter):
            backends.make("mujoco", **kw)
    spline = SplineSurface(np.arange(4.0), np.arange(4.0), np.zeros((4, 4)))
    with pytest.raises(InvalidParameter):
        backends.make("mujoco", contact=Contact(spline, mode="native"))


# ------------------------------------------------------------------------ any URDF
def test_any_urdf_path(tmp_path):
    path = tmp_path / "two_link.urdf"
    path.write_text(TWO_LINK)
    rm = RobotModel(path)
    p = backends.make("mujoco", robot=path)
    m = p.mj_model
    assert p.dof == 2 and list(m.jnt_type) == [mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE]
    assert not np.any(m.dof_damping) and not np.any(m.dof_frictionloss)  # URDF <dynamics> zeroed
    assert m.body_mass.sum() == pytest.approx(rm.total_mass(), rel=1e-15)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, qd, qdd = rng.uniform(-0.5, 0.5, (3, 2))
        M = rm.mass(q)
        assert np.linalg.norm(p.mass_matrix(q) - M) < 1e-12 * np.linalg.norm(M)
        assert np.allclose(p.inverse_dynamics(q, qd, qdd), rm.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-12)
    ref = backends.make("reference", robot=path)
    for pl in (p, ref):
        pl.reset([0.2, 0.1])
        for k in range(500):
            pl.step(np.array([0.3 * np.sin(0.01 * k), 0.0]))
    assert np.max(np.abs(p.state().q - ref.state().q)) < 1e-9
    nat = backends.make("mujoco", robot=path, native_friction=True)
    assert np.allclose(nat.mj_model.dof_damping, [0.7, 0.4]) and np.allclose(nat.mj_model.dof_frictionloss,
                                                                             [0.3, 0.2])


# ------------------------------------------------------------------- native contact
def _press(plant, model, n, F, steps):
    plant.reset(Q0)
    plant.set_external_wrench(np.r_[F * n, 0.0, 0.0, 0.0])  # pushes the tool into the plane
    for _ in range(steps):
        st = plant.state()
        plant.step(model.gravity(st.q) - 30.0 * model.mass(st.q) @ st.qd)  # damping vanishes at rest
    return plant.state()


@pytest.mark.parametrize("k_e", [3500.0, 10000.0])
def test_native_contact_static_press_stiffness(model, press_plane, k_e):
    surf, n = press_plane
    F = 20.0
    p = backends.make("mujoco", contact=Contact(surf, k_e=k_e, b_e=20.0, mode="native"))
    st = _press(p, model, n, F, 3000)
    pen = surf.signed_distance(model.fk(st.q)[0])
    f = p.contact_force_true()
    assert float(np.max(np.abs(st.qd))) < 1e-3  # settled
    assert float(f @ n) > 0.0 and np.linalg.norm(f - (f @ n) * n) < 1e-9  # pushes into the work, normal only
    ratio = float(f @ n) / pen / k_e
    assert abs(ratio - 1.0) < 1e-4  # measured 1.000003 (3500) and 1.000001 (10000)
    assert abs(float(f @ n) - F) < 1e-3 * F
    assert np.allclose(p.contact_force_from_frames(), f, rtol=0, atol=1e-12)  # fast path == mj_contactForce
    assert p.mj_model.body_mass.sum() == pytest.approx(model.total_mass(), rel=1e-15)  # contact geoms massless
    assert np.allclose(p.mass_matrix(st.q), model.mass(st.q), rtol=0, atol=1e-12)
    d = p.mj_data  # the mapping's premise: efc_diagA is the constant W used for solref
    assert d.ncon == 1 and d.efc_diagA[0] == pytest.approx(p.contact_diag_approx, rel=1e-12)


def test_native_contact_matches_analytic(model, press_plane):
    """d = 1e-4: native force within ~d * |F| of eq. (38) along a pressing transient."""
    surf0, n = press_plane
    surf = Plane(surf0.point + 1e-3 * n, n)  # start 1 mm above
    runs = {}
    for mode in ("analytic", "native"):
        p = backends.make("mujoco", contact=Contact(surf, k_e=10000.0, b_e=100.0, mode=mode))
        p.reset(Q0)
        p.set_external_wrench(np.r_[20.0 * n, 0.0, 0.0, 0.0])
        f = []
        for _ in range(400):
            st = p.state()
            p.step(model.gravity(st.q) - 10.0 * model.mass(st.q) @ st.qd)
            f.append(p.contact_force_true() @ n)
        runs[mode] = (p.state().q, np.array(f))
    assert runs["analytic"][1].max() > 20.0
    assert np.max(np.abs(runs["native"][1] - runs["analytic"][1])) < 5e-3  # measured 6.8e-4 N
    assert np.max(np.abs(runs["native"][0] - runs["analytic"][0])) < 1e-4


def test_native_contact_deterministic_snapshot(model, press_plane):
    surf, n = press_plane
    p = backends.make("mujoco", contact=Contact(surf, k_e=3500.0, b_e=10.0, mode="native"))

    def run(k):
        out = []
        for _ in range(k):
            st = p.state()
            p.step(model.gravity(st.q) - 10.0 * model.mass(st.q) @ st.qd + 0.5)
            out.append(np.r_[p.state().q, p.contact_force_true()])
        return np.array(out)

    p.reset(Q0)
    a = run(100)
    p.reset(Q0)
    b = run(100)
    assert np.array_equal(a, b) and np.any(a[:, 6:])
    snap = p.snapshot()
    c = run(50)
    p.restore(snap)
    assert np.array_equal(run(50), c)


def test_native_contact_with_other_constraint_rows(model, press_plane):
    """Joint limits + native friction add efc rows; only the contact rows make the contact force."""
    surf, n = press_plane
    inside = Plane(surf.point - 1e-3 * n, n)
    q = Q0.copy()
    q[2] = 3.2  # elbow beyond its limit: a limit row is active too
    p = backends.make("mujoco", contact=Contact(inside, k_e=3500.0, mode="native"), joint_limits=True,
                      native_friction=True, friction=FrictionParams(f_c=0.2))
    p.reset(q)
    p.step(model.gravity(q))
    d = p.mj_data
    assert d.ncon == 1 and d.nefc > 1
    assert np.allclose(p.contact_force_true(), p.contact_force_from_frames(), rtol=0, atol=1e-12)
    assert float(p.contact_force_true() @ n) > 0.0


def test_no_contact_when_away(model, press_plane):
    surf, n = press_plane
    away = Plane(surf.point + 0.05 * n, n)
    p = backends.make("mujoco", contact=Contact(away, mode="native"))
    p.reset(Q0)
    p.step(model.gravity(Q0))
    assert p.mj_data.ncon == 0 and not np.any(p.contact_force_true())
