"""Recurrent variable-impedance network (60)-(62): torch definition + numba hot path.

Structure (equations.md section 8; the paper's Table 1 is lost):

* input ``x = clip(dF, +-df_clip)`` (n_in = 1), optionally also ``clip(dF - dF_prev)``;
* first hidden layer, Gaussian units (61): ``h_i = exp(-|x - c_i|^2 / (2 b_i^2))``;
* second hidden layer, recurrent ELU units (62): ``n_j = sum_i w_ij h_i``,
  ``z_j = ELU(y_j(k-1))``, ``y_j = n_j + U_j z_j + B_j``, ``o_j = ELU(y_j)``;
* outputs ``K_d = clip(K_d0 sum_j w_j1 o_j, K_min, K_max)``,
  ``B_d = clip(B_d0 sum_j w_j2 o_j, B_min, B_max)`` (scaled linear outputs, so the
  weights are O(1) and the initial outputs are K_d0, B_d0);
* damping floor (projection, not differentiated): ``B_d <- min(B_max, max(B_d,
  2 zeta_min sqrt(M_d (K_d + k_hat))))`` (closed-loop ratio (53)) or
  ``2 zeta_min sqrt(M_d K_d)`` (impedance ratio (60)).

Online learning (the paper gives no rule): minimise ``E = 1/2 dF^2`` with the plant
Jacobian replaced by its sign, one step of the semi-implicit impedance filter giving
``d dF/d K_d ~ (k_hat dt^2/M_d) e`` and ``d dF/d B_d ~ (k_hat dt^2/M_d) ed`` (positive
factor absorbed into eta).  The error signals ``delta_K = sat(dF e)``,
``delta_B = sat(dF ed)`` (saturated at +-delta_max) are back-propagated with
one-step truncated BPTT (z is a constant input), i.e. the weight gradient is the
autograd gradient of the surrogate ``L = delta_K K_d + delta_B B_d`` (before the floor).
Momentum: ``v <- momentum v - eta g``, ``theta <- proj(theta + v)`` with box
projections that keep |U_j| <= u_max < 1, so the recurrence is contractive and every
quantity stays finite and bounded for any finite input sequence.

Flat weight layout ``theta``: ``[c (n1 x n_in, row-major), b (n1), W (n2 x n1,
W[j, i] = w_ij), U (n2), B (n2), w1 (n2), w2 (n2)]``.

torch (float64) is the definition and the gradient oracle; the numba kernels
(``rnn_forward``, ``rnn_grad``, ``rnn_online_step``) are the hot path and are tested
equal to it to 1e-12.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from numba import njit

from core._validate import as_float
from core.errors import InvalidParameter
from core.force.params import RNNParams

__all__ = [
    "ImpedanceRNN",
    "RNNState",
    "ImpedanceRNNLearner",
    "init_theta",
    "theta_slices",
    "rnn_config",
    "rnn_forward",
    "rnn_grad",
    "rnn_online_step",
    "rnn_reference_step",
    "work_size",
]

# indices of the float64 config vector used by the kernels
R_NIN, R_N1, R_N2, R_ALPHA, R_KS, R_BS, R_KMIN, R_KMAX, R_BMIN, R_BMAX = range(10)
R_ETA, R_MOM, R_LEARN_RBF, R_WMAX, R_WOMAX, R_UMAX, R_WIDTH_MIN, R_DFCLIP = range(10, 18)
R_DMAX, R_ZETA, R_FLOOR, R_MD = range(18, 22)
R_SIZE = 22
_FLOOR_CODE = {"none": 0.0, "impedance": 1.0, "closed_loop": 2.0}


def theta_slices(n_in: int, n1: int, n2: int) -> dict[str, slice]:
    """Named slices of the flat weight vector."""
    sizes = (("c", n1 * n_in), ("b", n1), ("W", n2 * n1), ("U", n2), ("B", n2), ("w1", n2), ("w2", n2))
    out, o = {}, 0
    for name, s in sizes:
        out[name] = slice(o, o + s)
        o += s
    return out


def work_size(p: RNNParams) -> int:
    """Length of the scratch vector of :func:`rnn_online_step`: x(2), h, y, o, grad, out(4)."""
    return 2 + p.n1 + 2 * p.n2 + p.n_theta + 4


def rnn_config(p: RNNParams) -> np.ndarray:
    cfg = np.zeros(R_SIZE)
    cfg[R_NIN], cfg[R_N1], cfg[R_N2] = p.n_in, p.n1, p.n2
    cfg[R_ALPHA], cfg[R_KS], cfg[R_BS] = p.elu_alpha, p.K_d0, p.B_d0
    cfg[R_KMIN], cfg[R_KMAX], cfg[R_BMIN], cfg[R_BMAX] = p.K_min, p.K_max, p.B_min, p.B_max
    cfg[R_ETA], cfg[R_MOM], cfg[R_LEARN_RBF] = p.eta, p.momentum, float(bool(p.learn_rbf))
    cfg[R_WMAX], cfg[R_WOMAX], cfg[R_UMAX], cfg[R_WIDTH_MIN] = p.w_max, p.wo_max, p.u_max, p.width_min
    cfg[R_DFCLIP], cfg[R_DMAX], cfg[R_ZETA] = p.df_clip, p.delta_max, p.zeta_min
    cfg[R_FLOOR], cfg[R_MD] = _FLOOR_CODE[p.damping_floor], p.M_d
    return cfg


# ----------------------------------------------------------------------------- numba kernels
@njit(cache=True)
def _layout(cfg):
    """Sizes and offsets of the flat weight vector theta: centres (n1 n_in), widths (n1),
    W (n2 n1), recurrent U (n2), biases (n2), output weights for K (n2) and B (n2)."""
    n_in, n1, n2 = int(cfg[R_NIN]), int(cfg[R_N1]), int(cfg[R_N2])
    ob = n1 * n_in
    ow = ob + n1
    ou = ow + n2 * n1
    obias = ou + n2
    o1 = obias + n2
    return n_in, n1, n2, ob, ow, ou, obias, o1, o1 + n2


@njit(cache=True)
def rnn_forward(cfg, theta, x, zprev, h, y, o):
    """Forward pass (61)-(62); fills h, y, o and returns the unclipped (K_raw, B_raw)."""
    n_in, n1, n2, ob, ow, ou, obias, o1, o2 = _layout(cfg)
    alpha = cfg[R_ALPHA]
    for i in range(n1):
        s = 0.0
        for d in range(n_in):
            u = x[d] - theta[i * n_in + d]
            s += u * u
        bw = theta[ob + i]
        h[i] = math.exp(-s / (2.0 * (bw * bw)))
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
def rnn_grad(cfg, theta, x, zprev, h, y, o, k_raw, b_raw, d_k, d_b, grad):
    """Gradient of ``L = d_k clip(K_raw) + d_b clip(B_raw)`` w.r.t. theta (z held constant)."""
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
def rnn_online_step(cfg, theta, vel, z, work, df, df_prev, e, ed, k_hat, learn):
    """One network step: forward, damping floor, (if ``learn``) gradient + update, z <- o.

    Writes ``work[-4:] = (K_d, B_d, K_raw, B_raw)`` and returns 0, or returns 1 without
    touching any state if an input is not finite.
    """
    if not (math.isfinite(df) and math.isfinite(df_prev) and math.isfinite(e)
            and math.isfinite(ed) and math.isfinite(k_hat)):
        return 1
    n_in, n1, n2 = int(cfg[R_NIN]), int(cfg[R_N1]), int(cfg[R_N2])
    nth = theta.shape[0]
    dfc = cfg[R_DFCLIP]
    x = work[0:2]
    h = work[2:2 + n1]
    y = work[2 + n1:2 + n1 + n2]
    o = work[2 + n1 + n2:2 + n1 + 2 * n2]
    grad = work[2 + n1 + 2 * n2:2 + n1 + 2 * n2 + nth]
    out = work[2 + n1 + 2 * n2 + nth:]
    x[0] = _clip(df, -dfc, dfc)
    x[1] = _clip(df - df_prev, -dfc, dfc) if n_in > 1 else 0.0
    k_raw, b_raw = rnn_forward(cfg, theta, x, z, h, y, o)
    kd = _clip(k_raw, cfg[R_KMIN], cfg[R_KMAX])
    bd = _clip(b_raw, cfg[R_BMIN], cfg[R_BMAX])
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
    if learn:
        dmax = cfg[R_DMAX]
        d_k = _clip(df * e, -dmax, dmax)
        d_b = _clip(df * ed, -dmax, dmax)
        rnn_grad(cfg, theta, x, z, h, y, o, k_raw, b_raw, d_k, d_b, grad)
        rnn_update(cfg, theta, vel, grad)
    for j in range(n2):
        z[j] = o[j]
    out[0] = kd
    out[1] = bd
    out[2] = k_raw
    out[3] = b_raw
    return 0


# ----------------------------------------------------------------------------- initialisation
def _forward_numpy(p: RNNParams, theta: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Hidden outputs o for a batch: x (..., >= n_in), z (..., n2) -> o (..., n2)."""
    sl = theta_slices(p.n_in, p.n1, p.n2)
    c = theta[sl["c"]].reshape(p.n1, p.n_in)
    bw = theta[sl["b"]]
    x = np.asarray(x, dtype=np.float64)
    h = np.exp(-np.sum((x[..., None, :p.n_in] - c) ** 2, axis=-1) / (2.0 * bw * bw))
    y = h @ theta[sl["W"]].reshape(p.n2, p.n1).T + theta[sl["U"]] * z + theta[sl["B"]]
    return np.where(y > 0, y, p.elu_alpha * np.expm1(np.minimum(y, 0.0)))


def _fixed_point(p: RNNParams, theta: np.ndarray, x: np.ndarray, iters: int = 2000) -> np.ndarray:
    """Stationary hidden output o* = ELU(W h(x) + U o* + B) (a contraction since |U| < 1, alpha <= 1)."""
    x = np.asarray(x, dtype=np.float64)
    o = np.zeros(x.shape[:-1] + (p.n2,))
    for _ in range(iters):
        o_new = _forward_numpy(p, theta, x, o)
        if np.max(np.abs(o_new - o)) <= 1e-15:
            break
        o = o_new
    return o


def init_theta(p: RNNParams) -> np.ndarray:
    """Deterministic initial weights (seed ``p.seed``).

    Hidden weights/biases/self-feedback uniform in [-init_scale, init_scale] (U also
    clipped to u_max).  The output weights are the least-squares fit that makes the
    *stationary* outputs (recurrent fixed point) equal K_d0, B_d0 over the input range
    of the basis, dF in [min c - 2 b, max c + 2 b] (within a few per cent), corrected
    (minimum norm) to be exact at dF = 0.  So AVIC starts with the same impedance as AIC.
    """
    rng = np.random.default_rng(p.seed)
    s = p.init_scale
    sl = theta_slices(p.n_in, p.n1, p.n2)
    th = np.zeros(p.n_theta)
    th[sl["c"]] = np.asarray(p.centers).ravel()
    th[sl["b"]] = np.maximum(np.asarray(p.widths), p.width_min)
    th[sl["W"]] = rng.uniform(-s, s, p.n2 * p.n1)
    th[sl["U"]] = np.clip(rng.uniform(-s, s, p.n2), -p.u_max, p.u_max)
    th[sl["B"]] = rng.uniform(-s, s, p.n2)
    cen = np.asarray(p.centers)[:, 0]
    wid = float(np.max(p.widths))
    xs = np.linspace(cen.min() - 2.0 * wid, cen.max() + 2.0 * wid, 41)
    omat = _fixed_point(p, th, np.stack([xs, np.zeros_like(xs)], axis=1))
    o0 = _fixed_point(p, th, np.zeros(2))
    nrm = float(o0 @ o0)
    if not nrm > 1e-12:
        raise InvalidParameter("seed", p.seed, "a seed whose initial hidden activations are not all zero")
    w = np.linalg.lstsq(omat, np.ones(xs.size), rcond=1e-10)[0]
    w = w + (1.0 - float(w @ o0)) * o0 / nrm  # exact at dF = 0
    if np.max(np.abs(w)) > p.wo_max:
        raise InvalidParameter("wo_max", p.wo_max, f">= {np.max(np.abs(w)):.4g} (initial output weights)")
    th[sl["w1"]] = w
    th[sl["w2"]] = w
    return th


def initial_state_z(p: RNNParams, theta: np.ndarray) -> np.ndarray:
    """Recurrent state z at the stationary point for dF = 0 (used as the initial z)."""
    return _fixed_point(p, theta, np.zeros(2))


# ----------------------------------------------------------------------------- torch definition
class ImpedanceRNN(torch.nn.Module):
    """torch definition of (61)-(62) (float64); ``forward(x, z_prev) -> (K_d, B_d, y, K_raw, B_raw)``.

    ``x`` has shape (n_in,), ``z_prev`` (n2,) and is treated as a constant
    (one-step truncated BPTT).  K_d, B_d are the clipped outputs *before* the damping
    floor; ``o = ELU(y)`` is the next step's z.
    """

    def __init__(self, params: RNNParams | None = None, theta: np.ndarray | None = None) -> None:
        super().__init__()
        self.params = RNNParams() if params is None else params
        p = self.params
        th = init_theta(p) if theta is None else np.asarray(theta, dtype=np.float64)
        if th.shape != (p.n_theta,):
            raise InvalidParameter("theta", theta, f"shape ({p.n_theta},)")
        sl = theta_slices(p.n_in, p.n1, p.n2)
        shapes = {"c": (p.n1, p.n_in), "b": (p.n1,), "W": (p.n2, p.n1), "U": (p.n2,), "B": (p.n2,),
                  "w1": (p.n2,), "w2": (p.n2,)}
        for key, shp in shapes.items():
            setattr(self, "p_" + key, torch.nn.Parameter(torch.tensor(th[sl[key]].reshape(shp),
                                                                      dtype=torch.float64)))

    _KEYS = ("c", "b", "W", "U", "B", "w1", "w2")

    def theta(self) -> np.ndarray:
        return np.concatenate([getattr(self, "p_" + k).detach().numpy().ravel() for k in self._KEYS])

    def load_theta(self, theta: np.ndarray) -> None:
        p = self.params
        sl = theta_slices(p.n_in, p.n1, p.n2)
        with torch.no_grad():
            for k in self._KEYS:
                par = getattr(self, "p_" + k)
                par.copy_(torch.tensor(np.asarray(theta)[sl[k]].reshape(par.shape), dtype=torch.float64))

    def flat_grad(self) -> np.ndarray:
        return np.concatenate([(getattr(self, "p_" + k).grad if getattr(self, "p_" + k).grad is not None
                                else torch.zeros_like(getattr(self, "p_" + k))).detach().numpy().ravel()
                               for k in self._KEYS])

    def forward(self, x: torch.Tensor, z_prev: torch.Tensor):
        p = self.params
        x = x.reshape(-1)[: p.n_in]
        s = torch.sum((x[None, :] - self.p_c) ** 2, dim=1)
        h = torch.exp(-s / (2.0 * (self.p_b * self.p_b)))
        y = self.p_W @ h + self.p_U * z_prev.detach() + self.p_B
        o = torch.where(y > 0, y, p.elu_alpha * torch.expm1(torch.clamp(y, max=0.0)))
        k_raw = p.K_d0 * torch.dot(self.p_w1, o)
        b_raw = p.B_d0 * torch.dot(self.p_w2, o)
        return (torch.clamp(k_raw, p.K_min, p.K_max), torch.clamp(b_raw, p.B_min, p.B_max), y, k_raw, b_raw)


def _floor(p: RNNParams, kd: float, bd: float, k_hat: float) -> float:
    if p.damping_floor == "none":
        return bd
    kk = kd + k_hat if p.damping_floor == "closed_loop" else kd
    fl = 2.0 * p.zeta_min * math.sqrt(p.M_d * max(kk, 0.0))
    return min(p.B_max, max(bd, fl))


def rnn_reference_step(net: ImpedanceRNN, vel: np.ndarray, z: np.ndarray, df: float, df_prev: float,
                       e: float, ed: float, k_hat: float, learn: bool = True) -> tuple[float, float]:
    """Readable (torch + numpy) version of :func:`rnn_online_step`; updates net, vel, z in place."""
    p = net.params
    x = np.array([min(max(df, -p.df_clip), p.df_clip), min(max(df - df_prev, -p.df_clip), p.df_clip)])
    net.zero_grad()
    kd_t, bd_t, y, _, _ = net(torch.tensor(x[: p.n_in]), torch.tensor(z))
    kd = float(kd_t.detach())
    bd = _floor(p, kd, float(bd_t.detach()), k_hat)
    o = torch.where(y > 0, y, p.elu_alpha * torch.expm1(torch.clamp(y, max=0.0))).detach().numpy()
    if learn:
        d_k = min(max(df * e, -p.delta_max), p.delta_max)
        d_b = min(max(df * ed, -p.delta_max), p.delta_max)
        (d_k * kd_t + d_b * bd_t).backward()
        g = net.flat_grad()
        th = net.theta()
        sl = theta_slices(p.n_in, p.n1, p.n2)
        start = 0 if p.learn_rbf else sl["W"].start
        vel[start:] = p.momentum * vel[start:] - p.eta * g[start:]
        th[start:] = th[start:] + vel[start:]
        th[sl["c"]] = np.clip(th[sl["c"]], -p.df_clip, p.df_clip)
        th[sl["b"]] = np.maximum(th[sl["b"]], p.width_min)
        th[sl["W"]] = np.clip(th[sl["W"]], -p.w_max, p.w_max)
        th[sl["U"]] = np.clip(th[sl["U"]], -p.u_max, p.u_max)
        th[sl["B"]] = np.clip(th[sl["B"]], -p.w_max, p.w_max)
        th[sl["w1"]] = np.clip(th[sl["w1"]], -p.wo_max, p.wo_max)
        th[sl["w2"]] = np.clip(th[sl["w2"]], -p.wo_max, p.wo_max)
        net.load_theta(th)
    z[:] = o
    return kd, bd


# ----------------------------------------------------------------------------- state + learner
@dataclass
class RNNState:
    """Mutable network state: weights theta, momentum buffer vel, recurrent state z, last dF."""

    theta: np.ndarray
    vel: np.ndarray
    z: np.ndarray
    df_prev: float = 0.0

    @classmethod
    def initial(cls, p: RNNParams) -> RNNState:
        th = init_theta(p)
        return cls(th, np.zeros(p.n_theta), initial_state_z(p, th), 0.0)

    def copy(self) -> RNNState:
        return RNNState(self.theta.copy(), self.vel.copy(), self.z.copy(), self.df_prev)


class ImpedanceRNNLearner:
    """Stand-alone online network (kernel-backed): ``step(df, e, ed, k_hat) -> (K_d, B_d)``.

    Non-finite arguments raise :class:`InvalidParameter` (a caller error); inside the
    controllers a non-finite force raises :class:`core.errors.SimulationDiverged`.
    Finite inputs of any magnitude are accepted (saturated at df_clip / delta_max).
    """

    def __init__(self, params: RNNParams | None = None, learn: bool = True) -> None:
        self.params = RNNParams() if params is None else params
        self.learn = bool(learn)
        self._cfg = rnn_config(self.params)
        self._work = np.zeros(work_size(self.params))
        self.reset()

    def reset(self) -> None:
        self.state = RNNState.initial(self.params)

    def step(self, df: float, e: float, ed: float, k_hat: float = 0.0) -> tuple[float, float]:
        vals = {}
        for name, v in (("df", df), ("e", e), ("ed", ed), ("k_hat", k_hat)):
            vals[name] = as_float(name, v)
        s = self.state
        rnn_online_step(self._cfg, s.theta, s.vel, s.z, self._work, vals["df"], s.df_prev, vals["e"],
                        vals["ed"], vals["k_hat"], self.learn)
        s.df_prev = vals["df"]
        return float(self._work[-4]), float(self._work[-3])
