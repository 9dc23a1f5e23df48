"""Non-singular fast terminal sliding mode (NFTSM) position law, eqs (12)-(25).

Readable numpy reference; the per-step path uses :mod:`core.position._kernels`.

With the effective multipliers ``k1, k2`` (``K1, K2`` for ``convention="literal"``,
``1/K1, 1/K2`` for ``"reciprocal"``, see :class:`core.params.NFTSMCParams`):

* surface (13):     ``s = e + k1 sig^g1(e) + k2 sig^g2(ed)``
* derivative (17):  ``sdot = ed + k1 g1 |e|^(g1-1) ed + k2 g2 |ed|^(g2-1) edd``
* equivalent (20):  ``tau_q = M qdd_d + C qd + G + xi_hat
  - M (k2 g2)^-1 [I + k1 g1 diag(|e|^(g1-1))] sig^(2-g2)(ed)``
  (non-singular since ``0 < 2 - g2 < 1``: ``ed / |ed|^(g2-1) = sig^(2-g2)(ed)``)
* reaching (21)/(25): ``tau_s = -M [m s + n Psi(s)]`` with ``Psi = fal(s, kappa, phi)``
  (25), ``sig^h(s)`` (22) or ``sgn(s)``.

Hence ``tau = M (qdd_d + a) + nle + xi_hat`` with the commanded error acceleration
``a = -(k2 g2)^-1 [1 + k1 g1 |e|^(g1-1)] sig^(2-g2)(ed) - m s - n Psi(s)``.

Overflow guard (documented reconstruction choice): before the powers, ``e`` and
``ed`` are clipped to ``+-ERR_CLIP`` (1e6 rad, rad/s; physically irrelevant) and
``a`` is clipped to ``+-ACC_CLIP`` (1e100); the power ``|e|^(g1-1)`` is capped
at ``POW_CLIP`` (1e100) so that large ``gamma1`` (any value > gamma2 is valid)
cannot overflow to inf and give ``inf * 0 = nan`` at ``ed = 0``.  With validated parameters every
intermediate is then finite, so ``tau`` is finite for every finite ``e, ed`` and
moderate ``qdd_d, M, nle, xi_hat``.  ``e = 0``, ``ed = 0`` and subnormals are
harmless because every exponent (``g1-1``, ``2-g2``, ``g2-1``, ``h``, ``kappa``) is > 0.
:func:`nftsmc_surface` and :func:`nftsmc_sdot` apply the same clip.
"""
from __future__ import annotations

import numpy as np

from core._validate import state_matrix, state_vector
from core.params import NFTSMCParams

__all__ = [
    "ERR_CLIP", "ACC_CLIP", "POW_CLIP",
    "nftsmc_surface", "nftsmc_sdot", "nftsmc_equivalent_accel", "nftsmc_reaching_accel",
    "nftsmc_accel", "nftsmc_equivalent_torque", "nftsmc_torque",
]

ERR_CLIP = 1.0e6
ACC_CLIP = 1.0e100
POW_CLIP = 1.0e100


def _pow_e(e: np.ndarray, g1: np.ndarray) -> np.ndarray:
    """``min(|e|^(g1-1), POW_CLIP)`` (e already clipped)."""
    with np.errstate(over="ignore"):
        return np.minimum(np.abs(e) ** (g1 - 1.0), POW_CLIP)


def _vec(name: str, x, n: int) -> np.ndarray:
    return state_vector(name, x, n)


def _clip(x: np.ndarray) -> np.ndarray:
    return np.clip(x, -ERR_CLIP, ERR_CLIP)


def _spow(x: np.ndarray, g: np.ndarray) -> np.ndarray:
    """sig^g(x) without validation (x already clipped)."""
    return np.abs(x) ** g * np.sign(x)


def nftsmc_surface(e, ed, params: NFTSMCParams) -> np.ndarray:
    """Sliding variable ``s`` of eq. (13) (convention from ``params``)."""
    n = params.dof
    e = _clip(_vec("e", e, n))
    ed = _clip(_vec("ed", ed, n))
    return e + params.k1 * (np.abs(e) * _pow_e(e, params.gamma1) * np.sign(e)) + params.k2 * _spow(ed, params.gamma2)


def nftsmc_sdot(e, ed, edd, params: NFTSMCParams) -> np.ndarray:
    """``ds/dt`` of eq. (17) (with the ``|ed|^(g2-1)`` typo of the text corrected)."""
    n = params.dof
    e = _clip(_vec("e", e, n))
    ed = _clip(_vec("ed", ed, n))
    edd = _vec("edd", edd, n)
    g1, g2 = params.gamma1, params.gamma2
    return (ed + params.k1 * g1 * _pow_e(e, g1) * ed
            + params.k2 * g2 * np.abs(ed) ** (g2 - 1.0) * edd)


def nftsmc_equivalent_accel(e, ed, params: NFTSMCParams) -> np.ndarray:
    """Error acceleration that makes ``sdot = 0`` in (17): the bracket of eq. (20).

    ``-(k2 g2)^-1 [1 + k1 g1 |e|^(g1-1)] sig^(2-g2)(ed)``
    """
    n = params.dof
    e = _clip(_vec("e", e, n))
    ed = _clip(_vec("ed", ed, n))
    g1, g2 = params.gamma1, params.gamma2
    return -(1.0 + params.k1 * g1 * _pow_e(e, g1)) * _spow(ed, 2.0 - g2) / (params.k2 * g2)


def nftsmc_reaching_accel(s, params: NFTSMCParams) -> np.ndarray:
    """``-(m s + n Psi(s))`` of (21)/(25); ``Psi`` = fal (25), sig^h (22) or sgn."""
    s = _vec("s", s, params.dof)
    if params.switching == "fal":
        a = np.abs(s)
        psi = np.where(a > params.phi, a ** params.kappa * np.sign(s),
                       s / params.phi ** (1.0 - params.kappa))
    elif params.switching == "sig":
        psi = _spow(s, params.h)
    else:
        psi = np.sign(s)
    return -(params.m * s + params.n * psi)


def nftsmc_accel(e, ed, params: NFTSMCParams) -> tuple[np.ndarray, np.ndarray]:
    """Commanded error acceleration ``a`` (clipped to ``+-ACC_CLIP``) and the surface ``s``."""
    s = nftsmc_surface(e, ed, params)
    a = nftsmc_equivalent_accel(e, ed, params) + nftsmc_reaching_accel(s, params)
    return np.clip(a, -ACC_CLIP, ACC_CLIP), s


def nftsmc_equivalent_torque(e, ed, qdd_d, M, nle, xi_hat, params: NFTSMCParams) -> np.ndarray:
    """Equivalent control ``tau_q`` of eq. (20) alone (no reaching term): ``sdot = 0`` if ``xi_hat = xi``."""
    n = params.dof
    M = state_matrix("M", M, n)
    a = nftsmc_equivalent_accel(e, ed, params)
    return M @ (_vec("qdd_d", qdd_d, n) + a) + _vec("nle", nle, n) + _vec("xi_hat", xi_hat, n)


def nftsmc_torque(e, ed, qdd_d, M, nle, xi_hat, params: NFTSMCParams, out=None) -> np.ndarray:
    """Joint torque of the DOB-NFTSMC law, eqs (19)-(22) / (25).

    ``tau = M (qdd_d + a) + nle + xi_hat`` with ``nle = C qd + G`` and ``a`` from
    :func:`nftsmc_accel`.  ``out`` (optional, shape ``(dof,)``) receives the result.
    """
    n = params.dof
    qdd_d = _vec("qdd_d", qdd_d, n)
    nle = _vec("nle", nle, n)
    xi_hat = _vec("xi_hat", xi_hat, n)
    M = state_matrix("M", M, n)
    a, _ = nftsmc_accel(e, ed, params)
    tau = M @ (qdd_d + a) + nle + xi_hat
    if out is None:
        return tau
    out[...] = tau
    return out
