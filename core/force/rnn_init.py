"""Initial weights of the impedance network: least-squares output weights, recurrent fixed point.

So that AVIC starts with the impedance (K_d0, B_d0) at every force error in the
basis' range (and exactly at dF = 0), :func:`init_theta` fits the output weights
to the *stationary* hidden outputs.  No torch here (the definition is
:mod:`core.force.rnn_net`).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from core.errors import InvalidParameter
from core.force.params import RNNParams
from core.force.rnn_kernels import theta_slices

__all__ = ["init_theta", "initial_state_z", "RNNState", "gauss_hidden_numpy"]


def gauss_hidden_numpy(x: np.ndarray, c: np.ndarray, bw: np.ndarray) -> np.ndarray:
    """First layer (61), Gaussian of centre c_i: x (..., n_in), c (n1, n_in), b (n1,) -> h (..., n1)."""
    return np.exp(-np.sum((x[..., None, :] - c) ** 2, axis=-1) / (2.0 * bw * bw))


def _forward_numpy(p: RNNParams, theta: np.ndarray, x: np.ndarray, z: np.ndarray, hidden=None) -> np.ndarray:
    """Hidden outputs o for a batch: x (..., >= n_in), z (..., n2) -> o (..., n2); ``hidden``: the first layer."""
    sl = theta_slices(p.n_in, p.n1, p.n2)
    c = theta[sl["c"]].reshape(p.n1, p.n_in)
    bw = theta[sl["b"]]
    x = np.asarray(x, dtype=np.float64)
    h = (gauss_hidden_numpy if hidden is None else hidden)(x[..., :p.n_in], c, bw)
    y = h @ theta[sl["W"]].reshape(p.n2, p.n1).T + theta[sl["U"]] * z + theta[sl["B"]]
    return np.where(y > 0, y, p.elu_alpha * np.expm1(np.minimum(y, 0.0)))


def _fixed_point(p: RNNParams, theta: np.ndarray, x: np.ndarray, iters: int = 2000, hidden=None) -> np.ndarray:
    """Stationary hidden output o* = ELU(W h(x) + U o* + B) (a contraction since |U| < 1, alpha <= 1)."""
    x = np.asarray(x, dtype=np.float64)
    o = np.zeros(x.shape[:-1] + (p.n2,))
    for _ in range(iters):
        o_new = _forward_numpy(p, theta, x, o, hidden)
        if np.max(np.abs(o_new - o)) <= 1e-15:
            break
        o = o_new
    return o


def init_theta(p: RNNParams, hidden=None) -> np.ndarray:
    """Deterministic initial weights (seed ``p.seed``); ``hidden``: the first layer (default Gaussian (61)).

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
    omat = _fixed_point(p, th, np.stack([xs, np.zeros_like(xs)], axis=1), hidden=hidden)
    o0 = _fixed_point(p, th, np.zeros(2), hidden=hidden)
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


def initial_state_z(p: RNNParams, theta: np.ndarray, hidden=None) -> np.ndarray:
    """Recurrent state z at the stationary point for dF = 0 (used as the initial z)."""
    return _fixed_point(p, theta, np.zeros(2), hidden=hidden)



@dataclass
class RNNState:
    """Mutable network state: weights theta, momentum buffer vel, recurrent state z, last dF."""

    theta: np.ndarray
    vel: np.ndarray
    z: np.ndarray
    df_prev: float = 0.0

    @classmethod
    def initial(cls, p: RNNParams) -> RNNState:
        th, z = _initial(p)
        return cls(th.copy(), np.zeros(p.n_theta), z.copy(), 0.0)

    def copy(self) -> RNNState:
        return RNNState(self.theta.copy(), self.vel.copy(), self.z.copy(), self.df_prev)


def _initial_uncached(p: RNNParams) -> tuple[np.ndarray, np.ndarray]:
    th = init_theta(p)
    return th, initial_state_z(p, th)


_INITIAL: dict = {}  # content key of p -> (theta, z); bounded (first-in first-out)


def _frozen(v):
    """``v`` as an exact hashable key (floats by their bits: -0.0 and 0.0 differ; arrays by dtype, shape, bytes)."""
    if isinstance(v, np.ndarray):
        return ("a", v.dtype.str, v.shape, v.tobytes())
    if isinstance(v, (float, np.floating)):
        return ("f", float(v).hex())
    if isinstance(v, (tuple, list)):
        return ("t", tuple(_frozen(x) for x in v))
    hash(v)  # TypeError: not cacheable
    return v


def _key(p: RNNParams):
    return (type(p),) + tuple((f.name, _frozen(getattr(p, f.name))) for f in dataclasses.fields(p))


def _initial(p: RNNParams) -> tuple[np.ndarray, np.ndarray]:
    """(theta, z) of :meth:`RNNState.initial`: a deterministic function of the content of ``p``, computed once
    per content in a process (every AVIC controller built or reset with the same parameters and seed asks
    for it; a seed ensemble builds eight per seed); the caller copies the arrays."""
    try:
        key = _key(p)
    except TypeError:  # a field that is not hashable: no cache
        return _initial_uncached(p)
    hit = _INITIAL.get(key)
    if hit is None:
        if len(_INITIAL) >= 64:
            _INITIAL.pop(next(iter(_INITIAL)))
        hit = _INITIAL[key] = _initial_uncached(p)
    return hit
