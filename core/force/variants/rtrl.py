"""AVIC reading "full (real-time recurrent) gradient" (space.toml avic_loss = full_gradient).

The one-step rule differentiates ``1/2 dF^2`` through ONE step of the impedance filter (40).
This law carries the sensitivity of the impedance state to a persistent change of (K_d, B_d)
through the filter over time, RTRL-style.  What is propagated, exactly: the four numbers

    S_Ke = de/dK_d, S_Kv = ded/dK_d, S_Be = de/dB_d, S_Bv = ded/dB_d,

by differentiating the semi-implicit step ``ed+ = (ed + dt/M (dF - K e)) / (1 + dt B/M)``,
``e+ = e + dt ed+`` with the force error dF held as an exogenous input (the plant loop is not
differentiated: its Jacobian df/dx_c is replaced by its sign, +1, as in the one-step rule):

    S_Kv+ = (S_Kv - dt/M (e + K S_Ke)) / (1 + dt B/M),      S_Ke+ = S_Ke + dt S_Kv+,
    S_Bv+ = (S_Bv - dt/M (K S_Be + ed+)) / (1 + dt B/M),     S_Be+ = S_Be + dt S_Bv+,

with (K, B, M) the impedance of this step (after the floor), S = 0 at the (bumpless) start, and
the recursion run every step (in and out of contact).  With ``x_c = x_d - e`` the force error's
sensitivity is ``d dF/dK_d ~ -S_Ke+`` (positive plant factor dropped), and the error signals are

    delta_K = sat(-dF S_Ke+ g),   delta_B = sat(-dF S_Be+ g),   g = (M + dt B) / dt^2,

where the constant-free normalisation g makes them exactly the one-step rule's ``dF e`` (for K_d)
when the sensitivity memory is empty (S = 0), so eta means the same in both laws.  The network's
own recurrence (z) is still truncated after one step; what is "full" is the impedance model's
memory of (K_d, B_d).  Parameters: :class:`core.force.params.RNNParams` only.
"""
from __future__ import annotations

import math

from numba import njit

from core.force.law import H_DT, H_STATUS
from core.force.registry import register
from core.force.rnn_kernels import R_MD
from core.force.variants.loss_common import N_CFG, AVICLossLaw, avic_begin, avic_finish, avic_layout, net_learn

__all__ = ["AVICRTRL", "avic_rtrl_step", "RTRL", "sensitivity_step"]

RTRL = avic_layout("avic_rtrl", (("s_ke", 1), ("s_kv", 1), ("s_be", 1), ("s_bv", 1)))
S_KE, S_KV, S_BE, S_BV = RTRL.offsets("s_ke", "s_kv", "s_be", "s_bv")


@njit(cache=True)
def sensitivity_step(ske, skv, sbe, sbv, e, ed, df, m, b, k, dt):
    """One step of the (K_d, B_d) sensitivities of the semi-implicit filter (40), dF exogenous."""
    den = 1.0 + dt * b / m
    ed1 = (ed + dt / m * (df - k * e)) / den
    skv1 = (skv - dt / m * (e + k * ske)) / den
    ske1 = ske + dt * skv1
    sbv1 = (sbv - dt / m * (k * sbe + ed1)) / den
    sbe1 = sbe + dt * sbv1
    return ske1, skv1, sbe1, sbv1


@njit(cache=True)
def avic_rtrl_step(buf, f_meas, x_m, xd_m, f_d):
    """AVIC learning from the real-time recurrent sensitivity of dF to (K_d, B_d) (module docstring)."""
    ok, contact, learn, bh, kh, th, e_f, x_d, df, e, ed, kd, bd = avic_begin(buf, f_meas, x_m, xd_m, f_d)
    if not ok:
        return math.nan
    dt = buf[H_DT]
    md = buf[N_CFG + R_MD]
    ske, skv, sbe, sbv = sensitivity_step(buf[S_KE], buf[S_KV], buf[S_BE], buf[S_BV], e, ed, df, md, bd, kd, dt)
    if not (math.isfinite(ske) and math.isfinite(skv) and math.isfinite(sbe) and math.isfinite(sbv)):
        buf[H_STATUS] = 3.0
        return math.nan
    buf[S_KE], buf[S_KV], buf[S_BE], buf[S_BV] = ske, skv, sbe, sbv
    if learn:
        g = (md + dt * bd) / (dt * dt)
        net_learn(buf, -df * ske * g, -df * sbe * g)
    return avic_finish(buf, contact, bh, kh, th, e_f, x_d, df, e, ed, kd, bd)


@register(twin="core.force.variants.loss_twin:LossLawTwin", sweep={"avic_loss": {"full_gradient": None}})
class AVICRTRL(AVICLossLaw):
    """AVIC with the full real-time recurrent gradient through the impedance model (39)-(40)."""

    kind = "avic_rtrl"
    layout = RTRL
    compiled_step = avic_rtrl_step

    @property
    def sensitivities(self) -> dict[str, float]:
        v = self.views()
        return {"dK_e": float(v.s_ke[0]), "dK_ed": float(v.s_kv[0]), "dB_e": float(v.s_be[0]),
                "dB_ed": float(v.s_bv[0])}
