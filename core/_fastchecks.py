"""Allocation-free per-step checks (numba), used by plants and controllers."""
from __future__ import annotations

import math

from numba import njit

__all__ = ["all_finite", "state_status"]


@njit(cache=True)
def all_finite(a) -> bool:
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return False
    return True


@njit(cache=True)
def state_status(q, qd, qd_max) -> int:
    """0: fine, 1: non-finite q or qd, 2: |qd| above qd_max."""
    code = 0
    for i in range(q.shape[0]):
        if not (math.isfinite(q[i]) and math.isfinite(qd[i])):
            return 1
        if abs(qd[i]) > qd_max:
            code = 2
    return code
