"""Small compiled linear-algebra helpers shared by the kernels (one Cholesky, one log3).

* :func:`cholesky_inplace` / :func:`cholesky_solve`: the lower-triangular Cholesky
  factorisation used by the DOB's backward-Euler step (``M + dt Y``) and by the
  hybrid's damped-least-squares IK (``J J^T + lambda^2 I``);
* :func:`log3`: the rotation vector of a rotation matrix, the compiled twin of
  ``pinocchio.log3`` (kernels cannot call Pinocchio); tests/test_hybrid.py checks
  it against ``pin.log3`` on random rotations, including angles near pi.
"""
from __future__ import annotations

import math

from numba import njit

__all__ = ["cholesky_inplace", "cholesky_solve", "computed_torque", "log3"]

_NEAR_PI = 1e-3  # below pi - _NEAR_PI the antisymmetric formula loses < 1e-13 relative accuracy


@njit(cache=True)
def cholesky_inplace(L, n):
    """Factor the symmetric matrix held in the lower triangle of ``L[:n, :n]`` in place.

    Returns False (``L`` partly overwritten) if it is not numerically positive definite.
    """
    for j in range(n):
        d = L[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, n):
            acc = L[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / d
    return True


@njit(cache=True)
def cholesky_solve(L, rhs, out, n):
    """``out = (L L^T)^{-1} rhs`` by forward and back substitution (``out`` may not alias ``rhs``)."""
    for i in range(n):
        acc = rhs[i]
        for k in range(i):
            acc -= L[i, k] * out[k]
        out[i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):
        acc = out[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * out[k]
        out[i] = acc / L[i, i]


@njit(cache=True)
def computed_torque(M, v, nle, xi, tau_out, n):
    """``tau_out = M v + nle + xi`` (the computed-torque law of every joint controller), plain loops."""
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += M[i, j] * v[j]
        tau_out[i] = acc + nle[i] + xi[i]


@njit(cache=True)
def log3(R, out):
    """Rotation vector ``theta * axis`` of ``R`` (theta in [0, pi]) into ``out``."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    c = 0.5 * (tr - 1.0)
    c = min(1.0, max(-1.0, c))
    th = math.acos(c)
    if th < 1e-6:
        f = 0.5 + th * th / 12.0
    elif th < math.pi - _NEAR_PI:
        f = 0.5 * th / math.sin(th)
    else:
        # near pi the antisymmetric part vanishes: take the axis from the symmetric part
        # R + R^T = 2 c I + 2 (1 - c) a a^T, its largest diagonal entry gives a well-conditioned a_k
        k = 0
        if R[1, 1] > R[k, k]:
            k = 1
        if R[2, 2] > R[k, k]:
            k = 2
        ak = math.sqrt(max(R[k, k] - c, 0.0) / (1.0 - c))
        a0 = (R[0, k] + R[k, 0]) / (2.0 * (1.0 - c) * ak)
        a1 = (R[1, k] + R[k, 1]) / (2.0 * (1.0 - c) * ak)
        a2 = (R[2, k] + R[k, 2]) / (2.0 * (1.0 - c) * ak)
        if k == 0:
            a0 = ak
        elif k == 1:
            a1 = ak
        else:
            a2 = ak
        # sign: the antisymmetric part is 2 sin(theta) a
        sg = a0 * (R[2, 1] - R[1, 2]) + a1 * (R[0, 2] - R[2, 0]) + a2 * (R[1, 0] - R[0, 1])
        if sg < 0.0:
            a0, a1, a2 = -a0, -a1, -a2
        nrm = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        # acos is ill-conditioned at c = -1; sin(theta) = |antisymmetric part| / 2 is accurate to eps
        v0, v1, v2 = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]
        th = math.atan2(0.5 * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2), c)
        out[0] = th * a0 / nrm
        out[1] = th * a1 / nrm
        out[2] = th * a2 / nrm
        return
    out[0] = f * (R[2, 1] - R[1, 2])
    out[1] = f * (R[0, 2] - R[2, 0])
    out[2] = f * (R[1, 0] - R[0, 1])
