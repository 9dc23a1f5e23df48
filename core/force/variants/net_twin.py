"""Readable (numpy + torch) twin of the AVIC network variants of :mod:`core.force.variants.net`.

The network is the torch definition :class:`core.force.rnn_net.ImpedanceRNN` with the variant's
first layer (:class:`VariantRNN`); the gradient is torch autograd; the rest is the readable
estimator (57), reference (47) and impedance step (40), composed as in
:class:`core.force.paper.twin.PaperLawTwin`.  Imports torch.
"""
from __future__ import annotations

import math

import numpy as np
import torch

from core.errors import SimulationDiverged
from core.force.estimator import EstimatorState, adaptive_reference, estimator_update
from core.force.impedance import ImpedanceState, semi_implicit_step
from core.force.paper.twin import ReadableSignals
from core.force.params import EstimatorParams, RNNParams
from core.force.rnn_kernels import floor_zeta
from core.force.rnn_net import ImpedanceRNN, _floor, twin_update
from core.force.variants.net import AVICNetController, AVICNetParams

__all__ = ["VariantRNN", "NetVariantTwin"]


class VariantRNN(ImpedanceRNN):
    """:class:`ImpedanceRNN` with the first layer (61) of ``activation`` (see :mod:`core.force.variants.net_pieces`)."""

    def __init__(self, params: RNNParams, theta: np.ndarray, activation: str) -> None:
        super().__init__(params, theta)
        self.activation = activation

    def hidden(self, x: torch.Tensor) -> torch.Tensor:
        b2 = self.p_b * self.p_b
        if self.activation == "gauss_centre":
            return super().hidden(x)
        if self.activation == "gauss_amplitude":
            return self.p_c[:, 0] * torch.exp(-torch.sum(x * x) / (2.0 * b2))
        s = torch.sum((x[None, :] - self.p_c) ** 2, dim=1)
        if self.activation == "cauchy":
            return 1.0 / (1.0 + s / b2)
        return -torch.expm1(-s / (2.0 * b2))  # rising


def _clip(v: float, lim: float) -> float:
    return min(max(v, -lim), lim)


class NetVariantTwin(ReadableSignals):
    """Readable version of :class:`core.force.variants.net.AVICNetController`; same protocol and signals."""

    def __init__(self, dt: float, estimator: EstimatorParams | None = None, rnn: RNNParams | None = None,
                 net: AVICNetParams | None = None, learn: bool = True) -> None:
        self._law = AVICNetController(dt, estimator=estimator, rnn=rnn, net=net, learn=learn)  # validation only
        self.dt, self.estimator, self.rnn, self.net = self._law.dt, self._law.estimator, self._law.rnn, self._law.net
        self.kind, self.learn = self._law.kind, self._law.learn
        self.reset(math.nan, math.nan)

    def reset(self, x_m: float, xd_m: float) -> None:
        p = self.rnn
        self.est = EstimatorState.initial(self.estimator)
        self.imp = ImpedanceState()
        self._first = True
        self._x0 = (float(x_m), float(xd_m))
        self.df_prev = 0.0
        st = self._law.initial_state()
        self.model = VariantRNN(p, st.theta, self.net.activation)
        self.vel, self.z = st.vel, st.z
        self.K_d, self.B_d, self.M_d = p.K_d0, p.B_d0, p.M_d
        self.x_d, self.df, self.in_contact = math.nan, 0.0, False
        self.decay = math.exp(-self.dt / self._law.k_decay_time)

    def _input(self, df: float) -> np.ndarray:
        p, kind = self.rnn, self.net.net_input
        c = p.df_clip
        if kind == "dF":
            return np.array([_clip(df, c)])
        if kind == "dF_dFdot":
            return np.array([_clip(df, c), _clip(df - self.df_prev, c)])
        if kind == "e_edot":
            return np.array([_clip(p.K_d0 * self.imp.e, c), _clip(p.B_d0 * self.imp.ed, c)])
        s = self.net.input_scale  # Kd_Bd: relative changes of the current impedance
        return np.array([_clip(s / p.K_d0 * (self.K_d - p.K_d0), c), _clip(s / p.B_d0 * (self.B_d - p.B_d0), c)])

    def step(self, f_meas: float, x_m: float, xd_m: float, f_d: float) -> float:
        if not all(math.isfinite(v) for v in (f_meas, x_m, xd_m, f_d)):
            raise SimulationDiverged(f"{self.kind} readable twin: non-finite input")
        p, out = self.rnn, self.net.outputs
        estimator_update(self.est, self.estimator, self.dt, f_meas, x_m, xd_m)
        contact = f_meas > self.estimator.contact_threshold
        self.x_d = adaptive_reference(self.est, f_d)
        df = f_meas - f_d
        if self._first:
            xm0, xdm0 = self._x0 if math.isfinite(self._x0[0]) else (x_m, xd_m)
            self.imp = ImpedanceState(self.x_d - xm0, -xdm0)
            self._first = False
        x = self._input(df)
        self.model.zero_grad()
        _, _, y, k_raw, b_raw = self.model(torch.tensor(x), torch.tensor(self.z))
        base_k, base_b = (p.K_d0, p.B_d0) if out == "increments" else (0.0, 0.0)
        kd_t = torch.clamp(base_k + k_raw, p.K_min, p.K_max)
        bd_t = torch.clamp(base_b + b_raw, p.B_min, p.B_max)
        if out == "damping_only":  # K_d decays toward 0 in contact (route (46)), not the network's output
            kd = max(p.K_min, self.K_d * self.decay) if contact else self.K_d
        else:
            kd = float(kd_t.detach())
        bd = _floor(p, kd, float(bd_t.detach()), self.est.k_hat, floor_zeta(p, self.estimator.k_e0))
        o = torch.where(y > 0, y, p.elu_alpha * torch.expm1(torch.clamp(y, max=0.0))).detach().numpy()
        if self.learn and contact:
            d_k = 0.0 if out == "damping_only" else min(max(df * self.imp.e, -p.delta_max), p.delta_max)
            d_b = min(max(df * self.imp.ed, -p.delta_max), p.delta_max)
            (d_k * kd_t + d_b * bd_t).backward()
            twin_update(self.model, self.vel, self.dt)
        self.z = o.copy()
        self.K_d, self.B_d = kd, bd
        self.imp.e, self.imp.ed = semi_implicit_step(self.imp.e, self.imp.ed, df, self.M_d, bd, kd, self.dt)
        self.df = self.df_prev = df
        self.in_contact = contact
        return self.x_d - self.imp.e

    @property
    def theta(self) -> np.ndarray:
        return self.model.theta()

