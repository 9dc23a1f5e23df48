"""The AVIC loss readings (issue 8) as force laws: twins, independent checks, registration, bad input."""
from __future__ import annotations

import math

import numpy as np
import pytest

import backends
from backends.reference.force1d import COLUMNS, ForcePlant1D, SensorModel, run_force_1d
from backends.reference.force1d_kernel import law_of, loop_kernel
from core.errors import InvalidParameter
from core.force.contact import Plane
from core.force.controllers import LAWS, AVICController, make_force_controller
from core.force.impedance import semi_implicit_step
from core.force.params import ContactParams, EstimatorParams, RNNParams
from core.force.registry import entry
from core.force.variants.dampmap import AVICDampingMap, DampingMapParams
from core.force.variants.lookahead import AVICLookahead, LookaheadParams
from core.force.variants.refmodel import AVICRefModel, RefModelParams
from core.force.variants.rtrl import AVICRTRL, sensitivity_step
from core.hybrid import GrindingTask, HybridController
from core.model import RobotModel
from core.params import DOBParams, NFTSMCParams
from core.runner import run_closed_loop
from paper_repro.scenarios.fig10_1d import fig10_scenario

DT = 2e-4
KINDS = ("avic_lookahead", "avic_rtrl", "avic_refmodel", "avic_dampmap")
CLASSES = {"avic_lookahead": AVICLookahead, "avic_rtrl": AVICRTRL, "avic_refmodel": AVICRefModel,
           "avic_dampmap": AVICDampingMap}


@pytest.fixture(scope="module")
def scen():
    return fig10_scenario("b", t_event=0.15, ramp=0.1, T=0.35)


def test_registered_in_laws_and_in_the_compiled_loop():
    for kind in KINDS:
        assert LAWS[kind] is CLASSES[kind] and CLASSES[kind].kind == kind
        ctrl = make_force_controller(kind, DT)
        loop, buf, _ = law_of(ctrl)
        assert loop is loop_kernel(entry(kind)) and buf is ctrl.buffer
        assert entry(kind).step is type(ctrl).compiled_step
    loops = {law_of(make_force_controller(k, DT))[0] for k in KINDS}
    assert len(loops) == len(KINDS)  # one compiled loop per law


def test_lookahead_with_tau_zero_is_bitwise_avic(scen):
    a = scen.run(controller=AVICController(DT, estimator=scen.estimator)).to_numpy()
    b = scen.run(controller=AVICLookahead(DT, estimator=scen.estimator, law=LookaheadParams(tau=0.0))).to_numpy()
    assert np.array_equal(a, b)
    c = scen.run(controller=AVICLookahead(DT, estimator=scen.estimator, law=LookaheadParams(tau=0.02))).to_numpy()
    assert not np.array_equal(a[:, COLUMNS.index("K_d")], c[:, COLUMNS.index("K_d")])  # tau matters


@pytest.mark.parametrize("kind", KINDS)
def test_compiled_law_equals_readable_twin(scen, kind):
    from core.force.variants.loss_twin import LossLawTwin

    df_k = scen.run(controller=make_force_controller(kind, DT, estimator=scen.estimator))
    df_r = scen.run(controller=LossLawTwin(kind, DT, estimator=scen.estimator))
    for col in COLUMNS:
        a, b = df_k[col].to_numpy(), df_r[col].to_numpy()
        scale = max(1.0, float(np.max(np.abs(b))))
        # 1750 closed-loop steps; torch's expm1 vs the kernel's exp - 1 and summation order: rounding only
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * scale, err_msg=col)
    assert df_k["K_d"].std() > 1.0  # the network really adapted inside the compared window
    avic = scen.run(controller=AVICController(DT, estimator=scen.estimator))
    assert not np.array_equal(avic["K_d"].to_numpy(), df_k["K_d"].to_numpy())  # a law of its own


@pytest.mark.parametrize("kind", KINDS)
def test_compiled_loop_is_bitwise_the_readable_loop(kind):
    plant = ForcePlant1D(contact=ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055),
                         sensor=SensorModel(noise_std=0.05, resolution=0.05, delay_steps=1, seed=2))
    a, b = (run_force_1d(make_force_controller(kind, DT), plant, 15.0, 0.3, DT, compiled=c).to_numpy()
            for c in (True, False))
    assert np.array_equal(a, b) and np.max(a[:, COLUMNS.index("f_e")]) > 1.0


def test_rtrl_sensitivity_equals_finite_differences():
    """The propagated d(e, ed)/d(K_d, B_d) equals central differences of the filter run with K, B offset."""
    rng = np.random.default_rng(7)
    n, dt, m = 400, 2e-4, 1.0
    dfs = rng.normal(0.0, 5.0, n)
    ks = 100.0 + 50.0 * rng.random(n)
    bs = 45.0 + 20.0 * rng.random(n)
    e0, ed0 = 1e-3, -2e-2

    def run(dk, db):
        e, ed = e0, ed0
        for i in range(n):
            e, ed = semi_implicit_step(e, ed, dfs[i], m, bs[i] + db, ks[i] + dk, dt)
        return np.array([e, ed])

    s = (0.0, 0.0, 0.0, 0.0)
    e, ed = e0, ed0
    for i in range(n):
        s = sensitivity_step(*s, e, ed, dfs[i], m, bs[i], ks[i], dt)
        e, ed = semi_implicit_step(e, ed, dfs[i], m, bs[i], ks[i], dt)
    hk, hb = 1e-3, 1e-3  # 1e-5 of K, B: central-difference truncation ~ h^2 |d3e/dK3| << rounding/h ~ 1e-13/1e-3
    fd_k = (run(hk, 0.0) - run(-hk, 0.0)) / (2 * hk)
    fd_b = (run(0.0, hb) - run(0.0, -hb)) / (2 * hb)
    np.testing.assert_allclose([s[0], s[1]], fd_k, rtol=1e-6)  # rounding of e (~1e-16 / 2e-3 relative) x steps
    np.testing.assert_allclose([s[2], s[3]], fd_b, rtol=1e-6)
    assert abs(s[0]) > 1e-9 and abs(s[2]) > 1e-9  # a sensitivity that is not trivially zero


def test_rtrl_error_signal_is_the_one_step_rule_with_an_empty_memory():
    """With S = 0 the normalised error signal -dF S_Ke+ (M + dt B) / dt^2 is the one-step rule's dF e."""
    e, ed, df, m, b, k, dt = 3e-3, -0.04, -7.0, 1.0, 45.0, 100.0, 2e-4
    ske = sensitivity_step(0.0, 0.0, 0.0, 0.0, e, ed, df, m, b, k, dt)[0]
    assert -df * ske * (m + dt * b) / dt ** 2 == pytest.approx(df * e, rel=1e-12)


def test_damping_map_rises_with_the_error_and_is_bounded():
    ctrl = AVICDampingMap(DT, rnn=RNNParams(B_d0=45.0), law=DampingMapParams(rise=1.0, F_s=5.0))
    x = np.linspace(0.0, 200.0, 2001)
    b = ctrl.map_values(x)
    assert b[0] == 45.0 and np.all(np.diff(b) >= 0.0) and np.all(np.diff(b[:200]) > 0.0)
    assert np.all(b <= 90.0) and b[-1] == 90.0  # B_0 (1 + rise), reached in rounding once exp(-|dF|/F_s) < 1e-17
    assert np.array_equal(ctrl.map_values(-x), b)  # a map of |dF|
    assert np.all(AVICDampingMap(DT, law=DampingMapParams(B_0=400.0, rise=5.0)).map_values(x) <= 500.0)  # B_max


def test_damping_map_law_uses_the_map_and_learns_only_k():
    sc = fig10_scenario("a", T=0.3)
    rnn = RNNParams(damping_floor="none")
    ctrl = AVICDampingMap(DT, estimator=sc.estimator, rnn=rnn)
    out = sc.run(controller=ctrl)
    dfm = (out["f_meas"] - out["f_d"]).to_numpy()
    assert np.array_equal(out["B_d"].to_numpy(), ctrl.map_values(dfm))
    assert out["K_d"].std() > 1.0
    w2 = ctrl.views().theta[-rnn.n2:]  # the network's B output weights never learn (delta_B = 0)
    assert np.array_equal(w2, AVICController(DT, estimator=sc.estimator, rnn=rnn, learn=False).theta[-rnn.n2:])


def test_reference_model_is_critically_damped_second_order():
    """Held in contact at f = 10 N with f_d = 15 N, f_m rises from 0 like 15 (1 - (1 + w t) e^{-w t})."""
    law = RefModelParams()
    ctrl = AVICRefModel(DT, law=law, learn=False)
    ctrl.reset(0.055, 0.0)
    ctrl.step(0.0, 0.055, 0.0, 15.0)  # out of contact: the model is held at the measured 0 N
    n = 2500
    fm = np.empty(n)
    for i in range(n):
        ctrl.step(10.0, 0.055, 0.0, 15.0)
        fm[i] = ctrl.f_m
    w = law.omega_m
    t = DT * np.arange(1, n + 1)
    exact = 15.0 * (1.0 - (1.0 + w * t) * np.exp(-w * t))
    # semi-implicit Euler is first order: global error ~ w dt = 0.006 of the 15 N step (bound 2 w dt 15)
    np.testing.assert_allclose(fm, exact, rtol=0, atol=2 * w * DT * 15.0)
    assert np.all(np.diff(fm) >= 0.0) and fm.max() <= 15.0  # well damped: monotone, no overshoot


def test_laws_plug_into_the_hybrid_controller():
    """On the 6-DOF press every registered reading runs fused (its own copy of the hybrid kernel), bitwise
    equal to the staged composition; the look-ahead at tau = 0 is bitwise fused AVIC."""
    model = RobotModel()
    plane = Plane([0.5, 0.11, 0.20], [0.0, 0.0, -1.0])
    nft, dob = NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5), DOBParams(Y=20.0)

    def run(fc, T=0.3, staged=False):
        task = GrindingTask.press(plane, [0.5, 0.11, 0.20], f_d=15.0, duration=T)
        ctrl = HybridController(model, task, fc, nft, dob, dt=1e-3)
        fused = ctrl.fused
        if staged:
            ctrl.fused = False  # the same step, stage by stage from Python
        plant = backends.make("reference", dt=1e-3, contact=backends.Contact(plane, k_e=3500.0))
        return run_closed_loop(plant, ctrl, T, task.initial_configuration(model)), fused

    ref, f0 = run(make_force_controller("avic", 1e-3))
    la, f1 = run(AVICLookahead(1e-3, law=LookaheadParams(tau=0.0)))
    assert f0 and f1 and ref.equals(la)
    for kind in KINDS:
        out, fused = run(make_force_controller(kind, 1e-3))
        staged, _ = run(make_force_controller(kind, 1e-3), staged=True)
        assert fused and out.equals(staged) and np.all(np.isfinite(out.values)) and out.f_n.max() > 1.0


@pytest.mark.parametrize("cls, kw, name", [
    (LookaheadParams, {"tau": -0.01}, "tau"), (LookaheadParams, {"tau": 2.0}, "tau"),
    (LookaheadParams, {"tau": math.nan}, "tau"),
    (RefModelParams, {"zeta_m": 0.1}, "zeta_m"), (RefModelParams, {"omega_m": 0.0}, "omega_m"),
    (DampingMapParams, {"F_s": 0.0}, "F_s"), (DampingMapParams, {"rise": -1.0}, "rise"),
    (DampingMapParams, {"B_0": -5.0}, "B_0")])
def test_bad_parameters_name_parameter_value_and_range(cls, kw, name):
    with pytest.raises(InvalidParameter, match=name) as ei:
        cls(**kw)
    msg = str(ei.value)
    assert str(kw[name]) in msg and ("<" in msg or "finite" in msg)  # the value and the allowed range


def test_wrong_law_parameters_and_unknown_keywords_are_rejected():
    with pytest.raises(InvalidParameter, match="law"):
        AVICLookahead(DT, law=RefModelParams())
    with pytest.raises(InvalidParameter, match="law"):
        AVICRTRL(DT, law=LookaheadParams())
    with pytest.raises(TypeError):
        LookaheadParams(horizon=0.02)
    with pytest.raises(TypeError):
        make_force_controller("avic_rtrl", DT, tau=0.02)
    with pytest.raises(InvalidParameter, match="kind"):
        make_force_controller("avic_bptt", DT)
    est = EstimatorParams()
    assert make_force_controller("avic_refmodel", DT, estimator=est).estimator is est
