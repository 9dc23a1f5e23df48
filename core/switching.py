"""Switching functions of the sliding-mode laws (Fig. 3, eq. (23)) and ``sig``.

Vectorised numpy versions (the readable reference) validate their parameters and
accept anything array-like for ``s``; parameters may be scalars or arrays that
broadcast against ``s`` (per-joint values).  Every function has a numba
``@njit(cache=True)`` scalar twin ``<name>_scalar`` with the same arithmetic, for
use inside kernels (the twins do *not* validate: kernels get validated parameters
from :mod:`core.params`).

Definitions (element by element):

* ``sgn(s)``            -- sign, with ``sgn(0) = 0``
* ``sat(s, delta)``     -- ``clip(s / delta, -1, 1)``
* ``atan(s, eps)``      -- ``(2/pi) arctan(s / eps)``
* ``tanh(s, eps)``      -- ``tanh(s / eps)``
* ``theta(s, delta)``   -- ``s / (|s| + delta)``
* ``fal(s, kappa, phi)``-- Han's ADRC power function, eq. (23):
  ``|s|^kappa sgn(s)`` if ``|s| > phi`` else ``s / phi^(1-kappa)``, with
  ``0 < kappa < 1``, ``phi > 0`` (24).  Continuous at ``|s| = phi``.
* ``sig(x, gamma)``     -- ``|x|^gamma sgn(x)``, eq. (14); ``gamma >= 0``.

``sig`` is plain arithmetic: for ``gamma > 1`` and huge ``|x|`` it can overflow to
``inf`` like ``x**gamma`` does.  The control laws guard this themselves (see
:mod:`core.position.nftsmc`).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from core._validate import check_range, real_array
from core.errors import InvalidParameter

__all__ = [
    "sgn", "sat", "atan", "tanh", "theta", "fal", "sig",
    "sgn_scalar", "sat_scalar", "atan_scalar", "tanh_scalar", "theta_scalar",
    "fal_scalar", "sig_scalar", "SWITCHING_FUNCTIONS",
]


def _param(name: str, value: Any) -> np.ndarray:
    arr = real_array(name, value, "a finite real number or array")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(name, value, "finite values")
    return arr


def _arg(s: Any) -> np.ndarray:
    return real_array("s", s, "a real number or array")


def _out(x: np.ndarray) -> np.ndarray | float:
    return float(x) if x.ndim == 0 else x


# --------------------------------------------------------------------------- numpy
def sgn(s: Any) -> np.ndarray | float:
    """Sign function, ``sgn(0) = 0`` (the discontinuous law of DOB-SMC)."""
    return _out(np.sign(_arg(s)))


def sat(s: Any, delta: Any) -> np.ndarray | float:
    """Saturation ``sat(s/delta) = clip(s/delta, -1, 1)``, ``delta > 0`` (Fig. 3)."""
    d = _param("delta", delta)
    check_range("delta", d, lo=0.0, original=delta)
    return _out(np.clip(_arg(s) / d, -1.0, 1.0))


def atan(s: Any, eps: Any) -> np.ndarray | float:
    """``(2/pi) arctan(s/eps)``, ``eps > 0`` (Fig. 3)."""
    e = _param("eps", eps)
    check_range("eps", e, lo=0.0, original=eps)
    return _out((2.0 / np.pi) * np.arctan(_arg(s) / e))


def tanh(s: Any, eps: Any) -> np.ndarray | float:
    """``tanh(s/eps)``, ``eps > 0`` (Fig. 3)."""
    e = _param("eps", eps)
    check_range("eps", e, lo=0.0, original=eps)
    return _out(np.tanh(_arg(s) / e))


def theta(s: Any, delta: Any) -> np.ndarray | float:
    """Continuous approximation ``s / (|s| + delta)``, ``delta > 0`` (Fig. 3)."""
    d = _param("delta", delta)
    check_range("delta", d, lo=0.0, original=delta)
    x = _arg(s)
    return _out(x / (np.abs(x) + d))


def fal(s: Any, kappa: Any, phi: Any) -> np.ndarray | float:
    """Han's power function, eq. (23), with the conditions (24) ``0<kappa<1``, ``phi>0``.

    ``fal(s) = |s|^kappa sgn(s)`` for ``|s| > phi`` and ``s / phi^(1-kappa)`` inside
    the boundary layer ``|s| <= phi`` (linear, finite slope ``phi^(kappa-1)``).
    """
    k = _param("kappa", kappa)
    check_range("kappa", k, lo=0.0, hi=1.0, original=kappa)
    p = _param("phi", phi)
    check_range("phi", p, lo=0.0, original=phi)
    x = _arg(s)
    a = np.abs(x)
    outer = np.power(a, k) * np.sign(x)
    inner = x / np.power(p, 1.0 - k)
    return _out(np.where(a > p, outer, inner))


def sig(x: Any, gamma: Any) -> np.ndarray | float:
    """``sig^gamma(x) = |x|^gamma sgn(x)`` element by element, eq. (14); ``gamma >= 0``."""
    g = _param("gamma", gamma)
    check_range("gamma", g, lo=0.0, lo_open=False, original=gamma)
    v = _arg(x)
    with np.errstate(over="ignore"):
        return _out(np.power(np.abs(v), g) * np.sign(v))


# --------------------------------------------------------------------------- numba twins
@njit(cache=True)
def sgn_scalar(s: float) -> float:
    if s > 0.0:
        return 1.0
    if s < 0.0:
        return -1.0
    return 0.0 * s  # 0.0 (keeps NaN as NaN)


@njit(cache=True)
def sat_scalar(s: float, delta: float) -> float:
    x = s / delta
    if x > 1.0:
        return 1.0
    if x < -1.0:
        return -1.0
    return x


@njit(cache=True)
def atan_scalar(s: float, eps: float) -> float:
    return (2.0 / math.pi) * math.atan(s / eps)


@njit(cache=True)
def tanh_scalar(s: float, eps: float) -> float:
    return math.tanh(s / eps)


@njit(cache=True)
def theta_scalar(s: float, delta: float) -> float:
    return s / (abs(s) + delta)


@njit(cache=True)
def fal_scalar(s: float, kappa: float, phi: float) -> float:
    a = abs(s)
    if a > phi:
        return a ** kappa * sgn_scalar(s)
    return s / phi ** (1.0 - kappa)


@njit(cache=True)
def sig_scalar(x: float, gamma: float) -> float:
    return abs(x) ** gamma * sgn_scalar(x)


#: name -> (vectorised function, number of extra parameters)
SWITCHING_FUNCTIONS = {
    "sgn": (sgn, 0),
    "sat": (sat, 1),
    "atan": (atan, 1),
    "tanh": (tanh, 1),
    "theta": (theta, 1),
    "fal": (fal, 2),
}
