"""Property 1: non-singularity of the NFTSMC law (20)/(22)/(25) versus the TSMC law.

The NFTSMC equivalent control (20) contains ``sig^(2-gamma2)(ed)`` with
``0 < 2 - gamma2 < 1`` and ``|e|^(gamma1-1)`` with ``gamma1 - 1 > 0``: no negative
power appears, so the torque is finite at ``e = 0``, ``ed = 0``, for subnormal and for
very large errors.  The TSMC law ``-beta r |e|^(r-1) ed`` (``0 < r < 1``) is singular as
``e -> 0`` with ``ed != 0``; :func:`test_tsmc_singularity_is_found` finds it.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, find, given, settings
from hypothesis import strategies as st
from strategies import budget, floats, nftsmc_gains, spd_matrices, state_vectors

from core.params import NFTSMCParams
from core.position import nftsmc_torque
from core.position._kernels import make_scratch, nftsmc_kernel
from core.position.surfaces import tsmc_equivalent

N = 3
SWITCHING = st.sampled_from(["fal", "sig", "sgn"])
MODERATE = st.lists(floats(-1e3, 1e3), min_size=N, max_size=N).map(np.array)


@st.composite
def law_inputs(draw):
    p = draw(nftsmc_gains(dof=N, switching=draw(SWITCHING),
                          convention=draw(st.sampled_from(["literal", "reciprocal"]))))
    return p, draw(state_vectors(N)), draw(state_vectors(N)), draw(MODERATE), draw(spd_matrices(N)), \
        draw(MODERATE), draw(MODERATE)


def _kernel(p, e, ed, qdd_d, M, nle, xi):
    s = np.zeros(N)
    tau = np.zeros(N)
    nftsmc_kernel(e, ed, qdd_d, M, nle, xi, np.ascontiguousarray(p.packed()), p.switching_code, s, tau,
                  make_scratch(N))
    return tau


@budget(ci=150)
@given(law_inputs())
@example((NFTSMCParams(gamma1=3.0, gamma2=1.5, K1=6.0, K2=5.0, dof=N), np.zeros(N), np.zeros(N), np.zeros(N),
          np.eye(N), np.zeros(N), np.zeros(N)))
@example((NFTSMCParams(gamma1=3.0, gamma2=1.5, K1=6.0, K2=5.0, dof=N), np.full(N, 5e-324),
          np.full(N, -5e-324), np.zeros(N), np.eye(N), np.zeros(N), np.zeros(N)))
@example((NFTSMCParams(gamma1=10.0, gamma2=1.99, K1=100.0, K2=1e-2, dof=N), np.full(N, 1.7976931348623157e308),
          np.full(N, -1.7976931348623157e308), np.zeros(N), np.eye(N), np.zeros(N), np.zeros(N)))
def test_nftsmc_torque_finite_everywhere(args):
    """(20)-(25) are finite for every finite state: ``e = 0``, ``ed = 0``, subnormal and
    huge ``e, ed`` (up to the float maximum), for the numpy reference and the kernel.
    Region: gain sets of ``strategies.nftsmc_gains`` (gamma1 <= 10, gains in
    [1e-2, 1e2]); ``qdd_d, nle, xi_hat`` in [-1e3, 1e3]; M SPD with eigenvalues in
    [0.05, 5].  (For gamma1 > ~52 see test_large_gamma1_overflow.)"""
    p, e, ed, qdd_d, M, nle, xi = args
    tau = nftsmc_torque(e, ed, qdd_d, M, nle, xi, p)
    assert np.all(np.isfinite(tau)), tau
    assert np.all(np.isfinite(_kernel(p, e, ed, qdd_d, M, nle, xi)))


def test_nftsmc_finite_at_the_tsmc_singularity():
    """At the TSMC singular set (e = 0, ed != 0) the NFTSMC equivalent control (20) is finite."""
    p = NFTSMCParams.paper_fig7()
    for ed in (1e-300, 1e-3, 1.0, 1e6):
        tau = nftsmc_torque([0.0], [ed], [0.0], np.eye(1), [0.0], [0.0], p)
        assert np.all(np.isfinite(tau))


@pytest.mark.parametrize("gamma2, K2", [(1.5, 5.0), (1.3, 5.0), (1.01, 0.01), (1.99, 100.0)])
def test_tsmc_singularity_is_found(gamma2, K2):
    """TSMC (Man et al. 1994), ``u_eq = -beta r |e|^(r-1) ed``, ``r = 1/gamma2``:
    hypothesis *finds* a state with ``|e|, |ed| <= 1`` whose control is non-finite or
    exceeds 1e12 (the singularity at e -> 0, ed != 0), and the NFTSMC law with the same
    gamma2, K2 is finite there.  The property asserts that it is found."""
    r = 1.0 / gamma2
    beta = K2 ** (-r)

    def singular(x):
        e, ed = x
        if ed == 0.0:
            return False
        u = tsmc_equivalent(e, ed, beta, r)
        return not (math.isfinite(u) and abs(u) < 1e12)

    e_, ed_ = find(st.tuples(st.floats(-1.0, 1.0, allow_subnormal=True), st.floats(-1.0, 1.0)), singular,
                   settings=settings(max_examples=2000, database=None))
    assert abs(e_) < 1e-6 and ed_ != 0.0
    p = NFTSMCParams(gamma1=3.0, gamma2=gamma2, K1=1.0, K2=K2, dof=1)
    assert np.all(np.isfinite(nftsmc_torque([e_], [ed_], [0.0], np.eye(1), [0.0], [0.0], p)))


@budget(ci=30, dev=100)
@given(floats(10.0, 200.0), floats(1e5, 1e300), st.sampled_from(["fal", "sig", "sgn"]))
@example(60.0, 1e300, "fal")
def test_large_gamma1_overflow(gamma1, e, switching):
    """Claim of core/position/nftsmc.py: 'with validated parameters every intermediate is
    finite, so tau is finite for every finite e, ed'.  Only gamma1 > gamma2 is validated.
    Counterexample (kept as @example): gamma1 = 60, e = 1e300 (clipped to 1e6), ed = 0:
    (1e6)^59 = inf and inf * sig^(2-g2)(0) = inf * 0 = NaN.
    Fixed by capping |e|^(gamma1-1) at POW_CLIP; kept as a regression case."""
    p = NFTSMCParams(gamma1=gamma1, gamma2=1.5, K1=1.0, K2=1.0, dof=1, switching=switching)
    tau = nftsmc_torque([e], [0.0], [0.0], np.eye(1), [0.0], [0.0], p)
    assert np.all(np.isfinite(tau)), tau
