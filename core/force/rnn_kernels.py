"""Compiled hot path of the recurrent impedance network (60)-(62) (definition: :mod:`core.force.rnn_net`).

Three layouts (:mod:`core.layout`):

* :data:`CFG`: the float64 config vector ``cfg`` (sizes, scales, limits, rates);
  it also carries the bound offsets of the two others, so the kernels take no
  extra offset arguments;
* :data:`THETA`: the flat weight vector ``theta = [c (n1 x n_in, row-major), b (n1),
  W (n2 x n1, W[j, i] = w_ij), U (n2), B (n2), w1 (n2), w2 (n2)]``;
* :data:`RNN_WORK`: the scratch vector (x, h, y, o, grad, out).

The kernels (``rnn_forward``, ``rnn_grad``, ``rnn_update``, ``rnn_online_step``)
are tested equal to the torch definition to 1e-12 (tests/test_rnn.py).  This
module does not import torch.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from core.errors import InvalidParameter
from core.force.params import RNNParams
from core.layout import Layout

__all__ = ["CFG", "THETA", "RNN_WORK", "theta_slices", "work_size", "rnn_config", "floor_zeta", "step_rates",
           "rnn_forward", "rnn_grad", "rnn_update", "rnn_online_step", "gauss_hidden", "gauss_hidden_grad",
           "layer2_forward", "layer2_grad", "damping_floor", "error_signals",
           "OUT_KD", "OUT_BD", "OUT_KRAW", "OUT_BRAW"]

THETA = Layout("rnn_theta", [("c", ("n1", "n_in")), ("b", "n1"), ("W", ("n2", "n1")), ("U", "n2"), ("B", "n2"),
                             ("w1", "n2"), ("w2", "n2")])
TH_C, TH_B, TH_W, TH_U, TH_BIAS, TH_W1, TH_W2 = THETA.indices(*THETA.names)
RNN_WORK = Layout("rnn_work", [("x", 2), ("h", "n1"), ("y", "n2"), ("o", "n2"), ("grad", "nth"), ("out", 4)])
WK_X, WK_H, WK_Y, WK_O, WK_GRAD, WK_OUT = RNN_WORK.indices(*RNN_WORK.names)
X_DF, X_DDF = range(2)                      # the two entries of x
OUT_KD, OUT_BD, OUT_KRAW, OUT_BRAW = range(4)  # the four entries of out
CFG = Layout("rnn_cfg", [(f, 1) for f in (
    "n_in", "n1", "n2", "alpha", "K_s", "B_s", "K_min", "K_max", "B_min", "B_max", "eta", "momentum",
    "learn_rbf", "w_max", "wo_max", "u_max", "width_min", "df_clip", "delta_max", "zeta", "floor", "M_d")]
    + [("theta_off", len(THETA.names) + 1), ("work_off", len(RNN_WORK.names) + 1)])
(R_NIN, R_N1, R_N2, R_ALPHA, R_KS, R_BS, R_KMIN, R_KMAX, R_BMIN, R_BMAX, R_ETA, R_MOM, R_LEARN_RBF, R_WMAX,
 R_WOMAX, R_UMAX, R_WIDTH_MIN, R_DFCLIP, R_DMAX, R_ZETA, R_FLOOR, R_MD, R_THOFF, R_WOFF) = CFG.offsets(*CFG.names)
R_SIZE = CFG.bind().size
_FLOOR_CODE = {"none": 0.0, "impedance": 1.0, "closed_loop": 2.0}


def _bind(p: RNNParams):
    return THETA.bind(n_in=p.n_in, n1=p.n1, n2=p.n2), RNN_WORK.bind(n1=p.n1, n2=p.n2, nth=p.n_theta)


def theta_slices(n_in: int, n1: int, n2: int) -> dict[str, slice]:
    """Named slices of the flat weight vector."""
    b = THETA.bind(n_in=n_in, n1=n1, n2=n2)
    return {f: b.slice(f) for f in THETA.names}


def work_size(p: RNNParams) -> int:
    """Length of the scratch vector of :func:`rnn_online_step` (layout :data:`RNN_WORK`)."""
    return _bind(p)[1].size


def floor_zeta(p: RNNParams, k_hat0: float) -> float:
    """The damping floor's ratio: ``zeta_min``, capped at the initial ratio if ``floor_reference="initial"``."""
    if p.floor_reference == "absolute" or p.damping_floor == "none":
        return p.zeta_min
    kk = p.K_d0 + k_hat0 if p.damping_floor == "closed_loop" else p.K_d0
    if not kk > 0.0:
        return p.zeta_min
    return min(p.zeta_min, p.B_d0 / (2.0 * math.sqrt(p.M_d * kk)))


def step_rates(p: RNNParams, dt: float | None) -> tuple[float, float]:
    """Per-step (eta, momentum factor) of ``p`` at control step ``dt`` (see ``RNNParams.rate_basis``)."""
    if p.rate_basis == "per_step":
        return p.eta, p.momentum
    if dt is None or not (isinstance(dt, (int, float, np.floating)) and math.isfinite(dt) and dt > 0):
        raise InvalidParameter("dt", dt, "the control step (s) > 0: RNNParams.rate_basis is 'per_second'")
    p.check_step_eta(p.eta * dt)
    return p.eta * dt, (math.exp(-dt / p.momentum) if p.momentum > 0.0 else 0.0)


def rnn_config(p: RNNParams, k_hat0: float = 0.0, dt: float | None = None) -> np.ndarray:
    """The config vector (layout :data:`CFG`) of ``p``, with the THETA / RNN_WORK offsets bound.

    ``k_hat0``: the initial stiffness estimate, which sets the floor's ratio (:func:`floor_zeta`);
    ``dt``: the control step, which turns per-second rates into per-step ones (:func:`step_rates`).
    """
    eta, mom = step_rates(p, dt)
    bc = CFG.bind()
    cfg = bc.alloc()
    v = bc.views(cfg)
    bt, bw = _bind(p)
    vals = {"n_in": p.n_in, "n1": p.n1, "n2": p.n2, "alpha": p.elu_alpha, "K_s": p.K_d0, "B_s": p.B_d0,
            "K_min": p.K_min, "K_max": p.K_max, "B_min": p.B_min, "B_max": p.B_max, "eta": eta,
            "momentum": mom, "learn_rbf": float(bool(p.learn_rbf)), "w_max": p.w_max, "wo_max": p.wo_max,
            "u_max": p.u_max, "width_min": p.width_min, "df_clip": p.df_clip, "delta_max": p.delta_max,
            "zeta": floor_zeta(p, k_hat0), "floor": _FLOOR_CODE[p.damping_floor], "M_d": p.M_d,
            "theta_off": bt.off, "work_off": bw.off}
    for k, val in vals.items():
        getattr(v, k)[:] = val
    return cfg


@njit(cache=True, inline="always")
def _layout(cfg):
    """Sizes and the THETA offsets (bound once in :func:`rnn_config`, stored in ``cfg``)."""
    n_in, n1, n2 = int(cfg[R_NIN]), int(cfg[R_N1]), int(cfg[R_N2])
    return (n_in, n1, n2, int(cfg[R_THOFF + TH_B]), int(cfg[R_THOFF + TH_W]), int(cfg[R_THOFF + TH_U]),
            int(cfg[R_THOFF + TH_BIAS]), int(cfg[R_THOFF + TH_W1]), int(cfg[R_THOFF + TH_W2]))


@njit(cache=True, inline="always")
def _wfield(work, cfg, i):
    """Field ``i`` of the scratch vector (RNN_WORK offsets stored in ``cfg``)."""
    return work[int(cfg[R_WOFF + i]):int(cfg[R_WOFF + i + 1])]


@njit(cache=True)
def gauss_hidden(cfg, theta, x, h):
    """First hidden layer (61), Gaussian units of centre c_i, width b_i: ``h_i = exp(-|x - c_i|^2 / (2 b_i^2))``."""
    n_in, n1, _, ob, _, _, _, _, _ = _layout(cfg)
    for i in range(n1):
        s = 0.0
        for d in range(n_in):
            u = x[d] - theta[i * n_in + d]
            s += u * u
        bw = theta[ob + i]
        h[i] = math.exp(-s / (2.0 * (bw * bw)))


@njit(cache=True)
def layer2_forward(cfg, theta, h, zprev, y, o):
    """Second hidden layer (62) and the scaled linear outputs from ``h``: fills y, o; returns (K_raw, B_raw)."""
    _, n1, n2, _, ow, ou, obias, o1, o2 = _layout(cfg)
    alpha = cfg[R_ALPHA]
    kr = 0.0
    br = 0.0
    for j in range(n2):
        n = 0.0
        for i in range(n1):
            n += theta[ow + j * n1 + i] * h[i]
        yj = n + theta[ou + j] * zprev[j] + theta[obias + j]
        y[j] = yj
        if yj > 0.0:
            oj = yj
        else:
            oj = alpha * (math.exp(yj) - 1.0)  # torch uses expm1: differs by <= 1 ulp of alpha
        o[j] = oj
        kr += theta[o1 + j] * oj
        br += theta[o2 + j] * oj
    return cfg[R_KS] * kr, cfg[R_BS] * br


@njit(cache=True)
def rnn_forward(cfg, theta, x, zprev, h, y, o):
    """Forward pass (61)-(62); fills h, y, o and returns the unclipped (K_raw, B_raw)."""
    gauss_hidden(cfg, theta, x, h)
    return layer2_forward(cfg, theta, h, zprev, y, o)


@njit(cache=True)
def layer2_grad(cfg, theta, zprev, h, y, o, k_raw, b_raw, d_k, d_b, grad):
    """Gradient of ``L = d_k clip(K_raw) + d_b clip(B_raw)`` w.r.t. the second layer and output weights.

    Writes the W, U, B, w1, w2 slots of ``grad``, zeroes the first layer's c slots and leaves
    dL/dh_i in the b slots (read by the first layer's backward piece, e.g. :func:`gauss_hidden_grad`).
    """
    n_in, n1, n2, ob, ow, ou, obias, o1, o2 = _layout(cfg)
    alpha = cfg[R_ALPHA]
    mk = 1.0 if (k_raw >= cfg[R_KMIN] and k_raw <= cfg[R_KMAX]) else 0.0
    mb = 1.0 if (b_raw >= cfg[R_BMIN] and b_raw <= cfg[R_BMAX]) else 0.0
    gk = d_k * mk * cfg[R_KS]
    gb = d_b * mb * cfg[R_BS]
    for i in range(n1):
        grad[ob + i] = 0.0
        for d in range(n_in):
            grad[i * n_in + d] = 0.0
    for j in range(n2):
        grad[o1 + j] = gk * o[j]
        grad[o2 + j] = gb * o[j]
        go = gk * theta[o1 + j] + gb * theta[o2 + j]
        if y[j] > 0.0:
            gy = go
        else:
            gy = go * (o[j] + alpha)  # ELU'(y) = alpha e^y = ELU(y) + alpha for y <= 0
        grad[ou + j] = gy * zprev[j]
        grad[obias + j] = gy
        for i in range(n1):
            grad[ow + j * n1 + i] = gy * h[i]
            # accumulate dL/dh_i in the b-slot temporarily
            grad[ob + i] += gy * theta[ow + j * n1 + i]


@njit(cache=True)
def gauss_hidden_grad(cfg, theta, x, h, grad):
    """The c and b slots of ``grad`` for :func:`gauss_hidden`, from dL/dh_i left in the b slots."""
    n_in, n1, _, ob, _, _, _, _, _ = _layout(cfg)
    for i in range(n1):
        gh = grad[ob + i]
        bw = theta[ob + i]
        s = 0.0
        for d in range(n_in):
            u = x[d] - theta[i * n_in + d]
            s += u * u
            grad[i * n_in + d] = gh * h[i] * u / (bw * bw)
        grad[ob + i] = gh * h[i] * s / (bw * bw * bw)


@njit(cache=True)
def rnn_grad(cfg, theta, x, zprev, h, y, o, k_raw, b_raw, d_k, d_b, grad):
    """Gradient of ``L = d_k clip(K_raw) + d_b clip(B_raw)`` w.r.t. theta (z held constant)."""
    layer2_grad(cfg, theta, zprev, h, y, o, k_raw, b_raw, d_k, d_b, grad)
    gauss_hidden_grad(cfg, theta, x, h, grad)


@njit(cache=True)
def _clip(v, lo, hi):
    if v < lo:
        return lo
    if v > hi:
        return hi
    return v


@njit(cache=True)
def rnn_update(cfg, theta, vel, grad):
    """Momentum step ``v = mom v - eta g; theta = proj(theta + v)`` (box projections)."""
    n_in, n1, n2, ob, ow, ou, obias, o1, _ = _layout(cfg)
    eta, mom = cfg[R_ETA], cfg[R_MOM]
    wmax, womax, umax = cfg[R_WMAX], cfg[R_WOMAX], cfg[R_UMAX]
    if cfg[R_LEARN_RBF] != 0.0:
        dfc, wmin = cfg[R_DFCLIP], cfg[R_WIDTH_MIN]
        for q in range(0, ob):
            v = mom * vel[q] - eta * grad[q]
            vel[q] = v
            theta[q] = _clip(theta[q] + v, -dfc, dfc)
        for q in range(ob, ow):
            v = mom * vel[q] - eta * grad[q]
            vel[q] = v
            t = theta[q] + v
            theta[q] = t if t > wmin else wmin
    for q in range(ow, ou):
        v = mom * vel[q] - eta * grad[q]
        vel[q] = v
        theta[q] = _clip(theta[q] + v, -wmax, wmax)
    for q in range(ou, obias):
        v = mom * vel[q] - eta * grad[q]
        vel[q] = v
        theta[q] = _clip(theta[q] + v, -umax, umax)
    for q in range(obias, o1):
        v = mom * vel[q] - eta * grad[q]
        vel[q] = v
        theta[q] = _clip(theta[q] + v, -wmax, wmax)
    for q in range(o1, theta.shape[0]):
        v = mom * vel[q] - eta * grad[q]
        vel[q] = v
        theta[q] = _clip(theta[q] + v, -womax, womax)


@njit(cache=True)
def damping_floor(cfg, kd, bd, k_hat):
    """B_d raised to the damping floor of ``cfg`` (none / 2 zeta sqrt(M_d K_d) / closed loop), capped at B_max."""
    fl = cfg[R_FLOOR]
    if fl != 0.0:
        kk = kd + k_hat if fl == 2.0 else kd
        if kk < 0.0:
            kk = 0.0
        floor = 2.0 * cfg[R_ZETA] * math.sqrt(cfg[R_MD] * kk)
        if bd < floor:
            bd = floor
        if bd > cfg[R_BMAX]:
            bd = cfg[R_BMAX]
    return bd


@njit(cache=True)
def error_signals(cfg, df, e, ed):
    """The one-step rule's error signals ``(delta_K, delta_B) = (sat(dF e), sat(dF ed))`` (saturated at delta_max)."""
    dmax = cfg[R_DMAX]
    return _clip(df * e, -dmax, dmax), _clip(df * ed, -dmax, dmax)


@njit(cache=True)
def rnn_online_step(cfg, theta, vel, z, work, df, df_prev, e, ed, k_hat, learn):
    """One network step: forward, damping floor, (if ``learn``) gradient + update, z <- o.

    Writes the ``out`` field of ``work`` (``OUT_KD, OUT_BD, OUT_KRAW, OUT_BRAW``) and returns 0, or returns 1 without
    touching any state if an input is not finite.
    """
    if not (math.isfinite(df) and math.isfinite(df_prev) and math.isfinite(e)
            and math.isfinite(ed) and math.isfinite(k_hat)):
        return 1
    n_in, n2 = int(cfg[R_NIN]), int(cfg[R_N2])
    dfc = cfg[R_DFCLIP]
    x = _wfield(work, cfg, WK_X)
    h = _wfield(work, cfg, WK_H)
    y = _wfield(work, cfg, WK_Y)
    o = _wfield(work, cfg, WK_O)
    grad = _wfield(work, cfg, WK_GRAD)
    out = _wfield(work, cfg, WK_OUT)
    x[X_DF] = _clip(df, -dfc, dfc)
    x[X_DDF] = _clip(df - df_prev, -dfc, dfc) if n_in > 1 else 0.0
    k_raw, b_raw = rnn_forward(cfg, theta, x, z, h, y, o)
    kd = _clip(k_raw, cfg[R_KMIN], cfg[R_KMAX])
    bd = _clip(b_raw, cfg[R_BMIN], cfg[R_BMAX])
    bd = damping_floor(cfg, kd, bd, k_hat)
    if learn:
        d_k, d_b = error_signals(cfg, df, e, ed)
        rnn_grad(cfg, theta, x, z, h, y, o, k_raw, b_raw, d_k, d_b, grad)
        rnn_update(cfg, theta, vel, grad)
    for j in range(n2):
        z[j] = o[j]
    out[OUT_KD] = kd
    out[OUT_BD] = bd
    out[OUT_KRAW] = k_raw
    out[OUT_BRAW] = b_raw
    return 0
