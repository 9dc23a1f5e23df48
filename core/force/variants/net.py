"""AVIC network variants as force laws (issue 8: axes ``activation``, ``avic_input``, ``avic_outputs``).

Each variant is the AVIC law (estimator (57), reference (47), network (61)-(62) learning online
by the one-step rule, impedance step (40)) with one reading changed:

* ``activation`` (61): ``gauss_centre`` (today's kernel), ``gauss_amplitude``, ``cauchy``,
  ``rising`` (forms in :mod:`core.force.variants.net_pieces`);
* ``net_input``: ``dF`` (n_in = 1), ``dF_dFdot`` (dF and its change), ``e_edot`` (the
  impedance offset and its rate, in the force units of the basis: ``x = (K_d0 e, B_d0 ed)``),
  ``Kd_Bd`` (the current K_d, B_d, as relative changes: ``x = s (K_d / K_d0 - 1, B_d / B_d0 - 1)``
  with ``s = input_scale`` N, default 10 N = the outermost default centre, so the basis spans
  K_d in [0, 2 K_d0]);
* ``outputs``: ``absolute`` (the network's outputs are K_d, B_d), ``increments``
  (``K_d = k + dK, B_d = b + dB`` on the AIC impedance (k, b) = (K_d0, B_d0); the output
  weights start at 0, so the law starts as AIC exactly) or ``damping_only`` (the network sets
  B_d; K_d decays in contact as ``K_d <- max(K_min, K_d exp(-dt / k_decay_time))`` toward 0,
  route (46); ``k_decay_time`` defaults to the impedance's own time constant B_d0 / K_d0).

**One law, one compiled function.**  :func:`avic_net_step` builds, per combination
(activation, net_input, outputs), its own numba function from one template whose choices are
closure constants: numba prunes the branches not taken at compile time, so each compiled
function contains only its own pieces, reads its own layout (:func:`avic_net_layout`, through
compile-time offsets captured with it) and has no runtime flag.  The combinations are
registered by name in :data:`STEPS` (built on first use; cached on disk by numba: the closure
constants are plain ints, so the cache key is stable across processes).  ``(gauss_centre,
dF | dF_dFdot, absolute)`` is today's :func:`core.force.controllers.avic_step`: the template
reproduces it bitwise (tested), and the sweep keeps running today's law for it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
from numba import njit

from core._validate import as_float, check_positive
from core.errors import InvalidParameter
from core.force.impedance import semi_implicit_step
from core.force.law import (
    H_BD,
    H_DFPREV,
    H_DT,
    H_KD,
    H_STATUS,
    KernelForceLaw,
    adaptive_begin,
    commit,
    force_layout,
)
from core.force.params import EstimatorParams, RNNParams
from core.force.registry import register
from core.force.rnn_init import RNNState, init_theta, initial_state_z
from core.force.rnn_kernels import (
    R_BMAX,
    R_BMIN,
    R_DFCLIP,
    R_KMAX,
    R_KMIN,
    R_MD,
    R_N2,
    R_SIZE,
    WK_GRAD,
    WK_H,
    WK_O,
    WK_X,
    WK_Y,
    _clip,
    _wfield,
    damping_floor,
    error_signals,
    gauss_hidden,
    gauss_hidden_grad,
    layer2_forward,
    layer2_grad,
    rnn_config,
    rnn_update,
    theta_slices,
    work_size,
)
from core.force.variants.net_pieces import (
    ACTIVATIONS,
    HIDDEN_NUMPY,
    cauchy_grad,
    cauchy_hidden,
    gauss_amplitude_grad,
    gauss_amplitude_hidden,
    rising_grad,
    rising_hidden,
)

__all__ = ["AVICNetParams", "AVICNetController", "avic_net_step", "avic_net_layout", "init_variant_theta",
           "ACTIVATIONS", "NET_INPUTS", "OUTPUTS", "STEPS"]

NET_INPUTS = ("dF", "dF_dFdot", "e_edot", "Kd_Bd")
OUTPUTS = ("absolute", "increments", "damping_only")
N_IN = {"dF": 1, "dF_dFdot": 2, "e_edot": 2, "Kd_Bd": 2}
#: compile-time codes of the template's choices (closure constants, never runtime flags)
_ACT = {a: i for i, a in enumerate(ACTIVATIONS)}
_INP = {a: i for i, a in enumerate(NET_INPUTS)}
_OUT = {a: i for i, a in enumerate(OUTPUTS)}
A_GC, A_GA, A_CA, A_RI = range(4)
I_DF, I_DFD, I_EED, I_KB = range(4)
U_ABS, U_INC, U_DMP = range(3)


def _literal(activation: str, net_input: str, outputs: str) -> bool:
    return activation == "gauss_centre" and net_input in ("dF", "dF_dFdot") and outputs == "absolute"


@dataclass(frozen=True)
class AVICNetParams:
    """Which AVIC variant, and its own constants (declared a priori, see the module docstring).

    activation : one of :data:`ACTIVATIONS`; net_input : one of :data:`NET_INPUTS`; outputs : one of
    :data:`OUTPUTS`.  input_scale : N per 100 % change of K_d, B_d (``Kd_Bd`` input only), > 0.
    k_decay_time : s, > 0 (``math.inf``: no decay), or None = B_d0 / K_d0 (``damping_only`` only).
    """

    activation: str = "gauss_centre"
    net_input: str = "dF"
    outputs: str = "absolute"
    input_scale: float = 10.0
    k_decay_time: float | None = None

    def __post_init__(self) -> None:
        for name, allowed in (("activation", ACTIVATIONS), ("net_input", NET_INPUTS), ("outputs", OUTPUTS)):
            v = getattr(self, name)
            if not isinstance(v, str) or v not in allowed:
                raise InvalidParameter(name, v, "one of " + ", ".join(repr(a) for a in allowed))
        s = as_float("input_scale", self.input_scale)
        check_positive("input_scale", s, original=self.input_scale)
        object.__setattr__(self, "input_scale", s)
        if self.k_decay_time is not None:
            t = self.k_decay_time
            if isinstance(t, bool) or not isinstance(t, (int, float, np.integer, np.floating)) or not t > 0.0 \
                    or math.isnan(t):
                raise InvalidParameter("k_decay_time", t, "a time > 0 s (math.inf: no decay) or None (B_d0 / K_d0)")
            object.__setattr__(self, "k_decay_time", float(t))

    @property
    def name(self) -> str:
        return f"{self.activation}/{self.net_input}/{self.outputs}"

    @property
    def n_in(self) -> int:
        return N_IN[self.net_input]


# ----------------------------------------------------------------------------- layouts
_COMMON = (("learn", 1), ("k_raw", 1), ("b_raw", 1), ("var_off", 5), ("cfg", R_SIZE))
_VAR = (("theta", "nth"), ("vel", "nth"), ("z", "n2"), ("work", "nwork"))
VO_THETA, VO_VEL, VO_Z, VO_WORK, VO_END = range(5)


@cache
def avic_net_layout(activation: str, net_input: str, outputs: str):
    """The state layout of one variant: the AVIC fields plus the variant's own constants."""
    extra = ()
    if net_input in ("e_edot", "Kd_Bd"):
        extra += (("in_scale", 2), ("in_ref", 2))
    if outputs == "increments":
        extra += (("base", 2),)
    if outputs == "damping_only":
        extra += (("k_decay", 1),)
    return force_layout(f"avic_net[{activation},{net_input},{outputs}]", _COMMON + extra + _VAR)


def _offset(lay, name):
    return lay.offset(name) if name in lay.names else -1


# ----------------------------------------------------------------------------- the template
def _build_step(act: int, inp: int, out: int, o_learn: int, o_kraw: int, o_braw: int, o_off: int, o_cfg: int,
                o_ins: int, o_inr: int, o_base: int, o_decay: int):
    """One compiled step for the closure constants (choices and layout offsets); see the module docstring."""
    o_cfg_end = o_cfg + R_SIZE

    @njit(cache=True)
    def avic_net_variant_step(buf, f_meas, x_m, xd_m, f_d):
        ok, contact, bh, kh, th, e_f, x_d, df, e, ed = adaptive_begin(buf, f_meas, x_m, xd_m, f_d)
        if not ok:
            return math.nan
        dt = buf[H_DT]
        df_prev = buf[H_DFPREV]
        if not (math.isfinite(df) and math.isfinite(df_prev) and math.isfinite(e) and math.isfinite(ed)
                and math.isfinite(kh)):
            buf[H_STATUS] = 2.0
            return math.nan
        cfg = buf[o_cfg:o_cfg_end]
        theta = buf[int(buf[o_off + VO_THETA]):int(buf[o_off + VO_VEL])]
        vel = buf[int(buf[o_off + VO_VEL]):int(buf[o_off + VO_Z])]
        z = buf[int(buf[o_off + VO_Z]):int(buf[o_off + VO_WORK])]
        work = buf[int(buf[o_off + VO_WORK]):int(buf[o_off + VO_END])]
        x = _wfield(work, cfg, WK_X)
        h = _wfield(work, cfg, WK_H)
        y = _wfield(work, cfg, WK_Y)
        o = _wfield(work, cfg, WK_O)
        grad = _wfield(work, cfg, WK_GRAD)
        dfc = cfg[R_DFCLIP]
        # network input
        if inp == I_DF:
            x[0] = _clip(df, -dfc, dfc)
            x[1] = 0.0
        elif inp == I_DFD:
            x[0] = _clip(df, -dfc, dfc)
            x[1] = _clip(df - df_prev, -dfc, dfc)
        elif inp == I_EED:
            x[0] = _clip(buf[o_ins] * (e - buf[o_inr]), -dfc, dfc)
            x[1] = _clip(buf[o_ins + 1] * (ed - buf[o_inr + 1]), -dfc, dfc)
        else:
            x[0] = _clip(buf[o_ins] * (buf[H_KD] - buf[o_inr]), -dfc, dfc)
            x[1] = _clip(buf[o_ins + 1] * (buf[H_BD] - buf[o_inr + 1]), -dfc, dfc)
        # first hidden layer (61)
        if act == A_GC:
            gauss_hidden(cfg, theta, x, h)
        elif act == A_GA:
            gauss_amplitude_hidden(cfg, theta, x, h)
        elif act == A_CA:
            cauchy_hidden(cfg, theta, x, h)
        else:
            rising_hidden(cfg, theta, x, h)
        k_raw, b_raw = layer2_forward(cfg, theta, h, z, y, o)  # (62)
        # outputs
        if out == U_ABS:
            ka = k_raw
            ba = b_raw
            kd = _clip(ka, cfg[R_KMIN], cfg[R_KMAX])
        elif out == U_INC:
            ka = buf[o_base] + k_raw
            ba = buf[o_base + 1] + b_raw
            kd = _clip(ka, cfg[R_KMIN], cfg[R_KMAX])
        else:
            ka = k_raw
            ba = b_raw
            kd = buf[H_KD]
            if contact:
                kd = kd * buf[o_decay]
                if kd < cfg[R_KMIN]:
                    kd = cfg[R_KMIN]
        bd = _clip(ba, cfg[R_BMIN], cfg[R_BMAX])
        bd = damping_floor(cfg, kd, bd, kh)
        if buf[o_learn] != 0.0 and contact:
            d_k, d_b = error_signals(cfg, df, e, ed)
            if out == U_DMP:
                d_k = 0.0  # K_d is not the network's output
            layer2_grad(cfg, theta, z, h, y, o, ka, ba, d_k, d_b, grad)
            if act == A_GC:
                gauss_hidden_grad(cfg, theta, x, h, grad)
            elif act == A_GA:
                gauss_amplitude_grad(cfg, theta, x, h, grad)
            elif act == A_CA:
                cauchy_grad(cfg, theta, x, h, grad)
            else:
                rising_grad(cfg, theta, x, h, grad)
            rnn_update(cfg, theta, vel, grad)
        for j in range(int(cfg[R_N2])):
            z[j] = o[j]
        buf[o_kraw] = ka
        buf[o_braw] = ba
        md = cfg[R_MD]
        e1, ed1 = semi_implicit_step(e, ed, df, md, bd, kd, dt)  # (40)
        return commit(buf, x_d, e1, ed1, bh, kh, th, e_f, kd, bd, md, df, contact)

    return avic_net_variant_step


@cache
def avic_net_step(activation: str, net_input: str, outputs: str):
    """The compiled step of one variant, built from the template (its own numba function)."""
    AVICNetParams(activation, net_input, outputs)  # validates the names
    lay = avic_net_layout(activation, net_input, outputs)
    offs = [_offset(lay, f) for f in ("learn", "k_raw", "b_raw", "var_off", "cfg", "in_scale", "in_ref", "base",
                                      "k_decay")]
    return _build_step(_ACT[activation], _INP[net_input], _OUT[outputs], *offs)


class _Steps(dict):
    """name ``activation/net_input/outputs`` -> compiled step (built on first lookup)."""

    def __missing__(self, name):
        parts = name.split("/") if isinstance(name, str) else ()
        if len(parts) != 3:
            raise KeyError(name)
        step = _law_class(*parts).compiled_step
        self[name] = step
        return step


STEPS = _Steps()


# ----------------------------------------------------------------------------- initial weights
def init_variant_theta(p: RNNParams, activation: str, outputs: str) -> np.ndarray:
    """Initial weights: :func:`core.force.rnn_init.init_theta` with the variant's first layer; for
    ``increments`` the output weights are 0 (the law starts as AIC exactly)."""
    th = init_theta(p, hidden=HIDDEN_NUMPY[activation])
    if outputs == "increments":
        sl = theta_slices(p.n_in, p.n1, p.n2)
        th[sl["w1"]] = 0.0
        th[sl["w2"]] = 0.0
    return th


# ----------------------------------------------------------------------------- Python side
@register(twin="core.force.variants.net_twin:NetVariantTwin")
class AVICNetController(KernelForceLaw):
    """An AVIC variant (``net``: :class:`AVICNetParams`) as a force law; ``AVICNetController(dt, ...)``
    returns an instance of the variant's own class (its own layout and compiled step)."""

    kind = "avic_net"
    net: AVICNetParams

    def __new__(cls, dt=None, estimator=None, rnn=None, net=None, learn=True):
        if cls is AVICNetController:
            net = AVICNetParams() if net is None else net
            if not isinstance(net, AVICNetParams):
                raise InvalidParameter("net", net, "an AVICNetParams")
            cls = _law_class(net.activation, net.net_input, net.outputs)
        return super().__new__(cls)

    def __init__(self, dt: float, estimator: EstimatorParams | None = None, rnn: RNNParams | None = None,
                 net: AVICNetParams | None = None, learn: bool = True) -> None:
        self.dt = as_float("dt", dt)
        check_positive("dt", self.dt)
        self.estimator = EstimatorParams() if estimator is None else estimator
        if not isinstance(self.estimator, EstimatorParams):
            raise InvalidParameter("estimator", self.estimator, "an EstimatorParams")
        self.net = AVICNetParams() if net is None else net
        if not isinstance(self.net, AVICNetParams):
            raise InvalidParameter("net", self.net, "an AVICNetParams")
        self.rnn = RNNParams(n_in=self.net.n_in) if rnn is None else rnn
        if not isinstance(self.rnn, RNNParams):
            raise InvalidParameter("rnn", self.rnn, "an RNNParams")
        if self.rnn.n_in != self.net.n_in:
            raise InvalidParameter("rnn.n_in", self.rnn.n_in, f"{self.net.n_in} for net_input={self.net.net_input!r}")
        if self.net.activation == "gauss_amplitude" and self.rnn.learn_rbf and self.rnn.n_in > 1:
            raise InvalidParameter("rnn.learn_rbf", True, "False for gauss_amplitude with 2 inputs (one height)")
        if type(self).kind != f"avic_net/{self.net.name}":
            raise InvalidParameter("net", self.net.name, f"{type(self).kind[len('avic_net/'):]} (this class's variant)")
        self.learn = bool(learn)
        self.reset(math.nan, math.nan)

    def _dims(self) -> dict:
        rp = self.rnn
        return {"nth": rp.n_theta, "n2": rp.n2, "nwork": work_size(rp)}

    @property
    def k_decay_time(self) -> float:
        t = self.net.k_decay_time
        return self.rnn.B_d0 / self.rnn.K_d0 if t is None else t

    def _fill(self, v) -> None:
        ep, rp, net = self.estimator, self.rnn, self.net
        v.gamma_b[0], v.gamma_k[0], v.gamma_t[0] = ep.gammas
        v.k_min[0], v.threshold[0] = ep.k_min, ep.contact_threshold
        v.b_hat[0], v.k_hat[0], v.theta_hat[0] = ep.b_e0, ep.k_e0, ep.theta0
        th = init_variant_theta(rp, net.activation, net.outputs)
        v.learn[0] = 1.0 if self.learn else 0.0
        v.cfg[:] = rnn_config(rp, k_hat0=ep.k_e0, dt=self.dt)
        v.theta[:] = th
        v.z[:] = initial_state_z(rp, th, hidden=HIDDEN_NUMPY[net.activation])
        v.K_d[0], v.B_d[0], v.M_d[0] = rp.K_d0, rp.B_d0, rp.M_d
        if net.net_input == "e_edot":
            v.in_scale[:] = (rp.K_d0, rp.B_d0)
            v.in_ref[:] = 0.0
        elif net.net_input == "Kd_Bd":
            v.in_scale[:] = (net.input_scale / rp.K_d0, net.input_scale / rp.B_d0)
            v.in_ref[:] = (rp.K_d0, rp.B_d0)
        if net.outputs == "increments":
            v.base[:] = (rp.K_d0, rp.B_d0)
        if net.outputs == "damping_only":
            v.k_decay[0] = math.exp(-self.dt / self.k_decay_time)
        b = self.bound
        v.var_off[:] = [b.offset("theta"), b.offset("vel"), b.offset("z"), b.offset("work"), b.size]

    def initial_state(self) -> RNNState:
        """The network's initial state (weights, momentum, recurrent state) of this variant."""
        th = init_variant_theta(self.rnn, self.net.activation, self.net.outputs)
        return RNNState(th, np.zeros_like(th), initial_state_z(self.rnn, th, hidden=HIDDEN_NUMPY[self.net.activation]))

    @property
    def theta(self) -> np.ndarray:
        return self.views().theta.copy()


@cache
def _law_class(activation: str, net_input: str, outputs: str):
    """The variant's own KernelForceLaw subclass (kind, layout, compiled step)."""
    step = avic_net_step(activation, net_input, outputs)
    name = "AVICNet_" + "_".join((activation, net_input, outputs))
    cls = type(name, (AVICNetController,), {"kind": f"avic_net/{activation}/{net_input}/{outputs}",
                                            "layout": avic_net_layout(activation, net_input, outputs),
                                            "compiled_step": step, "__module__": __name__})
    return register(cls, twin="core.force.variants.net_twin:NetVariantTwin")
