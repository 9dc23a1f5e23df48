"""The paper's adaptive impedance control (AIC): estimator (55)-(57) + adaptive reference (47),
fixed (m, b, k) (39)-(41)."""
from __future__ import annotations

import math

from numba import njit

from core.force.impedance import semi_implicit_step
from core.force.law import H_DT, adaptive_begin, commit, force_layout
from core.force.paper.common import IMPEDANCE_FIELDS, KernelForceController
from core.force.params import EstimatorParams, ImpedanceParams
from core.force.registry import register

__all__ = ["AIC", "aic_step", "AICController"]

AIC = force_layout("aic", IMPEDANCE_FIELDS)
A_M, A_B, A_K = AIC.offsets("m", "b", "k")


@njit(cache=True)
def aic_step(buf, f_meas, x_m, xd_m, f_d):
    """AIC: estimator (57) + adaptive reference (47), fixed (m, b, k)."""
    ok, contact, bh, kh, th, e_f, x_d, df, e, ed = adaptive_begin(buf, f_meas, x_m, xd_m, f_d)
    if not ok:
        return math.nan
    dt = buf[H_DT]
    kd = buf[A_K]
    bd = buf[A_B]
    md = buf[A_M]
    e1, ed1 = semi_implicit_step(e, ed, df, md, bd, kd, dt)  # (40)
    return commit(buf, x_d, e1, ed1, bh, kh, th, e_f, kd, bd, md, df, contact)


@register(twin="core.force.paper.twin:PaperLawTwin")
class AICController(KernelForceController):
    """Adaptive impedance control: estimator (57) + adaptive reference (47), fixed (m, b, k)."""

    kind = "aic"
    layout = AIC
    compiled_step = aic_step

    def __init__(self, dt: float, impedance: ImpedanceParams | None = None,
                 estimator: EstimatorParams | None = None) -> None:
        super().__init__(dt, impedance, estimator, None, None, False)
