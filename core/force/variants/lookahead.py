"""AVIC reading "look-ahead loss" (space.toml avic_loss = lookahead_10ms / lookahead_20ms).

The network learns from ``E = 1/2 (dF + tau dF')^2`` instead of ``1/2 dF^2``: the error it
corrects is the force error extrapolated ``tau`` ahead ("capture temporal dependencies").
``dF'`` is the backward difference ``(dF(k) - dF(k-1)) / dt`` of the measured force error
(no filter).  The sensitivity of the look-ahead error to (K_d, B_d) is the one-step AVIC rule's,
plant Jacobian replaced by its sign: ``d(dF + tau dF')/dK_d ~ (1 + tau/dt) d dF/dK_d ~ e``
(the positive factors absorbed into eta, as the one-step rule absorbs ``k_hat dt^2 / M_d``), so

    delta_K = sat((dF + tau dF') e),   delta_B = sat((dF + tau dF') ed)   (saturated at +-delta_max).

Everything else is AVIC (:func:`core.force.paper.avic.avic_step`); with ``tau = 0`` the law is
bitwise AVIC (tested).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from core.force.law import H_DFPREV, H_DT
from core.force.params import _float
from core.force.registry import register
from core.force.variants.loss_common import AVICLossLaw, avic_begin, avic_finish, avic_layout, net_learn

__all__ = ["LookaheadParams", "AVICLookahead", "avic_lookahead_step", "LOOKAHEAD"]


@dataclass(frozen=True)
class LookaheadParams:
    """tau: look-ahead horizon [s], 0 <= tau <= 1 (0 = the one-step AVIC rule)."""

    tau: float = 0.02

    def __post_init__(self) -> None:
        _float(self, "tau", lo=0.0, hi=1.0, lo_open=False, hi_open=False)


LOOKAHEAD = avic_layout("avic_lookahead", (("tau", 1),))
L_TAU = LOOKAHEAD.offset("tau")


@njit(cache=True)
def avic_lookahead_step(buf, f_meas, x_m, xd_m, f_d):
    """AVIC learning from the look-ahead error ``dF + tau dF'`` (module docstring)."""
    ok, contact, learn, bh, kh, th, e_f, x_d, df, e, ed, kd, bd = avic_begin(buf, f_meas, x_m, xd_m, f_d)
    if not ok:
        return math.nan
    if learn:
        eps = df + buf[L_TAU] * ((df - buf[H_DFPREV]) / buf[H_DT])
        net_learn(buf, eps * e, eps * ed)
    return avic_finish(buf, contact, bh, kh, th, e_f, x_d, df, e, ed, kd, bd)


@register(twin="core.force.variants.loss_twin:LossLawTwin",
          sweep={"avic_loss": {"lookahead_10ms": LookaheadParams(tau=0.01),
                               "lookahead_20ms": LookaheadParams(tau=0.02)}})
class AVICLookahead(AVICLossLaw):
    """AVIC with the look-ahead loss 1/2 (dF + tau dF')^2 (``law``: :class:`LookaheadParams`)."""

    kind = "avic_lookahead"
    layout = LOOKAHEAD
    compiled_step = avic_lookahead_step
    params_type = LookaheadParams

    def _fill_law(self, v) -> None:
        v.tau[0] = self.law.tau
