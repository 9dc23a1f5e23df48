"""A native workpiece that moves (along its normal) or stiffens between steps, as Fig. 10b/c do, on every engine.

Under ``profile="native"`` an analytic ``Contact`` set mid-run is switched to native (as at construction) and
applied to the engine; switching native contact on or off mid-run, or turning the plane, is a typed error.
"""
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
F = 20.0


@pytest.fixture
def engine(backend_name):
    if backend_name not in ENGINES:
        pytest.skip("native contact is an option of the engine adapters (the reference plant has none)")
    return backend_name


def _press(p, model, n):
    for _ in range(n):
        st = p.state()
        J = model.jacobian(st.q)[:3]
        p.step(model.gravity(st.q) + J.T @ (F * DOWN - 300.0 * (J @ st.qd)) - st.qd)
    return float(p.contact.surface.signed_distance(model.fk(p.state().q)[0]))


def test_native_workpiece_stiffens_and_moves(engine):
    model = RobotModel()
    top = model.fk(Q0)[0] + 1e-3 * DOWN
    with backends.make(engine, contact=Contact(Plane(top, DOWN), 3500.0, 20.0), profile="native") as p:
        p.reset(Q0)
        _press(p, model, 300)
        p.contact = Contact(Plane(top, DOWN), 7000.0, 20.0)  # analytic on input: the profile makes it native
        assert p.contact.mode == "native"
        pen = _press(p, model, 300)
        # static press: penetration = F / k_e (measured within 0.1 %, 0.3 % and 0.7 % after 0.3 s, still settling)
        assert pen == pytest.approx(F / 7000.0, rel=1e-2)
        p.contact = Contact(Plane(top + 2e-3 * DOWN, DOWN), 7000.0, 20.0)  # the surface recedes 2 mm
        pen = _press(p, model, 400)
        assert pen == pytest.approx(F / 7000.0, rel=1e-2)
        assert -p.contact_force_true()[2] == pytest.approx(F, rel=1e-2)


def test_native_contact_cannot_be_switched_or_turned_mid_run(engine):
    model = RobotModel()
    top = model.fk(Q0)[0]
    with backends.make(engine, contact=Contact(Plane(top, DOWN), 3500.0, 0.0, mode="native")) as p:
        p.reset(Q0)
        for bad in (None, Contact(Plane(top, DOWN), 3500.0, 0.0, mode="analytic"),
                    Contact(Plane(top, np.array([0.0, 0.6, -0.8])), 3500.0, 0.0, mode="native")):
            with pytest.raises(InvalidParameter, match="contact"):
                p.contact = bad
    with backends.make(engine, contact=Contact(Plane(top, DOWN), 3500.0, 0.0)) as p:
        with pytest.raises(InvalidParameter, match="contact"):
            p.contact = Contact(Plane(top, DOWN), 3500.0, 0.0, mode="native")
        p.contact = None  # analytic contact changes freely
        p.contact = Contact(Plane(top, DOWN), 5000.0, 0.0)


def test_a_receding_workpiece_ramp_keeps_contact(engine):
    """Fig. 10c's event on native contact: the plane recedes 10 mm over 0.2 s under a 15 N press.  The force
    dips (the tool must catch up) but contact never opens: measured minima 6.6-6.7 N on every engine (DART gave
    0 N, contact opening and closing every step, when the workpiece frame was teleported instead)."""
    model = RobotModel()
    top = model.fk(Q0)[0] + 1e-3 * DOWN
    with backends.make(engine, contact=Contact(Plane(top, DOWN), 3500.0, 0.0), profile="native") as p:
        p.reset(Q0)
        f = []
        for k in range(900):
            st = p.state()
            J = model.jacobian(st.q)[:3]
            p.step(model.gravity(st.q) + J.T @ (15.0 * DOWN - 100.0 * (J @ st.qd)) - st.qd)
            if 300 <= k < 500:
                p.contact = Contact(Plane(top + 0.01 * (k - 299) / 200 * DOWN, DOWN), 3500.0, 0.0)
            f.append(p.contact_force_true() @ DOWN)
    f = np.array(f)
    assert f[300:].min() > 5.0
    assert f[-1] == pytest.approx(15.0, rel=2e-2)
