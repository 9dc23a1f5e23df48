"""torch definition of the recurrent impedance network (61)-(62) and its readable online step.

The ONLY module of ``core`` that imports torch: the compiled hot path
(:mod:`core.force.rnn_kernels`) is tested equal to it, and the kernel-backed
controllers never import it (start-up time).
"""
from __future__ import annotations

import math

import numpy as np
import torch

from core.errors import InvalidParameter
from core.force.params import RNNParams
from core.force.rnn_init import init_theta
from core.force.rnn_kernels import step_rates, theta_slices

__all__ = ["ImpedanceRNN", "rnn_twin_step", "twin_update"]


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

    def hidden(self, x: torch.Tensor) -> torch.Tensor:
        """First hidden layer (61): Gaussian units of centre c_i, width b_i."""
        s = torch.sum((x[None, :] - self.p_c) ** 2, dim=1)
        return torch.exp(-s / (2.0 * (self.p_b * self.p_b)))

    def forward(self, x: torch.Tensor, z_prev: torch.Tensor):
        p = self.params
        x = x.reshape(-1)[: p.n_in]
        h = self.hidden(x)
        y = self.p_W @ h + self.p_U * z_prev.detach() + self.p_B
        o = torch.where(y > 0, y, p.elu_alpha * torch.expm1(torch.clamp(y, max=0.0)))
        k_raw = p.K_d0 * torch.dot(self.p_w1, o)
        b_raw = p.B_d0 * torch.dot(self.p_w2, o)
        return (torch.clamp(k_raw, p.K_min, p.K_max), torch.clamp(b_raw, p.B_min, p.B_max), y, k_raw, b_raw)


def _floor(p: RNNParams, kd: float, bd: float, k_hat: float, zeta: float) -> float:
    if p.damping_floor == "none":
        return bd
    kk = kd + k_hat if p.damping_floor == "closed_loop" else kd
    fl = 2.0 * zeta * math.sqrt(p.M_d * max(kk, 0.0))
    return min(p.B_max, max(bd, fl))


def rnn_twin_step(net: ImpedanceRNN, vel: np.ndarray, z: np.ndarray, df: float, df_prev: float,
                       e: float, ed: float, k_hat: float, learn: bool = True,
                       zeta: float | None = None, dt: float | None = None) -> tuple[float, float]:
    """Readable (torch + numpy) version of :func:`rnn_online_step`; updates net, vel, z in place.

    ``zeta``: the floor's ratio (:func:`core.force.rnn_kernels.floor_zeta`; default ``zeta_min``);
    ``dt``: the control step (needed for per-second rates, :func:`core.force.rnn_kernels.step_rates`).
    """
    p = net.params
    x = np.array([min(max(df, -p.df_clip), p.df_clip), min(max(df - df_prev, -p.df_clip), p.df_clip)])
    net.zero_grad()
    kd_t, bd_t, y, _, _ = net(torch.tensor(x[: p.n_in]), torch.tensor(z))
    kd = float(kd_t.detach())
    bd = _floor(p, kd, float(bd_t.detach()), k_hat, p.zeta_min if zeta is None else zeta)
    o = torch.where(y > 0, y, p.elu_alpha * torch.expm1(torch.clamp(y, max=0.0))).detach().numpy()
    if learn:
        d_k = min(max(df * e, -p.delta_max), p.delta_max)
        d_b = min(max(df * ed, -p.delta_max), p.delta_max)
        (d_k * kd_t + d_b * bd_t).backward()
        twin_update(net, vel, dt)
    z[:] = o
    return kd, bd


def twin_update(net: ImpedanceRNN, vel: np.ndarray, dt: float | None) -> None:
    """The momentum step and box projections of :func:`core.force.rnn_kernels.rnn_update` on ``net``'s
    accumulated gradient (readable version); updates net and vel in place."""
    p = net.params
    g = net.flat_grad()
    th = net.theta()
    sl = theta_slices(p.n_in, p.n1, p.n2)
    start = 0 if p.learn_rbf else sl["W"].start
    eta, mom = step_rates(p, dt)
    vel[start:] = mom * vel[start:] - eta * g[start:]
    th[start:] = th[start:] + vel[start:]
    th[sl["c"]] = np.clip(th[sl["c"]], -p.df_clip, p.df_clip)
    th[sl["b"]] = np.maximum(th[sl["b"]], p.width_min)
    th[sl["W"]] = np.clip(th[sl["W"]], -p.w_max, p.w_max)
    th[sl["U"]] = np.clip(th[sl["U"]], -p.u_max, p.u_max)
    th[sl["B"]] = np.clip(th[sl["B"]], -p.w_max, p.w_max)
    th[sl["w1"]] = np.clip(th[sl["w1"]], -p.wo_max, p.wo_max)
    th[sl["w2"]] = np.clip(th[sl["w2"]], -p.wo_max, p.wo_max)
    net.load_theta(th)
