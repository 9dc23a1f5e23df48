"""Property 7: the NDOB (5)-(11).  For a constant disturbance the estimation error decays
at least at the rate (11) guarantees; for a disturbance of bounded rate it stays within
the corresponding ultimate bound.

Setting: constant inertia ``M`` (so ``Mdot = 0``, ``zeta_M = 0`` in (7)), plant integrated
consistently with the observer's backward-Euler step: ``M (qd_k - qd_{k-1}) / dt = tau -
nle - xi_k``.  Discrete form of (11) for the implicit observer (derived in
docs/PROPERTY_TESTS.md): ``V_k <= V_{k-1} / (1 + dt rho)`` with ``rho =
DOBParams.guaranteed_rate(sigma, 0) = 2 lambda_min(Y) / sigma``, i.e. ``V_k <= V_0 (1 +
dt rho)^-k`` (-> ``exp(-rho t)`` as dt -> 0).
"""
from __future__ import annotations

import numpy as np
from hypothesis import example, given
from hypothesis import strategies as st
from strategies import budget, floats, log_floats, spd_matrices

from core.params import DOBParams
from core.position import dob_init, dob_lyapunov, dob_update

N = 3


def _run(M, Y, dt, xi_of_k, steps, seed):
    p = DOBParams(Y=Y, dof=N)
    rng = np.random.default_rng(seed)
    qd = rng.uniform(-1, 1, N)
    st_ = dob_init(qd, p)
    nle = rng.uniform(-5, 5, N)
    Minv = np.linalg.inv(M)
    out = []
    for k in range(1, steps + 1):
        tau = rng.uniform(-10, 10, N)
        xi = xi_of_k(k)
        qd = qd + dt * Minv @ (tau - nle - xi)
        xi_hat = dob_update(st_, tau, qd, M, nle, dt, p)
        out.append((xi - xi_hat, xi, float(np.max(np.abs(p.Y @ qd)))))
    return p, out


@st.composite
def gains(draw):
    if draw(st.booleans()):
        return draw(log_floats(0.1, 500.0))
    return draw(spd_matrices(N, 0.1, 500.0))


@budget(ci=40, dev=200)
@given(spd_matrices(N, 0.05, 5.0), gains(), log_floats(1e-4, 1e-1),
       st.lists(floats(-100, 100), min_size=N, max_size=N), st.integers(0, 2**31))
def test_constant_disturbance_decay_rate(M, Y, dt, xi0, seed):
    """Constant xi: ``V_do`` (10) satisfies ``V_k <= V_{k-1} / (1 + dt rho)`` every step.
    Region: M SPD with eigenvalues in [0.05, 5], Y a scalar or SPD matrix with eigenvalues
    in [0.1, 500], dt in [1e-4, 0.1], |xi| <= 100."""
    xi = np.array(xi0)
    sigma = float(np.linalg.eigvalsh(M)[-1])
    p, out = _run(M, Y, dt, lambda k: xi, 60, seed)
    rho = p.guaranteed_rate(sigma, 0.0)
    assert rho > 0
    V_prev = dob_lyapunov(xi, M, p)  # xi_hat(0) = 0
    for xt, _, _ in out:
        V = dob_lyapunov(xt, M, p)
        assert V <= V_prev / (1.0 + dt * rho) * (1 + 1e-9) + 1e-12 * (1 + V_prev)
        V_prev = V


@budget(ci=40, dev=200)
@given(spd_matrices(N, 0.05, 5.0), log_floats(0.1, 500.0), log_floats(1e-4, 1e-2), floats(0.0, 100.0),
       st.lists(floats(0.0, 50.0), min_size=N, max_size=N), st.integers(0, 2**31))
@example(np.eye(N), 486.9675251658631, 0.01, 0.0, [0.0, 0.0, 0.0], 0)  # dev profile: 1.8e-12 vs bound 0
def test_bounded_rate_disturbance(M, c, dt, r, w, seed):
    """``xi_i(t) = (r / w_i) sin(w_i t)`` (so ``|dxi/dt| <= r sqrt(N)``), ``xi_tilde(0) = 0``:
    ``|xi_tilde(t)| <= sqrt(sigma / sigma_min) * sigma * r_max / c`` for all t, the ultimate
    bound of (9)-(11) with ``Y = c I``, ``zeta_M = 0``:
    ``dV/dt <= -omega |xi~|^2 + 2 sigma |xi~| |dxi/dt| / c^2``, ``omega = 2 / c``.
    Discretisation allowance: the bound uses ``r_max = r sqrt(N) (1 + 2 c dt / sigma_min)``.
    Region: as above, Y = c I with c in [0.1, 500], dt in [1e-4, 1e-2], r <= 100."""
    lam = np.linalg.eigvalsh(M)
    smin, sigma = float(lam[0]), float(lam[-1])
    wv = np.maximum(np.array(w), 1e-3)
    p, out = _run(M, c, dt, lambda k: (r / wv) * np.sin(wv * k * dt), 400, seed)
    r_max = r * np.sqrt(N) * (1.0 + 2.0 * c * dt / smin)
    bound = np.sqrt(sigma / smin) * sigma * r_max / c
    worst = max(float(np.linalg.norm(xt)) for xt, _, _ in out)
    # round-off floor: xi_hat = z - Y qd cancels two terms of size |Y qd| (up to ~3e4 here), so
    # float64 leaves ~eps |Y qd| even when the exact error is 0 (dev-profile counterexample below)
    floor = 1e-12 + 64 * np.finfo(float).eps * max(sc for _, _, sc in out)
    assert worst <= bound * (1 + 1e-9) + floor, (worst, bound, floor)
