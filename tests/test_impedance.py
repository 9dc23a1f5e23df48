"""Impedance filter (39)-(41): discretisations vs scipy.signal and the analytic step response."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from core.errors import InvalidParameter
from core.force.impedance import ImpedanceFilter, ImpedanceState, impedance_step, zoh_matrices
from core.force.params import ImpedanceParams

P = ImpedanceParams(m=1.0, b=60.0, k=100.0)
DT = 2e-4


def analytic_step(p: ImpedanceParams, df: float, t: np.ndarray) -> np.ndarray:
    """e(t) of m e'' + b e' + k e = df from rest (overdamped case, distinct real poles)."""
    disc = p.b**2 - 4 * p.m * p.k
    assert disc > 0
    s1 = (-p.b + np.sqrt(disc)) / (2 * p.m)
    s2 = (-p.b - np.sqrt(disc)) / (2 * p.m)
    ess = df / p.k
    return ess * (1 + (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s1 - s2))


def test_zoh_equals_scipy_cont2discrete():
    a = np.array([[0, 1], [-P.k / P.m, -P.b / P.m]])
    b = np.array([[0], [1 / P.m]])
    ad, bd, *_ = signal.cont2discrete((a, b, np.eye(2), np.zeros((2, 1))), DT, method="zoh")
    phi, gam = zoh_matrices(P.m, P.b, P.k, DT)
    np.testing.assert_allclose(phi, ad, rtol=0, atol=1e-13)  # both are expm of the same matrix
    np.testing.assert_allclose(gam, bd[:, 0], rtol=0, atol=1e-15)


def test_zoh_step_response_is_exact_at_samples():
    n = 5000
    e = ImpedanceFilter(P, DT, "zoh").response(np.full(n, 2.0))
    t = DT * np.arange(1, n + 1)
    # ZOH is exact for a constant input; only rounding accumulates (e ~ 2e-2 m)
    np.testing.assert_allclose(e, analytic_step(P, 2.0, t), rtol=0, atol=1e-12)


def test_semi_implicit_first_order_accuracy():
    t_end = 0.5
    errs = []
    for dt in (4e-4, 2e-4, 1e-4):
        n = int(round(t_end / dt))
        e = ImpedanceFilter(P, dt).response(np.full(n, 1.0))
        ref = analytic_step(P, 1.0, dt * np.arange(1, n + 1))
        errs.append(np.max(np.abs(e - ref)))
    ess = 1.0 / P.k
    # at the default dt the step response is within 1 % of e_ss (first-order method, fast pole 58 1/s)
    assert errs[1] < 0.01 * ess
    # and the error halves with dt (first order): ratio 2 +- 10 %
    for a, b in zip(errs[:-1], errs[1:]):
        assert 1.8 < a / b < 2.2


def test_steady_state_and_sign():
    # df > 0 (force too high) -> e = x_d - x_m > 0, i.e. the tool retreats; e_ss = df / k (41) at s -> 0
    s = ImpedanceState()
    for _ in range(50000):
        impedance_step(s, 3.0, P.m, P.b, P.k, DT)
    # after 10 s the slow pole (-1.7 1/s) has decayed to exp(-17) ~ 4e-8 of e_ss
    assert s.e == pytest.approx(3.0 / P.k, rel=1e-6)
    assert 0 < s.ed < 1e-8


def test_functional_zoh_matches_filter_and_bad_method():
    s1, s2 = ImpedanceState(0.01, -0.1), ImpedanceState(0.01, -0.1)
    f = ImpedanceFilter(P, DT, "zoh")
    for df in (1.0, -2.0, 0.5):
        f.step(s1, df)
        impedance_step(s2, df, P.m, P.b, P.k, DT, method="zoh")
    assert (s1.e, s1.ed) == (s2.e, s2.ed)
    with pytest.raises(InvalidParameter):
        impedance_step(s2, 1.0, P.m, P.b, P.k, DT, method="rk4")
    c = s1.copy()
    c.e = 5.0
    assert s1.e != 5.0
