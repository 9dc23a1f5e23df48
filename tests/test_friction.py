"""The plant-side Stribeck friction with thermal drift (issue 15 item 5).

Tolerances: the closed form is evaluated here with ``math`` in a different order than the
readable twin (numpy) and the compiled step (numba): they agree to 1e-13 relative (a few ulp of
the tanh/exp/pow evaluations).  The zero-mismatch option must reproduce the (2) plant bitwise
(same operations in the same order, ``co + 0 * exp() = co`` and ``x * 1.0 = x`` exactly).  The
compiled/readable closed loop agrees to 1e-9 rad as in tests/test_plant_step.py (numpy's SIMD
tanh/exp differ from libm by an ulp per step; the stable loop keeps that at round-off).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import backends
from core.errors import InvalidParameter, InvalidShape
from core.model import RobotModel
from core.plant_models import FrictionParams, StribeckFriction, stribeck_torque

SP = StribeckFriction(f_c=[1.0, 0.5, 0.2], f_s=[1.6, 0.9, 0.2], v_s=[0.1, 0.05, 0.2], f_v=[0.4, 0.1, 0.0],
                      delta=2.0, drift_c=-0.01, drift_v=-0.02, drift_until=20.0, eps=0.05, dof=3)


def _closed_form(sp, j, v, t):
    tc = min(t, sp.drift_until)
    kc, kv = 1.0 + sp.drift_c * tc, 1.0 + sp.drift_v * tc
    g = sp.f_c[j] + (sp.f_s[j] - sp.f_c[j]) * math.exp(-abs(v / sp.v_s[j]) ** sp.delta)
    return kc * g * math.tanh(v / sp.eps) + kv * sp.f_v[j] * v


@pytest.mark.parametrize("t", [0.0, 7.5, 20.0, 45.0])  # 45 s: beyond drift_until, the drift is held
@pytest.mark.parametrize("v", [0.0, 1e-3, 0.05, 0.1, -0.1, 0.3, -2.0])
def test_readable_twin_equals_the_closed_form(v, t):
    qd = np.full(3, v)
    got = stribeck_torque(qd, t, SP)
    for j in range(3):
        assert got[j] == pytest.approx(_closed_form(SP, j, v, t), rel=1e-13, abs=1e-15)


def test_closed_form_landmarks():
    """At qd = 0 no torque; well above v_s (and eps) the curve is k_c f_c + k_v f_v qd; at v_s
    (delta = 2) the hump is exp(-1) of the way from f_c to f_s; held after drift_until."""
    assert np.all(stribeck_torque(np.zeros(3), 3.0, SP) == 0.0)
    fast = stribeck_torque(np.full(3, 5.0), 10.0, SP)
    np.testing.assert_allclose(fast, 0.9 * SP.f_c + 0.8 * SP.f_v * 5.0, rtol=1e-12)
    at_vs = stribeck_torque(SP.v_s.copy(), 0.0, SP)
    np.testing.assert_allclose(at_vs, (SP.f_c + (SP.f_s - SP.f_c) / math.e) * np.tanh(SP.v_s / SP.eps)
                               + SP.f_v * SP.v_s, rtol=1e-13)
    held = np.full(3, 0.2)
    np.testing.assert_array_equal(stribeck_torque(held, 20.0, SP), stribeck_torque(held, 99.0, SP))
    np.testing.assert_allclose(stribeck_torque(-np.full(3, 0.2), 4.0, SP), -stribeck_torque(np.full(3, 0.2), 4.0, SP),
                               rtol=1e-15)  # odd in qd


@pytest.mark.parametrize("t", [0.0, 12.0, 40.0])
def test_compiled_plant_step_applies_the_closed_form(t):
    """The torque the compiled step subtracts (the plant's ``fric`` field), at the step's start time."""
    sp = StribeckFriction.mismatch_ur5()
    plant = backends.make("reference", dt=1e-3, friction=sp)
    assert plant.compiled
    qd0 = np.array([0.0, 0.02, -0.1, 0.13, -0.6, 1.5])
    plant.reset(np.array([0.0, -1.2, 1.5, -1.87, -1.57, 0.0]), qd0)
    plant._t = t
    plant.step(np.zeros(6))
    for j in range(6):
        assert plant._fv.fric[j] == pytest.approx(_closed_form(sp, j, qd0[j], t), rel=1e-13, abs=1e-15)


def _fig8_run(friction, compiled=True, T=1.5):
    from core.runner import Disturbance, run_closed_loop
    from paper_repro.scenarios import fig8_9 as f89

    model = RobotModel()
    plant = backends.make("reference", dt=f89.DT, friction=friction)
    plant.compiled = compiled
    df = run_closed_loop(plant, f89._controller("nftsmc", model), T, f89.reference(0.0)[0] + f89.OFFSET,
                         disturbances=[Disturbance(1.0, 0.3, tau=f89.TAU_DIST)])
    plant.close()
    return df


@pytest.mark.parametrize("compiled", [True, False])
def test_zero_mismatch_option_reproduces_the_nominal_trace_bitwise(compiled):
    nominal = FrictionParams.ur5_like()
    a = _fig8_run(nominal, compiled)
    b = _fig8_run(StribeckFriction.matching(nominal), compiled)
    assert a.shape == b.shape and len(a) == 1500
    np.testing.assert_array_equal(a.to_numpy(), b.to_numpy())


def test_the_mismatch_changes_the_trace_and_both_paths_agree():
    mm = StribeckFriction.mismatch_ur5()
    a, b = _fig8_run(mm, True), _fig8_run(mm, False)
    cols = [f"q{j}" for j in range(1, 7)]
    assert float(np.max(np.abs(a[cols].to_numpy() - b[cols].to_numpy()))) < 1e-9
    nom = _fig8_run(FrictionParams.ur5_like())
    assert float(np.max(np.abs(a[cols].to_numpy() - nom[cols].to_numpy()))) > 1e-6  # it is a different plant


def test_mismatch_is_explicitly_stable_at_1khz(rng):
    """The declared break-away level is the most the light last joint allows (docstring: margin 0.82)."""
    m = RobotModel()
    sp = StribeckFriction.mismatch_ur5()
    worst = np.zeros(6)
    for _ in range(100):
        worst = np.maximum(worst, sp.explicit_stability_margin(np.diag(m.mass(m.random_configuration(rng))), 1e-3))
    assert np.all(worst < 1.0) and worst[5] > 0.7, worst


def test_declared_mismatch_values():
    fp, sp = FrictionParams.ur5_like(), StribeckFriction.mismatch_ur5()
    co = fp.f_c + fp.f_o
    np.testing.assert_allclose(sp.f_c, 0.8 * co)
    np.testing.assert_allclose(sp.f_s, 1.5 * co)
    np.testing.assert_allclose(sp.f_v, 1.5 * fp.f_v)
    assert sp.factors(0.0) == (1.0, 1.0)
    assert sp.factors(30.0) == pytest.approx((0.85, 0.4)) == sp.factors(100.0)
    assert not sp.is_zero and StribeckFriction(dof=2).is_zero


@pytest.mark.parametrize("kw, name", [
    (dict(f_c=1.0, f_s=0.5), "f_s"),               # break-away below Coulomb
    (dict(f_c=-0.1), "f_c"),
    (dict(f_v=-1.0), "f_v"),
    (dict(v_s=0.0), "v_s"),
    (dict(v_s=-0.1), "v_s"),
    (dict(delta=0.0), "delta"),
    (dict(delta=11.0), "delta"),
    (dict(eps=0.0), "eps"),
    (dict(drift_until=0.0), "drift_until"),
    (dict(drift_v=-0.05, drift_until=20.0), "drift_v"),  # 1 - 0.05 * 20 = 0: the coefficient would vanish
    (dict(drift_c=float("nan")), "drift_c"),
    (dict(f_c=[1.0, 2.0]), "f_c"),                 # wrong length for dof = 6
    (dict(dof=0), "dof"),
])
def test_bad_parameters_raise_typed_errors_naming_the_parameter(kw, name):
    with pytest.raises((InvalidParameter, InvalidShape), match=name):
        StribeckFriction(**kw)


def test_unknown_keyword_and_wrong_plant_inputs():
    with pytest.raises(TypeError):
        StribeckFriction(stribeck_velocity=0.1)  # no **kwargs sink
    with pytest.raises(InvalidParameter, match="friction"):
        backends.make("reference", friction=StribeckFriction(dof=3))  # wrong dof for the 6-DOF arm
    with pytest.raises(InvalidParameter, match="fp"):
        StribeckFriction.matching("ur5_like")


def test_engines_native_friction_rejects_the_stribeck_model():
    """A native engine friction cannot represent the Stribeck curve: a typed error, not a silent (2)."""
    names = [n for n in ("mujoco", "pybullet", "dart") if n in backends.available()]
    if not names:
        pytest.skip("no engine installed")
    for name in names:
        with pytest.raises(InvalidParameter, match="friction"):
            backends.make(name, friction=StribeckFriction.mismatch_ur5(), native_friction=True)
