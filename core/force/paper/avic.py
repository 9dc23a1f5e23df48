"""The paper's adaptive variable impedance control (AVIC): AIC with K_d, B_d from the recurrent
network (60)-(62) every step (``M_d`` from :class:`core.force.params.RNNParams`), learning online
in contact by the one-step rule (:func:`core.force.rnn_kernels.rnn_online_step`).

The reconstruction variants of this law (other losses, network variants, the damping map) are
in :mod:`core.force.variants`.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from core.force.impedance import semi_implicit_step
from core.force.law import H_DFPREV, H_DT, H_STATUS, adaptive_begin, commit, force_layout
from core.force.paper.common import KernelForceController
from core.force.params import EstimatorParams, RNNParams
from core.force.registry import register
from core.force.rnn_init import RNNState
from core.force.rnn_kernels import (
    OUT_BD,
    OUT_BRAW,
    OUT_KD,
    OUT_KRAW,
    R_MD,
    R_SIZE,
    R_WOFF,
    WK_OUT,
    rnn_config,
    rnn_online_step,
    work_size,
)

__all__ = ["AVIC", "avic_step", "AVICController"]

#: AVIC's variable part (theta, vel, z, work: sizes from RNNParams) has its bound offsets stored in
#: the fixed field ``var_off`` (offsets of theta, vel, z, work and the end), read by the kernel.
AVIC = force_layout("avic", (("learn", 1), ("k_raw", 1), ("b_raw", 1), ("var_off", 5), ("cfg", R_SIZE),
                             ("theta", "nth"), ("vel", "nth"), ("z", "n2"), ("work", "nwork")))
V_LEARN, V_KRAW, V_BRAW, V_OFF, V_CFG = AVIC.offsets("learn", "k_raw", "b_raw", "var_off", "cfg")
V_CFG_END = V_CFG + R_SIZE
VO_THETA, VO_VEL, VO_Z, VO_WORK, VO_END = range(5)


@njit(cache=True)
def avic_step(buf, f_meas, x_m, xd_m, f_d):
    """AVIC: AIC with K_d, B_d from the recurrent network (62) each step, learning online in contact."""
    ok, contact, bh, kh, th, e_f, x_d, df, e, ed = adaptive_begin(buf, f_meas, x_m, xd_m, f_d)
    if not ok:
        return math.nan
    dt = buf[H_DT]
    cfg = buf[V_CFG:V_CFG_END]
    theta = buf[int(buf[V_OFF + VO_THETA]):int(buf[V_OFF + VO_VEL])]
    vel = buf[int(buf[V_OFF + VO_VEL]):int(buf[V_OFF + VO_Z])]
    z = buf[int(buf[V_OFF + VO_Z]):int(buf[V_OFF + VO_WORK])]
    work = buf[int(buf[V_OFF + VO_WORK]):int(buf[V_OFF + VO_END])]
    out = work[int(cfg[R_WOFF + WK_OUT]):int(cfg[R_WOFF + WK_OUT + 1])]
    learn = buf[V_LEARN] != 0.0 and contact
    st = rnn_online_step(cfg, theta, vel, z, work, df, buf[H_DFPREV], e, ed, kh, learn)
    if st != 0:
        buf[H_STATUS] = 2.0
        return math.nan
    kd = out[OUT_KD]
    bd = out[OUT_BD]
    buf[V_KRAW] = out[OUT_KRAW]
    buf[V_BRAW] = out[OUT_BRAW]
    md = cfg[R_MD]
    e1, ed1 = semi_implicit_step(e, ed, df, md, bd, kd, dt)  # (40)
    return commit(buf, x_d, e1, ed1, bh, kh, th, e_f, kd, bd, md, df, contact)


@register(twin="core.force.paper.twin:PaperLawTwin", sweep={"avic_loss": {"one_step": None}})
class AVICController(KernelForceController):
    """Adaptive variable impedance control: AIC with K_d, B_d from the RNN (62) each step."""

    kind = "avic"
    layout = AVIC
    compiled_step = avic_step

    def __init__(self, dt: float, estimator: EstimatorParams | None = None, rnn: RNNParams | None = None,
                 learn: bool = True) -> None:
        super().__init__(dt, None, estimator, rnn if rnn is not None else RNNParams(), None, learn)

    def _dims(self) -> dict:
        rp = self.rnn
        return {"nth": rp.n_theta, "n2": rp.n2, "nwork": work_size(rp)}

    #: the variable fields whose offsets the kernel reads from ``var_off`` (then the buffer's end)
    var_fields = ("theta", "vel", "z", "work")

    def _fill(self, v) -> None:
        super()._fill(v)
        rp = self.rnn
        st = RNNState.initial(rp)
        v.learn[0] = 1.0 if self.learn else 0.0
        v.cfg[:] = rnn_config(rp, k_hat0=self.estimator.k_e0, dt=self.dt)
        v.theta[:] = st.theta
        v.z[:] = st.z
        v.K_d[0], v.B_d[0], v.M_d[0] = rp.K_d0, rp.B_d0, rp.M_d
        b = self.bound
        v.var_off[:] = [b.offset(f) for f in self.var_fields] + [b.size]

    @property
    def theta(self) -> np.ndarray:
        """Current network weights as a copy."""
        return self.views().theta.copy()
