"""Shared pieces of the AVIC loss readings (issue 8): one layout recipe, two compiled helpers, one base class.

The four readings (:mod:`core.force.variants.lookahead`, :mod:`core.force.variants.rtrl`,
:mod:`core.force.variants.refmodel`, :mod:`core.force.variants.dampmap`) are separate force laws,
each with its own compiled step; they share AVIC's estimator (55)-(57), reference (47),
network (60)-(62) and impedance step (40) and differ only in the *error signals*
``(delta_K, delta_B)`` the network learns from (or, for the damping map, in where B_d
comes from).  The network's online step is split into

* :func:`net_forward`: forward pass, damping floor and ``z <- o`` without learning
  (:func:`core.force.rnn_kernels.rnn_online_step` with ``learn=False``; the previous z is
  kept in the law's ``zprev`` field), returning ``(status, K_d, B_d)``;
* :func:`net_learn`: one learning step from given error signals, saturated at
  ``+-delta_max`` (:func:`core.force.rnn_kernels.rnn_grad` on the kept ``zprev`` +
  :func:`core.force.rnn_kernels.rnn_update`).

Forward-then-learn is arithmetically the same as ``rnn_online_step(learn=True)`` (the
gradient reads theta, x, h, y, o and the previous z, none of which the forward pass
without learning changes), so a law whose error signals are ``(dF e, dF ed)`` is bitwise
AVIC (tested in tests/test_avic_loss.py).
"""
from __future__ import annotations

from numba import njit

from core.errors import InvalidParameter
from core.force.impedance import semi_implicit_step
from core.force.law import H_DFPREV, H_DT, H_STATUS, adaptive_begin, commit, force_layout
from core.force.paper.avic import AVICController
from core.force.rnn_kernels import (
    OUT_BD,
    OUT_BRAW,
    OUT_KD,
    OUT_KRAW,
    R_DMAX,
    R_MD,
    R_SIZE,
    R_WOFF,
    WK_GRAD,
    WK_H,
    WK_O,
    WK_OUT,
    WK_X,
    WK_Y,
    _clip,
    rnn_grad,
    rnn_online_step,
    rnn_update,
    work_size,
)

__all__ = ["avic_layout", "net_forward", "net_learn", "avic_begin", "avic_finish", "AVICLossLaw"]

_NET_VAR = (("theta", "nth"), ("vel", "nth"), ("z", "n2"), ("zprev", "n2"), ("work", "nwork"))
N_VAROFF = len(_NET_VAR) + 1  # var_off: the bound offsets of the variable fields and the end
_NET_HEAD = (("learn", 1), ("k_raw", 1), ("b_raw", 1), ("var_off", N_VAROFF), ("cfg", R_SIZE))
_TEMPLATE = force_layout("avic_loss_template", _NET_HEAD + _NET_VAR)
N_LEARN, N_KRAW, N_BRAW, N_OFF, N_CFG = _TEMPLATE.offsets("learn", "k_raw", "b_raw", "var_off", "cfg")
N_CFG_END = N_CFG + R_SIZE
NO_THETA, NO_VEL, NO_Z, NO_ZPREV, NO_WORK, NO_END = range(N_VAROFF)
N_OFF_END = N_OFF + N_VAROFF


def avic_layout(name: str, fields=()):
    """State layout of an AVIC loss law: header, estimator, the network's fixed part, the law's ``fields``
    (fixed sizes), then the network's variable part (theta, vel, z, zprev, work; offsets in ``var_off``)."""
    lay = force_layout(name, _NET_HEAD + tuple(fields) + _NET_VAR)
    if lay.offsets("learn", "k_raw", "b_raw", "var_off", "cfg") != (N_LEARN, N_KRAW, N_BRAW, N_OFF, N_CFG):
        raise RuntimeError(f"layout {name}: the network's fixed part moved")  # cannot happen: same prefix
    return lay


@njit(cache=True, inline="always")
def _net(buf):
    cfg = buf[N_CFG:N_CFG_END]
    o = buf[N_OFF:N_OFF_END]
    theta = buf[int(o[NO_THETA]):int(o[NO_VEL])]
    vel = buf[int(o[NO_VEL]):int(o[NO_Z])]
    z = buf[int(o[NO_Z]):int(o[NO_ZPREV])]
    zprev = buf[int(o[NO_ZPREV]):int(o[NO_WORK])]
    work = buf[int(o[NO_WORK]):int(o[NO_END])]
    return cfg, theta, vel, z, zprev, work


@njit(cache=True, inline="always")
def _wf(work, cfg, i):
    return work[int(cfg[R_WOFF + i]):int(cfg[R_WOFF + i + 1])]


@njit(cache=True)
def net_forward(buf, df, df_prev, e, ed, k_hat):
    """Network forward + damping floor + ``z <- o``, no learning; returns ``(status, K_d, B_d)`` (status 0 = ok)."""
    cfg, theta, vel, z, zprev, work = _net(buf)
    for j in range(z.shape[0]):
        zprev[j] = z[j]
    st = rnn_online_step(cfg, theta, vel, z, work, df, df_prev, e, ed, k_hat, False)
    out = _wf(work, cfg, WK_OUT)
    buf[N_KRAW] = out[OUT_KRAW]
    buf[N_BRAW] = out[OUT_BRAW]
    return st, out[OUT_KD], out[OUT_BD]


@njit(cache=True)
def net_learn(buf, d_k, d_b):
    """One learning step of the last forward pass from the error signals ``sat(d_k), sat(d_b)`` (+-delta_max)."""
    cfg, theta, vel, z, zprev, work = _net(buf)
    dmax = cfg[R_DMAX]
    grad = _wf(work, cfg, WK_GRAD)
    rnn_grad(cfg, theta, _wf(work, cfg, WK_X), zprev, _wf(work, cfg, WK_H), _wf(work, cfg, WK_Y),
             _wf(work, cfg, WK_O), buf[N_KRAW], buf[N_BRAW], _clip(d_k, -dmax, dmax), _clip(d_b, -dmax, dmax), grad)
    rnn_update(cfg, theta, vel, grad)


@njit(cache=True)
def avic_begin(buf, f_meas, x_m, xd_m, f_d):
    """AVIC's step up to the network's forward pass (estimator, (47), bumpless filter state, forward).

    Returns ``(ok, contact, learn, bh, kh, th, e_f, x_d, df, e, ed, kd, bd)``; ``ok`` False means the
    caller returns NaN (status already set).
    """
    ok, contact, bh, kh, th, e_f, x_d, df, e, ed = adaptive_begin(buf, f_meas, x_m, xd_m, f_d)
    if not ok:
        return False, False, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    st, kd, bd = net_forward(buf, df, buf[H_DFPREV], e, ed, kh)
    if st != 0:
        buf[H_STATUS] = 2.0
        return False, False, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    learn = buf[N_LEARN] != 0.0 and contact
    return True, contact, learn, bh, kh, th, e_f, x_d, df, e, ed, kd, bd


@njit(cache=True)
def avic_finish(buf, contact, bh, kh, th, e_f, x_d, df, e, ed, kd, bd):
    """Impedance step (40) with (K_d, B_d) and the commit; returns x_c (NaN on a non-finite state)."""
    md = buf[N_CFG + R_MD]
    e1, ed1 = semi_implicit_step(e, ed, df, md, bd, kd, buf[H_DT])  # (40)
    return commit(buf, x_d, e1, ed1, bh, kh, th, e_f, kd, bd, md, df, contact)


class AVICLossLaw(AVICController):
    """Base of the AVIC loss readings: AVIC's estimator and network in a layout from :func:`avic_layout`.

    Subclasses set ``kind``, ``layout``, ``compiled_step``, ``params_type`` (a frozen dataclass of
    the law's own parameters, or None) and implement :meth:`_fill_law`.
    """

    params_type = None

    def __init__(self, dt: float, estimator=None, rnn=None, learn: bool = True, law=None) -> None:
        if self.params_type is None:
            if law is not None:
                raise InvalidParameter("law", law, "None (this law has no parameters besides RNNParams)")
        else:
            law = self.params_type() if law is None else law
            if not isinstance(law, self.params_type):
                raise InvalidParameter("law", law, f"a {self.params_type.__name__}")
        self.law = law
        super().__init__(dt, estimator, rnn, learn)

    var_fields = ("theta", "vel", "z", "zprev", "work")  # avic_layout's variable part (var_off)

    def _fill(self, v) -> None:
        super()._fill(v)  # AVICController's: estimator, network config, weights, impedance, var_off
        self._fill_law(v)

    def _dims(self) -> dict:
        rp = self.rnn
        return {"nth": rp.n_theta, "n2": rp.n2, "nwork": work_size(rp)}

    def _fill_law(self, v) -> None:
        pass

