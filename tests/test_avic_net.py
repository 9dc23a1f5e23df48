"""AVIC network variants (core/force/variants/net.py): compiled step vs readable torch twin, independent checks."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
from numba import njit
from numba.core import types

from backends.reference.force1d import COLUMNS, EnvironmentEvent, ForcePlant1D, run_force_1d
from backends.reference.force1d_kernel import law_of
from core.errors import InvalidParameter
from core.force.controllers import make_force_controller
from core.force.law import ForceLaw
from core.force.params import ContactParams, EstimatorParams, ImpedanceParams, RNNParams
from core.force.registry import entry_of
from core.force.rnn_kernels import R_THOFF, THETA, rnn_config
from core.force.variants import net as A
from core.force.variants.net import AVICNetController, AVICNetParams, avic_net_step
from core.force.variants.net_pieces import (
    cauchy_grad,
    cauchy_hidden,
    gauss_amplitude_grad,
    gauss_amplitude_hidden,
    rising_grad,
    rising_hidden,
)

DT = 2e-4
EST = EstimatorParams(k_e0=4000.0, x_e0=0.052)  # the calibrated inverse case of Fig. 10 (1-DOF)
PLANT = ForcePlant1D(contact=ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055),
                     events=(EnvironmentEvent(0.15, 0.0, k_e=5500.0),))
OAT = [("gauss_amplitude", "dF", "absolute"), ("cauchy", "dF", "absolute"), ("rising", "dF", "absolute"),
       ("gauss_centre", "e_edot", "absolute"), ("gauss_centre", "Kd_Bd", "absolute"),
       ("gauss_centre", "dF", "increments"), ("gauss_centre", "dF", "damping_only")]
CROSS = [("cauchy", "e_edot", "increments"), ("rising", "Kd_Bd", "damping_only"),
         ("gauss_amplitude", "dF_dFdot", "increments")]


def _rnn(net_input, **kw):
    base = dict(K_d0=100.0, B_d0=45.0, M_d=1.0, eta=2.0, n_in=A.N_IN[net_input], damping_floor="impedance",
                floor_reference="absolute")
    base.update(kw)
    return RNNParams(**base)


def _law(variant, learn=True, **kw):
    act, inp, out = variant
    return AVICNetController(DT, estimator=EST, rnn=_rnn(inp, **kw), net=AVICNetParams(act, inp, out), learn=learn)


# ----------------------------------------------------------------------------- twin
@pytest.mark.parametrize("variant", OAT + CROSS, ids=["/".join(v) for v in OAT + CROSS])
def test_compiled_step_equals_torch_twin(variant, rng):
    """Open loop on one input sequence (in and out of contact): x_c, K_d, B_d and the weights agree.

    Tolerance 1e-12 relative (the project's kernel-vs-reference bound): float64 kernel vs float64 torch,
    same formulas; the ELU (exp - 1 vs expm1) and summation order differ by ulps, which 300 learning steps
    at eta = 2 /s (weights move by 0.04-0.12) accumulate to at most 6.3e-14 relative on K_d, B_d and
    9e-16 on the weights (measured once over these variants).
    """
    from core.force.variants.net_twin import NetVariantTwin

    act, inp, out = variant
    learn_rbf = act != "gauss_amplitude" or A.N_IN[inp] == 1
    rnn = _rnn(inp, learn_rbf=learn_rbf)
    net = AVICNetParams(act, inp, out)
    ker = AVICNetController(DT, estimator=EST, rnn=rnn, net=net)
    ref = NetVariantTwin(DT, estimator=EST, rnn=rnn, net=net)
    x0 = 0.0545
    ker.reset(x0, 0.0)
    ref.reset(x0, 0.0)
    for k in range(300):
        f = 0.0 if k < 20 else 15.0 + 6.0 * math.sin(0.03 * k) + rng.normal(0, 1.0)
        x_m = x0 + 1e-3 * math.sin(0.01 * k)
        xd_m = 1e-3 * 0.01 * math.cos(0.01 * k) / DT
        a = ker.step(f, x_m, xd_m, 15.0)
        b = ref.step(f, x_m, xd_m, 15.0)
        assert a == pytest.approx(b, rel=1e-12, abs=1e-12)
        for s in ("K_d", "B_d", "e", "ed", "x_d"):
            assert ker.signals[s] == pytest.approx(ref.signals[s], rel=1e-12, abs=1e-12), s
    th0 = ker.initial_state().theta
    assert np.max(np.abs(ker.theta - th0)) > 1e-4  # learning happened
    np.testing.assert_allclose(ker.theta, ref.theta, rtol=1e-12, atol=1e-12)


# ----------------------------------------------------------------------------- independent checks
def _loop(fc, T=0.3):
    return run_force_1d(fc, PLANT, 15.0, T, DT)


@pytest.mark.parametrize("net_input", ["dF", "dF_dFdot"])
def test_template_reproduces_todays_avic_bitwise(net_input):
    """(gauss_centre, dF | dF_dFdot, absolute) built from the pieces is today's avic_step, bit for bit."""
    rnn = _rnn(net_input, learn_rbf=True)
    a = _loop(make_force_controller("avic", DT, estimator=EST, rnn=rnn))
    b = _loop(AVICNetController(DT, estimator=EST, rnn=rnn, net=AVICNetParams("gauss_centre", net_input)))
    assert a.equals(b) and a.f_e.max() > 10.0 and a.K_d.std() > 0.0


@pytest.mark.parametrize("learn, eta", [(False, 2.0), (True, 0.0)])
def test_increments_with_zero_network_output_is_aic_bitwise(learn, eta):
    """Output weights start at 0: without learning (or eta = 0) the law is AIC's fixed (k, b) exactly."""
    aic = _loop(make_force_controller("aic", DT, estimator=EST, impedance=ImpedanceParams(m=1.0, b=45.0, k=100.0)))
    inc = _loop(_law(("gauss_centre", "dF", "increments"), learn=learn, eta=eta))
    assert aic.equals(inc)
    moved = _loop(_law(("gauss_centre", "dF", "increments")))  # and with learning it is not AIC
    assert not np.array_equal(moved.K_d.to_numpy(), aic.K_d.to_numpy())


def test_gauss_amplitude_with_unit_heights_is_the_centred_gaussian_at_zero(rng):
    """c_i exp(-x^2/2b^2) with every c_i = 1 is exp(-(x - 0)^2/2b^2): with the same weights, the same law
    bit for bit (the initial fits differ only because the fit's input grid follows the centres)."""
    amp = _law(("gauss_amplitude", "dF", "absolute"), centers=np.ones(5))
    cen = _law(("gauss_centre", "dF", "absolute"), centers=np.zeros(5))
    for fc in (amp, cen):
        fc.reset(0.0545, 0.0)
    va, vc = amp.views(), cen.views()
    sl = THETA.bind(n_in=1, n1=5, n2=6).slice("c")
    va.theta[:] = vc.theta
    va.theta[sl] = 1.0
    va.z[:] = vc.z
    for k in range(400):
        f = 0.0 if k < 10 else 15.0 + rng.normal(0, 4.0)
        args = (f, 0.0545 + 1e-4 * math.sin(0.02 * k), 1e-3 * math.cos(0.02 * k), 15.0)
        assert amp.step(*args) == cen.step(*args)
    assert np.array_equal(va.theta[sl.stop:], vc.theta[sl.stop:]) and amp.K_d != 100.0


@pytest.mark.parametrize("tau", [None, 0.05, math.inf])
def test_damping_only_stiffness_decays_in_contact(tau):
    """K_d = max(K_min, K_d0 a^n), a = exp(-dt/tau), n = contact steps so far (tau None: B_d0/K_d0 = 0.45 s)."""
    rnn = _rnn("dF")
    fc = AVICNetController(DT, estimator=EST, rnn=rnn, net=AVICNetParams(outputs="damping_only", k_decay_time=tau))
    df = _loop(fc)
    n = np.cumsum(df.in_contact.to_numpy() > 0)
    t = rnn.B_d0 / rnn.K_d0 if tau is None else tau
    expect = np.maximum(rnn.K_min, rnn.K_d0 * np.exp(-DT / t) ** n)
    # repeated multiplication vs power: rounding grows with n (1500 steps), 1e-12 relative
    np.testing.assert_allclose(df.K_d.to_numpy(), expect, rtol=1e-12)
    assert n[-1] > 1000 and (tau != 0.05 or df.K_d.iloc[-1] == rnn.K_min)


def _hidden_loss(piece, cfg, theta, x, gh):
    h = np.zeros(gh.size)
    piece(cfg, theta, x, h)
    return float(gh @ h), h


@pytest.mark.parametrize("n_in", [1, 2])
@pytest.mark.parametrize("fwd, bwd", [(gauss_amplitude_hidden, gauss_amplitude_grad), (cauchy_hidden, cauchy_grad),
                                      (rising_hidden, rising_grad)], ids=["gauss_amplitude", "cauchy", "rising"])
def test_activation_gradient_equals_finite_differences(fwd, bwd, n_in, rng):
    """The backward piece (c and b slots) is the gradient of sum_i gh_i h_i: central differences, step 1e-6.

    Truncation O(step^2 h''') ~ 1e-12 and rounding ~ 1e-16/1e-6 = 1e-10 on O(1) values: atol 1e-7.
    """
    p = RNNParams(n_in=n_in, n1=5)
    cfg = rnn_config(p, dt=DT)
    b = THETA.bind(n_in=n_in, n1=5, n2=p.n2)
    theta = rng.normal(0, 3.0, b.size)
    sb = b.slice("b")
    theta[sb] = rng.uniform(2.0, 6.0, 5)
    x = rng.normal(0, 4.0, 2)
    gh = rng.normal(0, 1.0, 5)
    grad = np.zeros(b.size)
    ob = int(cfg[R_THOFF + THETA.index("b")])
    assert ob == sb.start
    h = np.zeros(5)
    fwd(cfg, theta, x, h)
    grad[sb] = gh  # dL/dh in the b slots (layer2_grad's convention)
    bwd(cfg, theta, x, h, grad)
    for q in list(range(b.slice("c").start, b.slice("c").stop)) + list(range(sb.start, sb.stop)):
        tp, tm = theta.copy(), theta.copy()
        tp[q] += 1e-6
        tm[q] -= 1e-6
        fd = (_hidden_loss(fwd, cfg, tp, x, gh)[0] - _hidden_loss(fwd, cfg, tm, x, gh)[0]) / 2e-6
        assert grad[q] == pytest.approx(fd, abs=1e-7), q
    assert np.any(np.abs(grad[: sb.stop]) > 1e-3)  # the check is not vacuous


def test_cauchy_and_rising_closed_forms():
    """Cauchy: 1 at the centre, 1/2 one width away; rising: 0 at the centre, 1 - e^(-1/2) one width away."""
    p = RNNParams(n_in=1, n1=5, centers=(-10, -5, 0, 5, 10), widths=(1.0, 2.0, 3.0, 4.0, 5.0))
    cfg, th = rnn_config(p, dt=DT), A.init_variant_theta(p, "gauss_centre", "absolute")
    for x0, i, hc, hr in ((0.0, 2, 1.0, 0.0), (8.0, 4, 0.5, -math.expm1(-0.5 * 4 / 25)), (-8.0, 0, 1 / 5, None)):
        h = np.zeros(5)
        cauchy_hidden(cfg, th, np.array([x0, 0.0]), h)
        assert h[i] == pytest.approx(hc, rel=1e-15) if x0 != 8.0 else h[i] == pytest.approx(1 / (1 + 4 / 25), 1e-15)
        if hr is not None:
            rising_hidden(cfg, th, np.array([x0, 0.0]), h)
            assert h[i] == pytest.approx(hr, abs=1e-16, rel=1e-15)


# ----------------------------------------------------------------------------- one law, one compiled function
def test_each_variant_is_its_own_compiled_function_with_only_its_pieces():
    steps = {avic_net_step(*v) for v in OAT + CROSS}
    assert len(steps) == len(OAT + CROSS) and all(hasattr(s, "py_func") for s in steps)
    lay = A.avic_net_layout("cauchy", "dF", "absolute")
    offs = [A._offset(lay, n) for n in ("learn", "k_raw", "b_raw", "var_off", "cfg", "in_scale", "in_ref", "base",
                                        "k_decay")]
    f = A._build_step(A.A_CA, A.I_DF, A.U_ABS, *offs)
    g = njit(f.py_func)  # an uncached copy, so that its LLVM IR can be inspected
    g.compile((types.float64[::1], types.float64, types.float64, types.float64, types.float64))
    ir = g.inspect_llvm(g.signatures[0])
    found = set(re.findall(r"(gauss_amplitude_hidden|cauchy_hidden|rising_hidden|gauss_hidden|cauchy_grad|"
                           r"rising_grad|gauss_amplitude_grad|gauss_hidden_grad)", ir))
    assert found == {"cauchy_hidden", "cauchy_grad"}  # the other activations were pruned at compile time


@pytest.mark.parametrize("variant", OAT, ids=["/".join(v) for v in OAT])
def test_compiled_1dof_loop_runs_the_registered_variants_bitwise(variant):
    fc = _law(variant)
    assert law_of(fc) is not None and entry_of(fc).step is type(fc).compiled_step
    frames = [run_force_1d(_law(variant), PLANT, 15.0, 0.3, DT, compiled=c) for c in (True, False)]
    assert list(frames[0].columns) == list(COLUMNS) and frames[0].equals(frames[1])
    assert frames[0].f_e.max() > 10.0


def test_any_combination_registers_itself_and_runs_in_the_compiled_loop():
    fc = _law(CROSS[0])
    assert entry_of(fc).cls is type(fc) and law_of(fc) is not None  # registered when its class was built
    frames = [run_force_1d(_law(CROSS[0]), PLANT, 15.0, 0.1, DT, compiled=c) for c in (True, False)]
    assert frames[0].equals(frames[1]) and np.all(np.isfinite(frames[0].to_numpy()))


def test_registry_and_protocol():
    fc = make_force_controller("avic_net", DT, estimator=EST, rnn=_rnn("e_edot"),
                               net=AVICNetParams(net_input="e_edot"))
    assert isinstance(fc, ForceLaw) and isinstance(fc, AVICNetController)
    assert fc.kind == "avic_net/gauss_centre/e_edot/absolute" and fc.layout.name.startswith("avic_net[")
    assert A.STEPS["gauss_centre/e_edot/absolute"] is type(fc).compiled_step
    assert "in_scale" in fc.layout.names and "base" not in fc.layout.names


@pytest.mark.parametrize("kw, name", [
    (dict(net=AVICNetParams), None),
    (dict(activation="gauss"), "activation"), (dict(net_input="e"), "net_input"), (dict(outputs="abs"), "outputs"),
    (dict(input_scale=-1.0), "input_scale"), (dict(k_decay_time=0.0), "k_decay_time"),
    (dict(k_decay_time=math.nan), "k_decay_time")])
def test_bad_parameters_are_named(kw, name):
    if name is None:
        with pytest.raises(InvalidParameter, match="net"):
            AVICNetController(DT, net="cauchy")
        with pytest.raises(InvalidParameter, match="rnn.n_in"):
            AVICNetController(DT, rnn=RNNParams(n_in=1), net=AVICNetParams(net_input="Kd_Bd"))
        with pytest.raises(TypeError):
            AVICNetParams(activaton="cauchy")
        return
    with pytest.raises(InvalidParameter) as info:
        AVICNetParams(**kw)
    assert info.value.name == name and str(list(kw.values())[0]) in str(info.value)


# ----------------------------------------------------------------------------- 6-DOF press
@pytest.mark.parametrize("variant", [("cauchy", "dF", "absolute"), ("gauss_centre", "dF", "increments")],
                         ids=["cauchy", "increments"])
def test_variant_plugs_into_hybrid_controller(variant):
    import backends
    from core.force.contact import Plane
    from core.hybrid import GrindingTask, HybridController
    from core.model import RobotModel
    from core.params import DOBParams, NFTSMCParams
    from core.runner import run_closed_loop

    model = RobotModel()
    surf = Plane([0.5, 0.11, 0.20], [0.0, 0.0, -1.0])
    task = GrindingTask.press(surf, [0.5, 0.11, 0.20], f_d=15.0, duration=0.6)
    act, inp, out = variant
    fc = AVICNetController(1e-3, rnn=_rnn(inp), net=AVICNetParams(act, inp, out))
    ctrl = HybridController(model, task, fc, NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5), DOBParams(Y=20.0),
                            dt=1e-3)
    plant = backends.make("reference", dt=1e-3, contact=backends.Contact(surf, k_e=3500.0))
    df = run_closed_loop(plant, ctrl, 0.6, task.initial_configuration(model))
    assert ctrl.fused and np.all(np.isfinite(df.values))  # registered: its own copy of the hybrid kernel
    assert df[df.t > 0.4].f_n.mean() > 5.0  # in contact and pressing
