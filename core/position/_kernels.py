"""numba kernels of the per-step position-loop path (no allocation inside).

The readable numpy versions in :mod:`core.position.nftsmc` and
:mod:`core.position.observer` are the reference; ``tests/test_nftsmc.py`` and
``tests/test_observer.py`` check kernel == reference to 1e-12 relative.

* :func:`nftsmc_kernel` -- eqs (13), (20)-(22)/(25): writes ``s`` and ``tau``.
* :func:`dob_implicit_kernel` -- the backward-Euler NDOB step of
  :func:`core.position.observer.dob_update` (backward Euler): forms
  ``M + dt Y`` in a scratch matrix, Cholesky-factorises it in place, solves by
  forward/back substitution, updates ``z`` in place and writes ``xi_hat``.
* :func:`controller_step` -- both in one call with packed buffers (few arguments,
  because numba's per-argument dispatch cost dominates at this size); this is what
  :class:`core.position.controller.DOBTrackingController` uses.

Packed NFTSMC parameters ``P`` (:meth:`core.params.NFTSMCParams.packed`), rows:
``k1, k2, gamma1, gamma2, m, n, h, kappa, phi, phi^(kappa-1)``.  ``mode``: 0 fal,
1 sig^h, 2 sgn.  Three ``pow`` per joint: ``|e|^(g1-1)``, ``|ed|^(2-g2)`` and the
fal/sig power; ``|e|^g1 = |e| |e|^(g1-1)`` and ``|ed|^g2 = |ed| (|ed| / |ed|^(2-g2))``
(exact to a few ulp, guarded at ``ed = 0``).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from core._linalg import cholesky_inplace, cholesky_solve, computed_torque
from core.position.nftsmc import ACC_CLIP, ERR_CLIP, POW_CLIP

__all__ = [
    "nftsmc_kernel", "dob_implicit_kernel", "controller_step", "make_scratch",
    "make_work", "make_const", "W_Z", "W_TAU_PREV", "W_XI", "W_S", "W_TAU", "W_FHAT",
]

#: the controller work buffer W (shape (n + len(WORK_ROWS), n)): rows 0..n-1 are the Cholesky factor,
#: then one named row of n values each (row ``n + W_*``)
WORK_ROWS = ("r", "w", "yq", "v", "z", "tau_prev", "xi", "s", "tau", "F_hat", "e", "ed")
W_R, W_W, W_YQ, W_V, W_Z, W_TAU_PREV, W_XI, W_S, W_TAU, W_FHAT, W_E, W_ED = range(len(WORK_ROWS))
#: rows of the packed NFTSMC parameters P (:meth:`core.params.NFTSMCParams.packed`)
P_ROWS = ("k1", "k2", "gamma1", "gamma2", "m", "n", "h", "kappa", "phi", "phi_pow")
P_K1, P_K2, P_G1, P_G2, P_M, P_N, P_H, P_KAPPA, P_PHI, P_PHIPOW = range(len(P_ROWS))


SCRATCH_ROWS = ("r", "w", "yq", "v")  # rows n + SC_* of make_scratch (rows 0..n-1: Cholesky factor)
SC_R, SC_W, SC_YQ, SC_V = range(len(SCRATCH_ROWS))


def make_scratch(n: int) -> np.ndarray:
    """Scratch buffer for the stand-alone kernels: ``(n + 4, n)`` float64."""
    return np.zeros((n + len(SCRATCH_ROWS), n), dtype=np.float64)


def make_work(n: int) -> np.ndarray:
    """Work buffer of :func:`controller_step`: ``(n + 12, n)``; row ``n + W_*`` holds the named vector."""
    return np.zeros((n + len(WORK_ROWS), n), dtype=np.float64)


def make_const(Y: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Constant buffer of :func:`controller_step`: ``Y`` (n rows) stacked on ``P`` (10 rows)."""
    return np.ascontiguousarray(np.vstack([Y, P]), dtype=np.float64)


@njit(cache=True)
def _nftsmc_joint(ei, edi, P, i, mode):
    """(s_i, a_i) for one joint: surface (13) and commanded error acceleration."""
    ei = min(max(ei, -ERR_CLIP), ERR_CLIP)
    edi = min(max(edi, -ERR_CLIP), ERR_CLIP)
    k1 = P[P_K1, i]
    k2 = P[P_K2, i]
    g1 = P[P_G1, i]
    g2 = P[P_G2, i]
    ae = abs(ei)
    aed = abs(edi)
    sge = 1.0 if ei > 0.0 else (-1.0 if ei < 0.0 else 0.0)
    sged = 1.0 if edi > 0.0 else (-1.0 if edi < 0.0 else 0.0)
    pe = min(ae ** (g1 - 1.0), POW_CLIP)
    p2 = aed ** (2.0 - g2)               # |ed|^(2-g2)
    sig2 = aed * (aed / p2) if aed > 0.0 else 0.0   # |ed|^g2
    s = ei + k1 * (ae * pe * sge) + k2 * (sig2 * sged)
    ueq = -(1.0 + k1 * g1 * pe) * (p2 * sged) / (k2 * g2)
    a_s = abs(s)
    sgs = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
    if mode == 0:
        psi = a_s ** P[P_KAPPA, i] * sgs if a_s > P[P_PHI, i] else s * P[P_PHIPOW, i]
    elif mode == 1:
        psi = a_s ** P[P_H, i] * sgs
    else:
        psi = sgs
    a = ueq + -(P[P_M, i] * s + P[P_N, i] * psi)
    return s, min(max(a, -ACC_CLIP), ACC_CLIP)


@njit(cache=True)
def nftsmc_kernel(e, ed, qdd_d, M, nle, xi_hat, P, mode, s_out, tau_out, scratch):
    """NFTSMC torque (22)/(25) into ``tau_out`` and the surface (13) into ``s_out``."""
    n = e.shape[0]
    v = scratch[n + SC_V]
    for i in range(n):
        s, a = _nftsmc_joint(e[i], ed[i], P, i, mode)
        s_out[i] = s
        v[i] = qdd_d[i] + a
    computed_torque(M, v, nle, xi_hat, tau_out, n)


@njit(cache=True)
def _dob_core(z, tau, qd, M, nle, F_hat, Y, dt, xi_hat_out, L, r, w, yq):
    n = z.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += Y[i, j] * qd[j]
        yq[i] = acc
        r[i] = tau[i] - nle[i] - F_hat[i] + acc - z[i]
    # Cholesky of A = M + dt*Y (lower triangle, in place in L), then L L^T w = r
    for j in range(n):
        for i in range(j, n):
            L[i, j] = M[i, j] + dt * Y[i, j]
    if not cholesky_inplace(L, n):
        return False
    cholesky_solve(L, r, w, n)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += Y[i, j] * w[j]
        z[i] += dt * acc
        xi_hat_out[i] = z[i] - yq[i]
    return True


@njit(cache=True)
def dob_implicit_kernel(z, tau, qd, M, nle, F_hat, Y, dt, xi_hat_out, scratch):
    """Backward-Euler NDOB step: ``(M + dt Y) w = u - z``, ``z += dt Y w``, ``xi_hat = z - Y qd``.

    ``u = tau - nle - F_hat + Y qd``.  Returns ``False`` (leaving ``z`` unchanged) if
    ``M + dt Y`` is not numerically positive definite.
    """
    n = z.shape[0]
    return _dob_core(z, tau, qd, M, nle, F_hat, Y, dt, xi_hat_out, scratch[:n], scratch[n + SC_R],
                     scratch[n + SC_W], scratch[n + SC_YQ])


@njit(cache=True)
def controller_step(W, C, q, qd, q_d, qd_d, qdd_d, M, nle, dt, mode):
    """DOB update with ``tau_prev`` over ``dt`` (skipped if ``dt <= 0``) then the NFTSMC torque.

    ``W`` from :func:`make_work` (state rows ``z, tau_prev, F_hat`` in; ``xi_hat, s, tau``
    out; ``tau_prev`` is *not* overwritten), ``C`` from :func:`make_const`.  Returns the
    DOB success flag.
    """
    n = q.shape[0]
    Y = C[:n]
    P = C[n:]
    z = W[n + W_Z]
    xi = W[n + W_XI]
    ok = True
    if dt > 0.0:
        ok = _dob_core(z, W[n + W_TAU_PREV], qd, M, nle, W[n + W_FHAT], Y, dt, xi, W[:n],
                       W[n + W_R], W[n + W_W], W[n + W_YQ])
    else:
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += Y[i, j] * qd[j]
            xi[i] = z[i] - acc
    s_out = W[n + W_S]
    v = W[n + W_V]
    for i in range(n):
        s, a = _nftsmc_joint(q[i] - q_d[i], qd[i] - qd_d[i], P, i, mode)
        s_out[i] = s
        v[i] = qdd_d[i] + a
    tau = W[n + W_TAU]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += M[i, j] * v[j]
        tau[i] = acc + nle[i] + xi[i]
    return ok
