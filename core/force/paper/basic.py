"""The paper's basic impedance control (39)-(41): fixed x_d (given, or the non-adapted (47) with
the *initial* estimates, ``x_e0 + f_d / k_e0``) and fixed (m, b, k); steady-state error (45)."""
from __future__ import annotations

import math

from numba import njit

from core.force.impedance import semi_implicit_step
from core.force.law import H_BH, H_DT, H_KH, H_TH, P_THR, commit, filter_state, force_layout, inputs_finite
from core.force.paper.common import IMPEDANCE_FIELDS, KernelForceController
from core.force.params import EstimatorParams, ImpedanceParams
from core.force.registry import register

__all__ = ["BASIC", "basic_step", "BasicImpedanceController"]

BASIC = force_layout("basic_impedance", IMPEDANCE_FIELDS + (("x_d_fixed_on", 1), ("x_d_fixed", 1)))
B_M, B_B, B_K, B_XDFIX_ON, B_XDFIX = BASIC.offsets("m", "b", "k", "x_d_fixed_on", "x_d_fixed")


@njit(cache=True)
def basic_step(buf, f_meas, x_m, xd_m, f_d):
    """Basic impedance (39)-(41): fixed x_d (given, or (47) with the initial estimates), fixed (m, b, k)."""
    if not inputs_finite(buf, f_meas, x_m, xd_m, f_d):
        return math.nan
    contact = f_meas > buf[P_THR]
    bh = buf[H_BH]
    kh = buf[H_KH]
    th = buf[H_TH]
    if buf[B_XDFIX_ON] != 0.0:
        x_d = buf[B_XDFIX]
    else:
        x_d = (th + f_d) / kh  # (47) with the initial estimates
    df = f_meas - f_d
    e, ed = filter_state(buf, x_d, x_m, xd_m)
    kd = buf[B_K]
    bd = buf[B_B]
    md = buf[B_M]
    e1, ed1 = semi_implicit_step(e, ed, df, md, bd, kd, buf[H_DT])  # (40)
    return commit(buf, x_d, e1, ed1, bh, kh, th, 0.0, kd, bd, md, df, contact)


@register(twin="core.force.paper.twin:PaperLawTwin")
class BasicImpedanceController(KernelForceController):
    """Basic impedance control: fixed x_d (given or ``x_e0 + f_d/k_e0``), fixed (m, b, k) (39)-(41)."""

    kind = "basic"
    layout = BASIC
    compiled_step = basic_step

    def __init__(self, dt: float, impedance: ImpedanceParams | None = None,
                 estimator: EstimatorParams | None = None, x_d: float | None = None) -> None:
        super().__init__(dt, impedance, estimator, None, x_d, False)

    def _fill(self, v) -> None:
        super()._fill(v)
        if self.x_d_fixed is not None:
            v.x_d_fixed_on[0], v.x_d_fixed[0] = 1.0, self.x_d_fixed
