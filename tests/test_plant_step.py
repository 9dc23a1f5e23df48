"""The compiled plant step (core.plant_step) against its readable numpy twin in backends.base.

Tolerances: where the two paths do the same floating-point operations in the same order
(sensor model, kinematics, a frictionless free-space step, the log) they must agree
bitwise.  Where numpy goes through OpenBLAS (``J^T f``, ``J qd``: FMA and a blocked
summation order) or its SIMD ``tanh`` (friction), they differ by an ulp or so per step; a
stable closed loop keeps that at round-off: 1e-9 rad / 1e-7 N after 1500 steps is four
orders of magnitude above the observed ~1e-12 rad and far below any physical effect.
"""
import numpy as np
import pytest

import backends
from backends.base import Contact
from core.errors import InvalidParameter
from core.force.contact import InclinedPlane, Plane
from core.model import RobotModel
from core.plant_models import ForceSensor, FrictionParams, SensorParams
from core.plant_step import PLANT, sense
from core.runner import Disturbance, _disturbance_schedule, run_closed_loop

Q0 = np.array([0.0, -1.2, 1.4, -1.8, -1.5708, 0.0])


@pytest.fixture(scope="module")
def model():
    return RobotModel()


def _ct(model, q, qd, target):
    """Computed-torque PD (stable on every joint, light wrist included)."""
    return model.gravity(q) + model.mass(q) @ (400.0 * (target - q) - 40.0 * qd)


def _pair(**kw):
    a, b = backends.make("reference", dt=1e-3, **kw), backends.make("reference", dt=1e-3, **kw)
    b.compiled = False
    return a, b


def _pd_loop(a, b, model, q0, steps, target, events=None):
    """Both plants under the same joint PD + gravity law, each on its own state."""
    a.reset(q0)
    b.reset(q0)
    err = {"q": 0.0, "w": 0.0, "f": 0.0}
    for k in range(steps):
        if events:
            events(k, a, b)
        taus = []
        for p in (a, b):
            st = p.state()
            taus.append(_ct(model, st.q, st.qd, target))
        a.step(taus[0])
        b.step(taus[1])
        err["q"] = max(err["q"], float(np.max(np.abs(a.state().q - b.state().q))))
        err["w"] = max(err["w"], float(np.max(np.abs(a.tool_wrench() - b.tool_wrench()))))
        err["f"] = max(err["f"], float(np.max(np.abs(a.contact_force_true() - b.contact_force_true()))))
    return err


def test_sensor_kernel_is_bitwise_the_forcesensor():
    for p in (SensorParams(noise_std=0.05, resolution=0.05, delay_steps=1, seed=7),
              SensorParams(noise_std=0.3, resolution=0.0, delay_steps=3, seed=1),
              SensorParams(noise_std=0.0, resolution=0.01, delay_steps=0),
              SensorParams(noise_std=0.5, resolution=0.05, delay_steps=1, seed=2, force_range=30.0)):
        ref = ForceSensor(p, 6)
        drw = ForceSensor(p, 6)
        b = PLANT.bind(n=6, nb=p.delay_steps + 1, nz=6 * 500 if p.noise_std > 0 else 0)
        buf = b.alloc()
        v = b.views(buf)
        v.noise_std[0], v.resolution[0], v.delay[0] = p.noise_std, p.resolution, p.delay_steps
        v.f_range[0] = p.force_range
        if p.noise_std > 0:
            v.noise[:] = drw.draw(500)
        rng = np.random.default_rng(3)
        for _ in range(500):
            f = rng.normal(0.0, 20.0, 3)
            v.f_contact[:] = f
            tw = np.zeros(6)
            tw[:3] = f
            sense(buf, b.off)
            assert np.array_equal(v.wrench, ref.sample(tw))


def test_kinematics_kernel_is_bitwise_the_serial_chain_kernel(model):
    p = backends.make("reference", dt=1e-3)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(-3, 3, 6)
        p._tool_kinematics(q)
        p._kin.kinematics(q)
        assert np.array_equal(p._p_tool, p._kin.p_tool_k) and np.array_equal(p._J, p._kin.J_k)


def test_free_space_without_friction_is_bitwise(model):
    a, b = _pair(sensor=SensorParams(noise_std=0.05, resolution=0.05, delay_steps=2, seed=5))
    target = Q0 + 0.2
    a.reset(Q0)
    b.reset(Q0)
    for _ in range(600):
        st = a.state()
        tau = _ct(model, st.q, st.qd, target)
        a.step(tau)
        b.step(tau)
        assert np.array_equal(a.state().q, b.state().q) and np.array_equal(a.tool_wrench(), b.tool_wrench())
        assert a.t == b.t


def test_contact_friction_wrench_agree_to_round_off(model):
    surf = InclinedPlane([0.5, 0.11, 0.2], np.radians(15.0), "y")
    kw = dict(contact=Contact(surf, 3500.0, 50.0), friction=FrictionParams.ur5_like(),
              sensor=SensorParams(noise_std=0.05, resolution=0.05, delay_steps=1, seed=7))
    a, b = _pair(**kw)
    a.reset(Q0)
    p0 = model.fk(Q0)[0]
    n = surf.normal()
    # a target 5 mm into the surface from the current tool point: the PD law presses on it
    depth = surf.signed_distance(p0)
    q_t, _ = model.ik_dls(p0 + (0.005 - depth) * n, Q0, max_iter=200)

    def events(k, pa, pb):
        if k == 700:
            for p in (pa, pb):
                p.set_external_wrench([0.0, 0.0, 5.0, 0.0, 0.0, 0.0])
    err = _pd_loop(a, b, model, Q0, 1500, q_t, events)
    assert np.linalg.norm(a.contact_force_true()) > 1.0  # in contact at the end
    assert err["q"] < 1e-9 and err["f"] < 1e-7, err


def test_moving_plane_and_python_surfaces(model):
    """Changing ``plant.contact`` between steps, and a non-plane surface (Python contact callback)."""

    class Shifted(Plane):  # a Plane subclass the kernel does not know: goes through the Python callback
        pass
    p0 = model.fk(Q0)[0]
    for cls in (Plane, Shifted):
        surf = cls(p0 + [0.0, 0.0, -0.004], [0.0, 0.0, -1.0])
        a, b = _pair(contact=Contact(surf, 2000.0, 0.0))

        def events(k, pa, pb, cls=cls):
            if k % 100 == 0:
                c = Contact(cls(p0 + [0.0, 0.0, -0.004 + 1e-5 * k], [0.0, 0.0, -1.0]), 2000.0 + k, 0.0)
                pa.contact = c
                pb.contact = c
        err = _pd_loop(a, b, model, Q0, 800, Q0 + [0.0, 0.05, 0.0, 0.0, 0.0, 0.0], events)
        assert err["q"] < 1e-9 and err["f"] < 1e-7, (cls, err)
        assert np.linalg.norm(a.contact_force_true()) > 0.1


def test_snapshot_restore_replays_bitwise_with_noise(model):
    p = backends.make("reference", dt=1e-3, sensor=SensorParams(noise_std=0.1, resolution=0.05, delay_steps=1))
    p.reset(Q0)
    tau = model.gravity(Q0)
    for _ in range(2100):  # past one noise block (2048 samples)
        p.step(tau)
    snap = p.snapshot()
    w1 = []
    for _ in range(100):
        p.step(tau)
        w1.append(p.tool_wrench())
    p.restore(snap)
    w2 = []
    for _ in range(100):
        p.step(tau)
        w2.append(p.tool_wrench())
    assert np.array_equal(np.array(w1), np.array(w2))


class _PD:
    signal_names = ("s1", "s2")

    def __init__(self, model, dt=1e-3):
        self.model, self.dt = model, dt

    def reset(self, t, q, qd):
        self.q0 = np.array(q)

    def __call__(self, t, q, qd, wrench, out):
        out[:] = _ct(self.model, q, qd, self.q0 + 0.1)
        self._s = (float(q[0]), float(wrench[2]))
        return out

    def signals(self, out):
        out[0], out[1] = self._s


def test_runner_fast_path_is_bitwise_the_python_path(model):
    w = np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0])
    dist = [Disturbance(0.1, 0.2, tau=np.full(6, 0.5)), Disturbance(0.25, 0.1, wrench=w, ramp=0.03)]
    sens = SensorParams(noise_std=0.05, resolution=0.05, delay_steps=1, seed=2)
    frames = []
    for compiled in (True, False):
        p = backends.make("reference", dt=1e-3, sensor=sens)
        p.compiled = compiled
        frames.append(run_closed_loop(p, _PD(model), 0.5, Q0, disturbances=dist, log_every=3))
    a, b = frames
    assert list(a.columns) == list(b.columns) and len(a) == 167
    # the wrench term goes through BLAS in the twin: compare the part before it starts bitwise
    pre = a["t"] < 0.25
    assert np.array_equal(a[pre].to_numpy(), b[pre].to_numpy())
    assert np.max(np.abs(a.to_numpy() - b.to_numpy())) < 1e-9


def test_disturbance_schedule_matches_the_scalar_weights():
    dt, steps = 1e-3, 3000
    d = [Disturbance(0.7, 0.2, tau=np.arange(6.0), ramp=0.05), Disturbance(0.8, 1.5, wrench=np.ones(6))]
    tau_d, w_ext, change = _disturbance_schedule(d, steps, dt, 6)
    t = 0.0
    for k in range(steps):
        td, we = np.zeros(6), np.zeros(6)
        for x in d:
            wg = x.weight(t)
            if wg:
                if x._tau is not None:
                    td += wg * x._tau
                if x._w is not None:
                    we += wg * x._w
        assert np.array_equal(td, tau_d[k]) and np.array_equal(we, w_ext[k])
        t += dt
    assert change[0] and 3 < change.sum() < 200


def test_run_closed_loop_bad_inputs_are_typed_up_front(model):
    p = backends.make("reference", dt=1e-3)
    c = _PD(model)
    with pytest.raises(InvalidParameter, match="T >= the plant's step"):
        run_closed_loop(p, c, 1e-4, Q0)
    with pytest.raises(InvalidParameter, match="fits in memory"):
        run_closed_loop(p, c, 1e9, Q0)
    with pytest.raises(InvalidParameter, match="controller"):
        run_closed_loop(p, None, 1.0, Q0)
    with pytest.raises(InvalidParameter, match="plant"):
        run_closed_loop("reference", c, 1.0, Q0)
    with pytest.raises(InvalidParameter, match=r"_PD\.dt=0\.002.*plant"):
        run_closed_loop(p, _PD(model, dt=2e-3), 1.0, Q0)
    with pytest.raises(InvalidParameter, match="on_step"):
        run_closed_loop(p, c, 1.0, Q0, on_step=3)
