"""Closed forms of the stability and steady-state analysis: eqs (35), (36), (37), (45), (53).

Plus one discrete-time quantity the paper's continuous analysis does not have:
:func:`layer_step_gain`, which says whether a sampled NFTSMC loop can enter the
``fal`` boundary layer at all (docs/RECONSTRUCTION.md, P section 11).

All functions validate their inputs and raise :class:`core.errors.InvalidParameter`.
"""
from __future__ import annotations

from typing import Any

import numpy as np
import scipy.special

from core._validate import as_float, check_range
from core.errors import InvalidParameter, InvalidShape

__all__ = [
    "reaching_time_bound", "nftsmc_reaching_time", "sliding_time", "total_time_bound",
    "steady_state_force_error", "characteristic_polynomial", "routh_conditions",
    "natural_frequency_damping", "surface_gain", "layer_step_gain",
]


def _num(name: str, value: Any, lo: float | None = None, hi: float | None = None,
         lo_open: bool = True, hi_open: bool = True) -> float:
    """``as_float`` plus, when ``lo`` or ``hi`` is given, ``check_range``."""
    v = as_float(name, value)
    if lo is not None or hi is not None:
        check_range(name, v, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open)
    return v


def _vals(name: str, value: Any, lo: float | None = None, hi: float | None = None,
          lo_open: bool = True, original: Any = None) -> np.ndarray:
    """``_arr`` plus, when ``lo`` or ``hi`` is given, ``check_range``."""
    a = _arr(name, value)
    if lo is not None or hi is not None:
        check_range(name, a, lo=lo, hi=hi, lo_open=lo_open, original=original)
    return a


def _arr(name: str, value: Any) -> np.ndarray:
    if isinstance(value, bool):
        raise InvalidParameter(name, value, "a finite real number or array")
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidParameter(name, value, "a finite real number or array", str(exc)) from None
    if not np.all(np.isfinite(a)):
        raise InvalidParameter(name, value, "finite values")
    return a


def reaching_time_bound(V0: float, Theta1: float, Theta2: float, psi: float) -> float:
    """Lemma 2 bound (35): ``t_m <= ln((Theta1 V0^(1-psi) + Theta2)/Theta2) / (Theta1 (1-psi))``.

    Valid for ``dV/dt + Theta1 V + Theta2 V^psi <= 0`` (34), ``Theta1, Theta2 > 0``,
    ``0 < psi < 1``, ``V0 >= 0``.
    """
    v = _num("V0", V0, lo=0.0, lo_open=False)
    t1 = _num("Theta1", Theta1, lo=0.0)
    t2 = _num("Theta2", Theta2, lo=0.0)
    p = _num("psi", psi, lo=0.0, hi=1.0)
    return float(np.log1p(t1 * v ** (1.0 - p) / t2) / (t1 * (1.0 - p)))


def nftsmc_reaching_time(s0, lambda1: float, lambda2: float, h: float) -> float:
    """NFTSMC reaching-time bound (36) with ``V0 = |s0|^2 / 2``.

    From ``dV/dt <= -2 lambda1 V - 2^((1+h)/2) lambda2 V^((1+h)/2)`` (Lemma 1, uniform
    ``h``): (35) with ``Theta1 = 2 lambda1``, ``Theta2 = 2^((1+h)/2) lambda2``,
    ``psi = (1+h)/2``, i.e.
    ``t_r <= ln[(2 lambda1 V0^((1-h)/2) + 2^((1+h)/2) lambda2) / (2^((1+h)/2) lambda2)] / (lambda1 (1-h))``.
    ``lambda1 = min phi_1``, ``lambda2 = min phi_2`` of (32) must be > 0.
    """
    s = _arr("s0", s0)
    l1 = _num("lambda1", lambda1, lo=0.0)
    l2 = _num("lambda2", lambda2, lo=0.0)
    hh = _num("h", h, lo=0.0, hi=1.0)
    V0 = 0.5 * float(np.sum(s * s))
    psi = 0.5 * (1.0 + hh)
    return reaching_time_bound(V0, 2.0 * l1, 2.0 ** psi * l2, psi)


def surface_gain(ed, K2, gamma2) -> np.ndarray | float:
    """``Lambda = k2 gamma2 |ed|^(gamma2 - 1)``: the factor in ``sdot = -Lambda (m s + n fal(s) - d)``.

    ``K2`` here is the effective multiplier ``k2`` of (13) (``NFTSMCParams.k2``, after the
    gain convention).  Element-wise over arrays; ``ed = 0`` gives 0 (``gamma2 > 1``).
    """
    e = _arr("ed", ed)
    k2 = _vals("K2", K2, lo=0.0)
    g2 = _vals("gamma2", gamma2, lo=1.0, hi=2.0)
    out = k2 * g2 * np.abs(e) ** (g2 - 1.0)
    return float(out) if out.ndim == 0 else out


def layer_step_gain(dt: float, Lambda, m, n, kappa, phi) -> np.ndarray | float:
    """Discrete gain ``nu = dt Lambda (m + n phi^(kappa - 1))`` of the ``fal`` boundary layer.

    Inside ``|s| <= phi`` the law (25) is linear, ``fal(s) = phi^(kappa-1) s``, so one
    sample-and-hold step of ``sdot = -Lambda (m s + n fal(s))`` maps
    ``s -> (1 - nu) s`` to first order.  For ``nu < 1`` the layer is entered and ``s``
    decays monotonically, for ``1 <= nu < 2`` with alternating sign; for ``nu >= 2`` the
    layer repels: ``s`` settles into a period-2 cycle *outside* ``|s| <= phi`` (a
    quasi-sliding band wider than the layer), the reaching bound (36) no longer applies
    and the torque chatters with amplitude ``~ 2 (m |s| + n |s|^kappa)`` although ``fal``
    is continuous.  Found by the fuzz campaign (property_tests P2, P6).  ``Lambda``
    from :func:`surface_gain`; element-wise over arrays.
    """
    h = _num("dt", dt, lo=0.0)
    lam = _vals("Lambda", Lambda, lo=0.0, lo_open=False)
    mm = _vals("m", m, lo=0.0)
    nn = _vals("n", n, lo=0.0)
    kap = _vals("kappa", kappa, lo=0.0, hi=1.0)
    ph = _vals("phi", phi, lo=0.0)
    out = h * lam * (mm + nn * ph ** (kap - 1.0))
    return float(out) if out.ndim == 0 else out


def sliding_time(e0, K1, K2, gamma1, gamma2, convention: str = "literal") -> np.ndarray | float:
    """Sliding-phase time (37) per joint, from ``|e(t_r)| = |e0|`` to 0 on ``s = 0``.

    On the literal surface (13), ``|ed| = ((|e| + K1 |e|^g1) / K2)^(1/g2)`` and
    ``t_s = int_0^|e0| de/|ed|``::

        t_s = K2^(1/g2) |e0|^a / a * 2F1(1/g2, a/(g1-1); 1 + a/(g1-1); -K1 |e0|^(g1-1)),
        a = 1 - 1/g2

    (scipy.special.hyp2f1).  ``convention="reciprocal"`` replaces ``K1 -> 1/K1``,
    ``K2 -> 1/K2``.  Domain of the formula: ``K1, K2 > 0``, ``g1 > 1``, ``g2 > 1``
    (the controller additionally needs (16)).  Arguments broadcast; returns a float
    for scalar input.
    """
    e = np.abs(_arr("e0", e0))
    k1 = _vals("K1", K1, lo=0.0, original=K1)
    k2 = _vals("K2", K2, lo=0.0, original=K2)
    g1 = _vals("gamma1", gamma1, lo=1.0, original=gamma1)
    g2 = _vals("gamma2", gamma2, lo=1.0, original=gamma2)
    if convention == "reciprocal":
        k1, k2 = 1.0 / k1, 1.0 / k2
    elif convention != "literal":
        raise InvalidParameter("convention", convention, "'literal' or 'reciprocal'")
    try:
        e, k1, k2, g1, g2 = np.broadcast_arrays(e, k1, k2, g1, g2)
    except ValueError as exc:
        raise InvalidShape("e0", e0, "arguments broadcastable against each other", str(exc)) from None
    a = 1.0 - 1.0 / g2
    b = a / (g1 - 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (k2 ** (1.0 / g2) * e ** a / a
             * scipy.special.hyp2f1(1.0 / g2, b, 1.0 + b, -k1 * e ** (g1 - 1.0)))
    t = np.where(e == 0.0, 0.0, t)
    return float(t) if t.ndim == 0 else t


def total_time_bound(t_r: float, e_tr, K1, K2, gamma1, gamma2, convention: str = "literal") -> float:
    """``T_r = t_r + max_i t_s,i`` (37)."""
    tr = _num("t_r", t_r, lo=0.0, lo_open=False)
    return tr + float(np.max(sliding_time(e_tr, K1, K2, gamma1, gamma2, convention)))


def steady_state_force_error(m: float, b: float, k: float, k_e: float, x_e: float, x_d: float,
                             f_d: float) -> float:
    """Steady-state force error (45): ``Delta f_ss = k [k_e (x_d - x_e) - f_d] / (k + k_e)``.

    Final-value theorem on (43) for steps in ``x_d, x_e, f_d``; ``m`` does not enter the
    limit but is validated because the theorem needs the closed loop (53) stable:
    ``m > 0``, ``b > 0`` (with ``b_e >= 0``), ``k >= 0``, ``k_e > 0``.  Assumes the tool
    stays in contact (linear model (38)).
    """
    _num("m", m, lo=0.0)
    _num("b", b, lo=0.0)
    kk = _num("k", k, lo=0.0, lo_open=False)
    ke = _num("k_e", k_e, lo=0.0)
    xe = as_float("x_e", x_e)
    xd = as_float("x_d", x_d)
    fd = as_float("f_d", f_d)
    return kk * (ke * (xd - xe) - fd) / (kk + ke)


def characteristic_polynomial(m: float, b: float, k: float, b_e: float, k_e: float) -> np.ndarray:
    """Closed-loop characteristic polynomial (52)/(53): ``[m, b + b_e, k + k_e]`` (descending powers)."""
    vals = [as_float(nm, v) for nm, v in (("m", m), ("b", b), ("k", k), ("b_e", b_e), ("k_e", k_e))]
    mm, bb, kk, be, ke = vals
    return np.array([mm, bb + be, kk + ke])


def routh_conditions(m: float, b: float, k: float, b_e: float, k_e: float) -> bool:
    """Routh-Hurwitz for (53): stable iff ``m > 0``, ``b + b_e > 0``, ``k + k_e > 0``.

    (For a second-order polynomial, all coefficients of one strict sign; with the
    physical ``m > 0`` this is the condition above.)
    """
    c = characteristic_polynomial(m, b, k, b_e, k_e)
    return bool(np.all(c > 0.0) or np.all(c < 0.0))


def natural_frequency_damping(m: float, b: float, k: float, b_e: float, k_e: float) -> tuple[float, float]:
    """``(omega_n, zeta)`` of (53): ``omega_n^2 = (k + k_e)/m``, ``2 zeta omega_n = (b + b_e)/m``."""
    c = characteristic_polynomial(m, b, k, b_e, k_e)
    if not routh_conditions(m, b, k, b_e, k_e) or c[0] <= 0.0:
        raise InvalidParameter("m, b, k, b_e, k_e", (m, b, k, b_e, k_e),
                               "m > 0, b + b_e > 0, k + k_e > 0 (stable closed loop (53))")
    wn = float(np.sqrt(c[2] / c[0]))
    return wn, float(c[1] / (2.0 * c[0] * wn))
