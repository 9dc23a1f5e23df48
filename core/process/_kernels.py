"""Compiled per-step arithmetic of :class:`core.process.ProcessSurface` (called once per plant step).

The readable numpy versions stay in :mod:`core.process.disturbances` (``ProcessSurface.reference_wrench``,
``PathCoordinate.reference``); these kernels do the same arithmetic with scalar loops, and agree with them
to rounding (``tests/test_process.py``: 1e-12 relative over random points; the choice of the nearest
polyline segment is the same except where two segments tie to rounding, where the arc length is the same
to rounding too).  They are not bitwise the numpy versions (numpy's dot and einsum pick their own summation
order), which is why the literal reading never reaches them: a process disturbance is an opt-in of the
``process_*`` axes only.

The disturbance parameters travel in one float64 buffer laid out by :data:`PROCESS` (named offsets).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from core.layout import Layout

__all__ = ["PROCESS", "arc_length", "process_wrench", "plane_process_wrench"]

#: parameters of one ProcessSurface, in SI units (see core.process.ProcessDisturbance)
PROCESS = Layout("process", [("waviness_amplitude", 1), ("waviness_wavelength", 1), ("spindle_frequency", 1),
                             ("spindle_force", 1), ("stiffness_variation", 1), ("stiffness_wavelength", 1),
                             ("phase", 1), ("plane_point", 3), ("plane_normal", 3)])
P_AW, P_LW, P_FV, P_FF, P_DK, P_LK, P_PH, P_PT, P_PN = PROCESS.offsets(
    "waviness_amplitude", "waviness_wavelength", "spindle_frequency", "spindle_force", "stiffness_variation",
    "stiffness_wavelength", "phase", "plane_point", "plane_normal")
SIZE = P_PN + 3


@njit(cache=True)
def arc_length(a, u, l, s0, p) -> float:
    """Arc length of the projection of ``p`` on the polyline (segment starts ``a``, unit directions ``u``,
    lengths ``l``, start arc lengths ``s0``): the nearest segment, the first one on a tie; NaN for a NaN p."""
    best = np.inf
    k = -1
    uk = 0.0
    for i in range(a.shape[0]):
        r0 = p[0] - a[i, 0]
        r1 = p[1] - a[i, 1]
        r2 = p[2] - a[i, 2]
        ru = r0 * u[i, 0] + r1 * u[i, 1] + r2 * u[i, 2]
        ui = min(max(ru, 0.0), l[i])
        d2 = (r0 * r0 + r1 * r1 + r2 * r2) - 2.0 * ui * ru + ui * ui
        if d2 < best:
            best = d2
            k = i
            uk = ui
    if k < 0:
        return np.nan
    return s0[k] + uk


@njit(cache=True)
def process_wrench(p, v, d_base, n, k_e, b_e, clamp, t, prm, a, u, l, s0, out) -> None:
    """The contact force (3-vector, into ``out``) of the base surface's penetration ``d_base`` and inward
    normal ``n`` at ``p`` with the disturbances of ``prm`` (:data:`PROCESS`); the clock ``t`` for the
    spindle: ``f = max(0, k_e (1 + dk sin(2 pi s / lk)) d + b_e v.n + F sin(2 pi f t + phase)) n`` with
    ``d = d_base + A sin(2 pi s / lw)``, for ``d > 0`` (else 0)."""
    aw = prm[P_AW]
    dk = prm[P_DK]
    s = 0.0
    if aw > 0.0 or dk > 0.0:
        s = arc_length(a, u, l, s0, p)
    d = d_base
    if aw > 0.0:
        d += aw * math.sin(2.0 * math.pi * s / prm[P_LW])
    if not d > 0.0:
        out[0] = 0.0
        out[1] = 0.0
        out[2] = 0.0
        return
    k = k_e
    if dk > 0.0:
        k = k_e * (1.0 + dk * math.sin(2.0 * math.pi * s / prm[P_LK]))
    mag = k * d + b_e * (v[0] * n[0] + v[1] * n[1] + v[2] * n[2])
    mag += prm[P_FF] * math.sin(2.0 * math.pi * prm[P_FV] * t + prm[P_PH])
    if clamp and mag < 0.0:
        mag = 0.0
    out[0] = mag * n[0]
    out[1] = mag * n[1]
    out[2] = mag * n[2]


@njit(cache=True)
def plane_process_wrench(p, v, k_e, b_e, clamp, t, prm, a, u, l, s0, out) -> None:
    """:func:`process_wrench` on the plane of ``prm`` (``plane_point``, unit inward ``plane_normal``)."""
    n = prm[P_PN:P_PN + 3]
    d = ((p[0] - prm[P_PT]) * n[0] + (p[1] - prm[P_PT + 1]) * n[1]) + (p[2] - prm[P_PT + 2]) * n[2]
    process_wrench(p, v, d, n, k_e, b_e, clamp, t, prm, a, u, l, s0, out)
