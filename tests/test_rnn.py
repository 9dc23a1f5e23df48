"""Recurrent variable-impedance network (60)-(62): numba kernel vs torch autograd; bounds."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from core.errors import InvalidParameter
from core.force.params import RNNParams
from core.force.rnn import (
    ImpedanceRNN,
    ImpedanceRNNLearner,
    RNNState,
    init_theta,
    rnn_config,
    rnn_forward,
    rnn_grad,
    rnn_online_step,
    rnn_twin_step,
    theta_slices,
    work_size,
)

TOL = 1e-12  # float64 kernel vs float64 torch: same formulas, only summation order / libm ulps differ


def _random_theta(p: RNNParams, rng: np.random.Generator) -> np.ndarray:
    th = init_theta(p)
    sl = theta_slices(p.n_in, p.n1, p.n2)
    th[sl["W"]] += rng.normal(0, 1.5, p.n1 * p.n2)  # wide spread: y of both signs -> both ELU branches
    th[sl["B"]] += rng.normal(0, 1.0, p.n2)
    th[sl["c"]] += rng.normal(0, 2.0, p.n1 * p.n_in)
    th[sl["b"]] *= rng.uniform(0.5, 2.0, p.n1)
    return th


CASES = [(1, 5, 6, 1.0, 1.0, 1000.0), (2, 4, 3, 0.7, 1.0, 1000.0), (1, 7, 5, 1.0, 80.0, 120.0)]


@pytest.mark.parametrize("n_in,n1,n2,alpha,kmin,kmax", CASES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_kernel_forward_and_gradient_equal_torch(n_in, n1, n2, alpha, kmin, kmax, seed):
    cen = np.linspace(-10, 10, n1)
    p = RNNParams(n_in=n_in, n1=n1, n2=n2, centers=cen, elu_alpha=alpha, K_min=kmin, K_max=kmax,
                  K_d0=min(max(100.0, kmin), kmax), seed=seed)
    rng = np.random.default_rng(100 + seed)
    th = _random_theta(p, rng)
    net = ImpedanceRNN(p, th)
    np.testing.assert_array_equal(net.theta(), th)
    cfg = rnn_config(p, dt=2e-4)
    n_neg = n_pos = n_clipped = 0
    for _ in range(8):
        x = rng.normal(0, 8, 2)
        z = rng.normal(0, 1, n2)
        d_k, d_b = rng.normal(0, 3, 2)
        h, y, o, g = np.zeros(n1), np.zeros(n2), np.zeros(n2), np.zeros(p.n_theta)
        kr, br = rnn_forward(cfg, th, x, z, h, y, o)
        rnn_grad(cfg, th, x, z, h, y, o, kr, br, d_k, d_b, g)
        net.zero_grad()
        kt, bt, yt, krt, brt = net(torch.tensor(x[:n_in]), torch.tensor(z))
        (d_k * kt + d_b * bt).backward()
        scale = max(1.0, abs(kr), abs(br))
        assert abs(kr - float(krt.detach())) <= TOL * scale and abs(br - float(brt.detach())) <= TOL * scale
        np.testing.assert_allclose(y, yt.detach().numpy(), rtol=0, atol=TOL)
        gt = net.flat_grad()
        np.testing.assert_allclose(g, gt, rtol=0, atol=TOL * max(1.0, np.max(np.abs(gt))))
        n_neg += int(np.sum(y < 0))
        n_pos += int(np.sum(y > 0))
        n_clipped += int(not (kmin <= kr <= kmax))
    assert n_neg > 0 and n_pos > 0  # both ELU branches exercised
    if kmin == 80.0:
        assert n_clipped > 0  # and the clamp mask (zero gradient) in the narrow-bound case


@pytest.mark.parametrize("learn_rbf,floor", [(False, "closed_loop"), (True, "impedance"), (True, "none")])
def test_online_step_equals_torch_reference(learn_rbf, floor):
    p = RNNParams(n_in=2, learn_rbf=learn_rbf, damping_floor=floor, eta=1e-3, momentum=0.3,
                  rate_basis="per_step")
    rng = np.random.default_rng(7)
    st = RNNState.initial(p)
    net = ImpedanceRNN(p, st.theta)
    vel_r, z_r = st.vel.copy(), st.z.copy()
    cfg, work = rnn_config(p), np.zeros(work_size(p))
    df_prev = 0.0
    for k in range(200):
        df = 6 * math.sin(0.05 * k) + rng.normal(0, 1)
        e, ed, kh = rng.normal(0, 0.02), rng.normal(0, 0.1), 3000 + 100 * rng.normal()
        assert rnn_online_step(cfg, st.theta, st.vel, st.z, work, df, df_prev, e, ed, kh, True) == 0
        kd_r, bd_r = rnn_twin_step(net, vel_r, z_r, df, df_prev, e, ed, kh, True)
        df_prev = df
        assert work[-4] == pytest.approx(kd_r, abs=TOL * 1e3) and work[-3] == pytest.approx(bd_r, abs=TOL * 1e3)
    # 200 coupled steps: accumulated rounding stays far below 1e-12 on O(1) weights
    np.testing.assert_allclose(st.theta, net.theta(), rtol=0, atol=TOL)
    np.testing.assert_allclose(st.vel, vel_r, rtol=0, atol=TOL)
    np.testing.assert_allclose(st.z, z_r, rtol=0, atol=TOL)
    sl = theta_slices(p.n_in, p.n1, p.n2)
    moved = np.abs(st.theta - init_theta(p)) > 0
    assert moved[sl["W"]].all() and moved[sl["c"]].any() == learn_rbf  # learning happened (and only where asked)


def test_initial_outputs():
    p = RNNParams()
    learner = ImpedanceRNNLearner(p, learn=False, dt=2e-4)
    kd, bd = learner.step(0.0, 0.0, 0.0, k_hat=0.0)
    assert kd == pytest.approx(p.K_d0, rel=1e-12) and bd == pytest.approx(p.B_d0, rel=1e-12)
    # stationary outputs over the basis range stay within 10 % of the initial impedance
    for df in (-15.0, 10.0):
        learner.reset()
        for _ in range(300):
            kd, bd = learner.step(df, 0.0, 0.0, k_hat=0.0)
        assert abs(kd / p.K_d0 - 1) < 0.1 and abs(bd / p.B_d0 - 1) < 0.1


SEQS = {
    "gaussian_1e3": lambda r, n: r.normal(0, 1e3, (n, 3)),
    "huge": lambda r, n: r.choice([-1e300, 1e300, -1e30, 1e30, 0.0], (n, 3)),
    "alternating_1e6": lambda r, n: np.stack([1e6 * (-1.0) ** np.arange(n)] * 3, axis=1) * r.uniform(0, 1, (n, 3)),
    "mixed": lambda r, n: r.normal(0, 1, (n, 3)) * 10.0 ** r.integers(-3, 8, (n, 3)),
}


@pytest.mark.parametrize("name", list(SEQS))
@pytest.mark.parametrize("floor", ["closed_loop", "impedance"])
def test_bounds_hold_for_any_finite_sequence(name, floor):
    p = RNNParams(eta=1e-2, momentum=0.9, learn_rbf=True, n_in=2, damping_floor=floor, zeta_min=0.5,
                  rate_basis="per_step")
    learner = ImpedanceRNNLearner(p)
    rng = np.random.default_rng(11)
    seq = SEQS[name](rng, 5000)
    kh = rng.choice([0.0, 3000.0, 1e9], 5000)
    ks, bs = np.empty(5000), np.empty(5000)
    for i, (df, e, ed) in enumerate(seq):
        ks[i], bs[i] = learner.step(df, e, ed, kh[i])
    th = learner.state.theta
    sl = theta_slices(p.n_in, p.n1, p.n2)
    assert np.all(np.isfinite(ks)) and np.all(np.isfinite(bs)) and np.all(np.isfinite(th))
    assert np.all((ks >= p.K_min) & (ks <= p.K_max)) and np.all(ks > 0)
    assert np.all((bs >= p.B_min) & (bs <= p.B_max)) and np.all(bs > 0)
    assert np.all(np.abs(th[sl["U"]]) <= p.u_max) and np.all(th[sl["b"]] >= p.width_min)
    assert np.all(np.abs(th[sl["w1"]]) <= p.wo_max) and np.all(np.isfinite(learner.state.z))


def test_non_finite_input_rejected_and_state_untouched():
    learner = ImpedanceRNNLearner(dt=2e-4)
    learner.step(1.0, 0.01, 0.0, 3000.0)
    before = learner.state.copy()
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(InvalidParameter) as info:
            learner.step(bad, 0.0, 0.0)
        assert info.value.name == "df"
    with pytest.raises(InvalidParameter):
        learner.step(1.0, math.nan, 0.0)
    np.testing.assert_array_equal(learner.state.theta, before.theta)
    # the kernel itself reports status 1 and leaves everything untouched
    p = learner.params
    s = before.copy()
    assert rnn_online_step(rnn_config(p, dt=2e-4), s.theta, s.vel, s.z, np.zeros(work_size(p)), math.nan, 0.0, 0.0,
                           0.0, 0.0, True) == 1
    np.testing.assert_array_equal(s.theta, before.theta)
    np.testing.assert_array_equal(s.z, before.z)


def test_learning_direction_lowers_stiffness_under_persistent_error():
    # near steady state e ~ dF / K_d, so delta_K = dF e > 0 and the rule must lower K_d (route (46))
    p = RNNParams(eta=1e-4, rate_basis="per_step")
    learner = ImpedanceRNNLearner(p)
    k0, _ = learner.step(2.0, 2.0 / p.K_d0, 0.0, 3000.0)
    for _ in range(2000):
        kd, _ = learner.step(2.0, 2.0 / p.K_d0, 0.0, 3000.0)
    assert kd < 0.9 * k0


# ----------------------------------------------------------------------------- issue 8 item 6 (b)
def _k_after(p, dt, T=0.05):
    """K_d after T seconds of a persistent error, stepping the learner every dt."""
    learner = ImpedanceRNNLearner(p, dt=dt)
    for _ in range(int(round(T / dt))):
        kd, _ = learner.step(2.0, 2.0 / p.K_d0, 0.0, 3000.0)
    return kd


def test_learning_speed_is_per_second_not_per_step():
    """The same eta must learn as fast per second at 1 kHz as at 5 kHz (the 6-DOF and 1-DOF plants).

    Per-step rates (the former reading) make the 1 kHz change 5x smaller at first (0.28 of the
    5 kHz change after 50 ms, measured: the change slows as K_d falls).  Per second the two differ
    only by the discretisation (momentum factor 0.05 at 5 kHz, ~0 at 1 kHz): 0.94, measured; the
    bounds 0.8-1.2 and < 0.4 separate the two readings with margin.
    """
    p = RNNParams()  # eta 0.05 /s
    k0 = p.K_d0
    d1, d5 = k0 - _k_after(p, 1e-3), k0 - _k_after(p, 2e-4)
    assert d5 > 10.0 and 0.8 < d1 / d5 < 1.2
    q = RNNParams(eta=0.05 * 2e-4, momentum=0.05, rate_basis="per_step")  # the same at 5 kHz, per step
    e1, e5 = k0 - _k_after(q, 1e-3), k0 - _k_after(q, 2e-4)
    assert e5 == pytest.approx(d5, rel=1e-6)  # per-step values equal up to rounding of eta dt, exp(-ln 20)
    assert e1 / e5 < 0.4


def test_per_second_rates_need_the_step_and_validate():
    with pytest.raises(InvalidParameter, match="dt"):
        ImpedanceRNNLearner(RNNParams())
    with pytest.raises(InvalidParameter, match="rate_basis"):
        RNNParams(rate_basis="per_minute")
    with pytest.raises(InvalidParameter, match="momentum"):
        RNNParams(momentum=1.5, rate_basis="per_step")
    assert RNNParams(momentum=1.5).momentum == 1.5  # a 1.5 s time constant is fine per second
