"""Property 10: the impedance closed loop (53), ``m s^2 + (b + b_e) s + (k + k_e)``, is
asymptotically stable exactly when its Routh conditions hold
(:func:`core.theory.routh_conditions`)."""
from __future__ import annotations

import numpy as np
from hypothesis import example, given
from hypothesis import strategies as st
from strategies import budget

from core.theory import characteristic_polynomial, routh_conditions

COEF = st.integers(-1000, 1000).map(float)


@budget(ci=300, dev=1000)
@given(st.integers(-1000, 1000).filter(lambda v: v != 0).map(float), COEF, COEF, COEF, COEF)
@example(1.0, 0.0, 0.0, 0.0, 1.0)    # b + b_e = 0: marginal (undamped), not stable
@example(1.0, 1.0, 0.0, 0.0, 0.0)    # k + k_e = 0: pole at 0, not stable
@example(-1.0, -1.0, -1.0, 0.0, 0.0)  # all negative: stable
def test_stable_iff_routh(m, b, k, b_e, k_e):
    """Eigenvalues of the state matrix ``[[0, 1], [-(k+k_e)/m, -(b+b_e)/m]]`` (built here,
    independently of core.theory) all have ``Re < 0`` iff ``routh_conditions`` is true.
    Region: integer-valued coefficients in [-1000, 1000], ``m != 0`` (then every
    non-zero real part is >= 1/(2*2000^2) in magnitude, far above rounding)."""
    A = np.array([[0.0, 1.0], [-(k + k_e) / m, -(b + b_e) / m]])
    re = np.linalg.eigvals(A).real
    stable = bool(np.all(re < -1e-9))
    assert stable == routh_conditions(m, b, k, b_e, k_e), (re, characteristic_polynomial(m, b, k, b_e, k_e))
