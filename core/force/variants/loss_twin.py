"""Readable (numpy + torch) twin of the AVIC loss readings (:mod:`core.force.variants.lookahead`,
:mod:`core.force.variants.rtrl`, :mod:`core.force.variants.refmodel`, :mod:`core.force.variants.dampmap`).

Imports torch (through :mod:`core.force.rnn_net`); the compiled laws do not.  The network's
weight gradient is torch autograd of the surrogate ``delta_K K_d + delta_B B_d`` (clip masks
included, floor excluded), as in :func:`core.force.rnn_net.rnn_twin_step`; the error signals
``(delta_K, delta_B)`` are each law's, written here in plain Python from the module docstrings.
Tested equal to the compiled laws to 1e-12 (torch's ELU uses expm1, the kernel exp - 1: <= 1 ulp).
"""
from __future__ import annotations

import math

import numpy as np
import torch

from core.errors import InvalidParameter, SimulationDiverged
from core.force.estimator import EstimatorState, adaptive_reference, estimator_update
from core.force.impedance import ImpedanceState, semi_implicit_step
from core.force.paper.common import ForceControllerBase
from core.force.paper.twin import ReadableSignals
from core.force.params import RNNParams
from core.force.rnn_init import RNNState
from core.force.rnn_kernels import floor_zeta, step_rates, theta_slices
from core.force.rnn_net import ImpedanceRNN, _floor
from core.force.variants.dampmap import DampingMapParams
from core.force.variants.lookahead import LookaheadParams
from core.force.variants.refmodel import RefModelParams

__all__ = ["LossLawTwin", "filter_sensitivities"]

_PARAMS = {"avic_lookahead": LookaheadParams, "avic_rtrl": None, "avic_refmodel": RefModelParams,
           "avic_dampmap": DampingMapParams}


def _sat(v: float, vmax: float) -> float:
    return min(max(v, -vmax), vmax)


def filter_sensitivities(s: tuple, e: float, ed: float, df: float, m: float, b: float, k: float,
                         dt: float) -> tuple:
    """d(e+, ed+)/d(K, B) of ``semi_implicit_step`` from d(e, ed)/d(K, B) = ``s`` (dF exogenous), by the chain rule."""
    ske, skv, sbe, sbv = s
    den = 1.0 + dt * b / m
    ed1 = (ed + dt / m * (df - k * e)) / den
    # ed1 = N / den with N = ed + dt/m (df - k e): dN/dK = skv - dt/m (e + k ske), dden/dK = 0
    skv1 = (skv - dt / m * (e + k * ske)) / den
    # dN/dB = sbv - dt/m k sbe, dden/dB = dt/m: d(N/den)/dB = (dN/dB - ed1 dt/m) / den
    sbv1 = (sbv - dt / m * k * sbe - ed1 * dt / m) / den
    return ske + dt * skv1, skv1, sbe + dt * sbv1, sbv1


class LossLawTwin(ReadableSignals, ForceControllerBase):
    """Readable version of an AVIC loss reading ``kind`` (a key of ``_PARAMS``); same protocol and signals."""

    def __init__(self, kind: str, dt: float, estimator=None, rnn: RNNParams | None = None, learn: bool = True,
                 law=None) -> None:
        if kind not in _PARAMS:
            raise InvalidParameter("kind", kind, "one of " + ", ".join(repr(k) for k in _PARAMS))
        self.kind = "avic"  # the base class's RNNParams default
        super().__init__(dt, None, estimator, rnn if rnn is not None else RNNParams(), None, learn)
        self.kind = kind
        cls = _PARAMS[kind]
        self.law = (cls() if law is None else law) if cls is not None else law
        if (cls is None and law is not None) or (cls is not None and not isinstance(self.law, cls)):
            raise InvalidParameter("law", law, f"a {cls.__name__}" if cls else "None")
        self.reset(math.nan, math.nan)

    def reset(self, x_m: float, xd_m: float) -> None:
        self.est = EstimatorState.initial(self.estimator)
        self.imp = ImpedanceState()
        self._first = True
        self._x0 = (float(x_m), float(xd_m))
        self.df_prev = 0.0
        st = RNNState.initial(self.rnn)
        self.net = ImpedanceRNN(self.rnn, st.theta)
        self.vel, self.z = st.vel, st.z
        self.K_d, self.B_d, self.M_d = self.rnn.K_d0, self.rnn.B_d0, self.rnn.M_d
        self.x_d, self.df = math.nan, 0.0
        self.s = (0.0, 0.0, 0.0, 0.0)  # avic_rtrl: d(e, ed)/dK_d, d(e, ed)/dB_d
        self.f_m, self.f_md = 0.0, 0.0  # avic_refmodel

    def _learn(self, kd_t, bd_t, d_k: float, d_b: float) -> None:
        p = self.rnn
        (_sat(d_k, p.delta_max) * kd_t + _sat(d_b, p.delta_max) * bd_t).backward()
        g = self.net.flat_grad()
        th = self.net.theta()
        sl = theta_slices(p.n_in, p.n1, p.n2)
        start = 0 if p.learn_rbf else sl["W"].start
        eta, mom = step_rates(p, self.dt)
        self.vel[start:] = mom * self.vel[start:] - eta * g[start:]
        th[start:] = th[start:] + self.vel[start:]
        for key, lo, hi in (("c", -p.df_clip, p.df_clip), ("b", p.width_min, np.inf), ("W", -p.w_max, p.w_max),
                            ("U", -p.u_max, p.u_max), ("B", -p.w_max, p.w_max), ("w1", -p.wo_max, p.wo_max),
                            ("w2", -p.wo_max, p.wo_max)):
            th[sl[key]] = np.clip(th[sl[key]], lo, hi)
        self.net.load_theta(th)

    def step(self, f_meas: float, x_m: float, xd_m: float, f_d: float) -> float:
        if not all(math.isfinite(v) for v in (f_meas, x_m, xd_m, f_d)):
            raise SimulationDiverged(f"{self.kind} readable twin: non-finite input")
        p, dt = self.rnn, self.dt
        estimator_update(self.est, self.estimator, dt, f_meas, x_m, xd_m)
        contact = f_meas > self.estimator.contact_threshold
        self.x_d = adaptive_reference(self.est, f_d)
        df = f_meas - f_d
        if self._first:
            xm0, xdm0 = self._x0 if math.isfinite(self._x0[0]) else (x_m, xd_m)
            self.imp = ImpedanceState(self.x_d - xm0, -xdm0)
            self._first = False
        e, ed, k_hat = self.imp.e, self.imp.ed, self.est.k_hat
        # network forward (61)-(62) and the damping floor, z of the previous step as a constant
        x = np.array([_sat(df, p.df_clip), _sat(df - self.df_prev, p.df_clip)])[: p.n_in]
        self.net.zero_grad()
        kd_t, bd_t, y, _, _ = self.net(torch.tensor(x), torch.tensor(self.z))
        kd = float(kd_t.detach())
        bd = _floor(p, kd, float(bd_t.detach()), k_hat, floor_zeta(p, self.estimator.k_e0))
        o = torch.where(y > 0, y, p.elu_alpha * torch.expm1(torch.clamp(y, max=0.0))).detach().numpy()
        learn = self.learn and contact
        if self.kind == "avic_lookahead":
            eps = df + self.law.tau * (df - self.df_prev) / dt  # the look-ahead error
            if learn:
                self._learn(kd_t, bd_t, eps * e, eps * ed)
        elif self.kind == "avic_rtrl":
            self.s = filter_sensitivities(self.s, e, ed, df, p.M_d, bd, kd, dt)
            g = (p.M_d + dt * bd) / dt ** 2
            if learn:
                self._learn(kd_t, bd_t, -df * self.s[0] * g, -df * self.s[2] * g)
        elif self.kind == "avic_refmodel":
            if not contact:
                self.f_m, self.f_md = f_meas, 0.0
            if learn:
                self._learn(kd_t, bd_t, (f_meas - self.f_m) * e, (f_meas - self.f_m) * ed)
            if contact:  # f_m'' + 2 zeta w f_m' + w^2 f_m = w^2 f_d, semi-implicit Euler
                w, z = self.law.omega_m, self.law.zeta_m
                fmd = (self.f_md + dt * (w * w * f_d - w * w * self.f_m)) / (1.0 + dt * 2.0 * z * w)
                self.f_m, self.f_md = self.f_m + dt * fmd, fmd
        else:  # avic_dampmap
            if learn:
                self._learn(kd_t, bd_t, df * e, 0.0)
            b0 = p.B_d0 if self.law.B_0 is None else self.law.B_0
            bmap = b0 * (1.0 + self.law.rise * (1.0 - math.exp(-abs(df) / self.law.F_s)))
            bd = _floor(p, kd, min(max(bmap, p.B_min), p.B_max), k_hat, floor_zeta(p, self.estimator.k_e0))
        self.z[:] = o
        self.K_d, self.B_d = kd, bd
        self.imp.e, self.imp.ed = semi_implicit_step(e, ed, df, self.M_d, bd, kd, dt)
        self.df = self.df_prev = df
        self.in_contact = contact
        return self.x_d - self.imp.e

