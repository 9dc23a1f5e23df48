"""Shared hypothesis strategies and the profile-scaled example budget.

Regions (stated once here, referred to by every property docstring):

* valid NFTSMC gain sets: (16) ``1 < gamma2 < 2``, ``gamma2 < gamma1 <= GAMMA1_MAX``;
  (15) ``K1, K2`` in ``[1e-2, 1e2]``; (21) ``m, n`` in ``[1e-2, 1e2]``, ``0 < h < 1``;
  (24) ``0 < kappa < 1``, ``phi`` in ``[1e-4, 1]``;
* environments: ``k_e`` in [500, 20000] N/m, ``b_e`` in [0, 200] N s/m,
  ``x_e`` in [-0.1, 0.1] m, ``f_d`` in [5, 50] N;
* initial errors ``|e0|, |ed0| <= 1`` (rad, rad/s); disturbances bounded by a drawn ``d_max``;
* P04's informative region: a ramped constant joint disturbance whose bound budget
  ``D = kappa |tau_d| / (ramp c)`` is drawn log-uniformly (:func:`budgeted_disturbances`).
"""
from __future__ import annotations

import os

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st

from core.params import NFTSMCParams

PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "dev")
FUZZ_MIN = 10_000
GAMMA1_MAX = 10.0


SHORT_FACTOR = 8


def budget(ci: int, dev: int | None = None, fuzz: int = FUZZ_MIN) -> settings:
    """``settings`` with a profile-scaled ``max_examples`` (``fuzz`` >= 10,000,
    ``fuzz-short`` = 8x ci)."""
    if PROFILE == "ci":
        n = ci
    elif PROFILE == "fuzz":
        n = max(fuzz, FUZZ_MIN)
    elif PROFILE == "fuzz-short":
        n = SHORT_FACTOR * ci
    else:
        n = dev if dev is not None else max(4 * ci, 50)
    return settings(max_examples=n)


def floats(lo: float, hi: float, **kw) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, **kw)


def log_floats(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Log-uniform-ish positive floats in [lo, hi] (shrinks towards lo)."""
    return floats(np.log10(lo), np.log10(hi)).map(lambda x: float(min(max(10.0 ** x, lo), hi)))


# ----------------------------------------------------------------------------- gains
@st.composite
def nftsmc_gains(draw, dof: int = 1, switching: str = "fal", convention: str = "literal",
                 K=(1e-2, 1e2), mn=(1e-2, 1e2), phi=(1e-4, 1.0), gamma1_max: float = GAMMA1_MAX,
                 h=(0.05, 0.95), kappa_eq_h: bool = False, gamma2=(1.01, 1.99)) -> NFTSMCParams:
    """A valid :class:`NFTSMCParams` (per-joint values) respecting (16) and (24)."""
    def vec(s):
        return np.array([draw(s) for _ in range(dof)])

    g2 = vec(floats(*gamma2))
    g1 = np.array([draw(floats(float(x) + 0.01, gamma1_max)) for x in g2])
    hh = vec(floats(*h))
    kap = hh.copy() if kappa_eq_h else vec(floats(0.05, 0.95))
    return NFTSMCParams(gamma1=g1, gamma2=g2, K1=vec(log_floats(*K)), K2=vec(log_floats(*K)),
                        m=vec(log_floats(*mn)), n=vec(log_floats(*mn)), h=hh, kappa=kap,
                        phi=vec(log_floats(*phi)), dof=dof, convention=convention, switching=switching)


@st.composite
def spd_matrices(draw, n: int, lo: float = 0.05, hi: float = 5.0) -> np.ndarray:
    """Symmetric positive-definite n x n with eigenvalues in [lo, hi] (random rotation)."""
    lam = np.array([draw(log_floats(lo, hi)) for _ in range(n)])
    seed = draw(st.integers(0, 2**32 - 1))
    q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((n, n)))
    m = (q * lam) @ q.T
    return 0.5 * (m + m.T)


# ----------------------------------------------------------------------------- states
#: any finite float: zero, subnormals, huge values
any_float = st.floats(allow_nan=False, allow_infinity=False, allow_subnormal=True)
special_floats = st.sampled_from([0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1e-300, 1e300,
                                  -1e300, 1.7976931348623157e308, -1.7976931348623157e308, 1.0, -1.0])
state_floats = st.one_of(special_floats, any_float)


def state_vectors(n: int) -> st.SearchStrategy[np.ndarray]:
    return st.lists(state_floats, min_size=n, max_size=n).map(lambda v: np.array(v, dtype=np.float64))


initial_errors = st.tuples(floats(-1.0, 1.0), floats(-1.0, 1.0))


# ----------------------------------------------------------------------------- environments
@st.composite
def environments(draw, b_e_max: float = 200.0) -> dict:
    """Contact environment (38) and force set-point: k_e 500-20000 N/m, b_e, x_e, f_d 5-50 N."""
    return {"k_e": draw(log_floats(500.0, 20000.0)), "b_e": draw(floats(0.0, b_e_max)),
            "x_e": draw(floats(-0.1, 0.1)), "f_d": draw(floats(5.0, 50.0))}


@st.composite
def bounded_disturbances(draw, d_max: float, n_harm: int = 3):
    """A smooth disturbance d(t) = sum a_i sin(w_i t + p_i) with sum |a_i| <= d_max; returns (a, w, p)."""
    a = np.array([draw(floats(-1.0, 1.0)) for _ in range(n_harm)])
    s = float(np.sum(np.abs(a)))
    a = a / s * d_max if s > 1.0 else a * d_max
    w = np.array([draw(floats(0.0, 20.0)) for _ in range(n_harm)])
    p = np.array([draw(floats(0.0, 2 * np.pi)) for _ in range(n_harm)])
    return a, w, p


@st.composite
def budgeted_disturbances(draw, kappa: float, budget_range: tuple[float, float], dof: int = 6,
                          c=(20.0, 500.0), ramp=(0.05, 0.2)):
    """``(c, tau_d, ramp)``: DOB gain ``Y = c I`` (log-uniform in ``c``), ramp time, and a constant joint
    disturbance of any direction whose P04 acceleration-residual budget
    ``D = kappa |tau_d| / (ramp c)`` (``kappa = sqrt(sigma/sigma_min) sigma / sigma_min`` of the held
    pose) is log-uniform in ``budget_range``: the draw is made in the quantity the bound depends on, so
    the region where the bound is informative is sampled over its whole range, not its 1e-4 corner."""
    cc = draw(log_floats(*c))
    rp = draw(floats(*ramp))
    u = np.array(draw(st.lists(floats(-1.0, 1.0), min_size=dof, max_size=dof)))
    u[draw(st.integers(0, dof - 1))] = draw(st.sampled_from((1.0, -1.0)))  # max-norm 1: every direction, no filter
    D = draw(log_floats(*budget_range))
    return cc, u / np.linalg.norm(u) * (D * cc * rp / kappa), rp
