"""Engine profiles (``profile=`` on every engine adapter; see backends/_profiles.py, docs/BACKENDS.md)."""
from __future__ import annotations

import numpy as np
import pytest

import backends
from backends.base import Contact
from core.errors import InvalidParameter
from core.force.contact import Plane
from core.model import RobotModel

ENGINES = ["mujoco", "pybullet", "dart"]
Q0 = np.array([0.0, -1.2, 1.4, -1.8, -1.5708, 0.0])
DOWN = np.array([0.0, 0.0, -1.0])


@pytest.fixture
def engine(backend_name):
    if backend_name not in ENGINES:
        pytest.skip("profiles are options of the engine adapters (the reference plant has none)")
    return backend_name


@pytest.fixture(scope="module")
def model() -> RobotModel:
    return RobotModel()


def _free(p, n=300):
    p.reset(Q0)
    out = []
    for k in range(n):
        s = p.state()
        p.step(p.model.gravity(s.q) + 0.5 * np.sin(0.01 * k))
        out.append(p.state().q.copy())
    return np.array(out)


def test_unknown_profile_rejected(engine):
    with pytest.raises(InvalidParameter, match="profile"):
        backends.make(engine, profile="default")


def test_default_profile_is_normalised_bitwise(engine):
    a, b = backends.make(engine), backends.make(engine, profile="normalised")
    assert a.profile == b.profile == "normalised"
    assert np.array_equal(_free(a), _free(b))


def test_native_profile_switches_contact_and_friction(engine, model):
    c = Contact(Plane(model.fk(Q0)[0] + [0, 0, -0.01], DOWN), k_e=3500.0)
    p = backends.make(engine, contact=c, profile="native")
    assert p.contact.mode == "native" and p.native_friction is True
    with pytest.raises(InvalidParameter, match="native_friction"):
        backends.make(engine, profile="native", native_friction=False)


def test_defaults_profile_is_the_engines_own_configuration(engine, model):
    p = backends.make(engine, profile="defaults")
    s = p.engine_settings()
    assert s["profile"] == "defaults"
    if engine == "mujoco":
        assert s["contact_enabled"] and all(s["jnt_limited"]) and s["integrator"] == "EULER"
        assert s["solver"] == "mjSOL_NEWTON" and s["iterations"] == 100
    elif engine == "pybullet":
        assert not s["inertia_from_file"] and s["numSolverIterations"] == 50
        # PyBullet's default loader recomputes inertia from the collision shapes: M differs from the URDF's
        q = Q0
        rel = np.linalg.norm(p.mass_matrix(q) - model.mass(q)) / np.linalg.norm(model.mass(q))
        assert rel > 1e-3
    else:
        # DART's own defaults: sleeping on, URDF limits not enforced, FCL narrow phase
        assert s["deactivation"] and not any(s["limit_enforcement"]) and s["collision_detector"] == "fcl"
    a = _free(p)
    assert np.all(np.isfinite(a)) and np.array_equal(a, _free(p))  # still deterministic


def test_defaults_profile_press_gives_contact_force(engine, model):
    plane = Plane(model.fk(Q0)[0], DOWN)
    p = backends.make(engine, contact=Contact(plane, k_e=3500.0), profile="defaults")
    p.reset(Q0)
    for _ in range(500):
        st = p.state()
        J = model.jacobian(st.q)[:3]
        p.step(model.gravity(st.q) + J.T @ (20.0 * DOWN - 300.0 * (J @ st.qd)) - st.qd)
    f = p.contact_force_true() @ DOWN
    assert f == pytest.approx(20.0, rel=5e-3)  # measured 20.036-20.042 N at 0.5 s (still settling)


def test_mujoco_integrators_against_a_fine_step_reference():
    """RK4 (4th order) is >= 10x closer than semi-implicit Euler to the reference plant at dt/50 (measured:
    7.6e-4 vs 3.7e-2 rad over 0.3 s); implicit/implicitfast without damping stay within 2x of Euler."""
    if "mujoco" not in backends.available():
        pytest.skip("mujoco not installed")
    fine = _free(backends.make("reference", substeps=50))
    err = {}
    for name in ("Euler", "implicitfast", "implicit", "RK4"):
        p = backends.make("mujoco", integrator=name)
        assert p.integrator == name.upper() and p.engine_settings()["integrator"] == name.upper()
        err[name] = float(np.max(np.abs(_free(p) - fine)))
    assert err["RK4"] < err["Euler"] / 10.0
    assert err["implicitfast"] < 2.0 * err["Euler"] and err["implicit"] < 2.0 * err["Euler"]
    with pytest.raises(InvalidParameter, match="integrator"):
        backends.make("mujoco", integrator="rk4")


def test_reference_plant_has_only_the_normalised_profile():
    assert backends.make("reference", profile="normalised").profile == "normalised"
    for prof in ("native", "defaults"):
        with pytest.raises(InvalidParameter, match="profile"):
            backends.make("reference", profile=prof)


def test_state_fast_path_is_a_plain_frozen_plant_state():
    """``Plant.state()`` fills a ``PlantState`` without its __init__ (a bench win): same fields, copies, frozen."""
    import dataclasses

    from backends.base import PlantState

    with backends.make("reference", dt=1e-3) as p:
        p.reset(np.full(6, 0.1))
        p.step(np.zeros(6))
        s = p.state()
        q, qd = p._engine_q_qd()
    assert type(s) is PlantState and s.t == 1e-3
    assert np.array_equal(s.q, q) and np.array_equal(s.qd, qd) and s.q is not q and s.qd is not qd
    assert [f.name for f in dataclasses.fields(s)] == ["t", "q", "qd"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.t = 0.0
