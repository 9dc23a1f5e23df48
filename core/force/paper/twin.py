"""Readable (numpy + torch) twin of the paper's kernel force laws (:mod:`core.force.paper`: basic, AIC, AVIC).

It imports torch (through :mod:`core.force.rnn_net`); the kernel-backed laws do not.
"""
from __future__ import annotations

import math

from core.errors import InvalidParameter, SimulationDiverged
from core.force.estimator import EstimatorState, adaptive_reference, estimator_update
from core.force.impedance import ImpedanceState, semi_implicit_step
from core.force.paper.common import KINDS, ForceControllerBase
from core.force.params import EstimatorParams, ImpedanceParams, RNNParams
from core.force.rnn_init import RNNState
from core.force.rnn_kernels import floor_zeta
from core.force.rnn_net import ImpedanceRNN, rnn_twin_step

__all__ = ["PaperLawTwin"]


class ReadableSignals:
    """The :attr:`signals` of the readable (numpy/torch) force laws, read from their plain state
    (``x_d``, ``imp``, ``K_d``, ``B_d``, ``M_d``, ``est``, ``df``, ``in_contact``)."""

    @property
    def signals(self) -> dict[str, float]:
        return {"x_d": self.x_d, "e": self.imp.e, "ed": self.imp.ed, "K_d": self.K_d, "B_d": self.B_d,
                "M_d": self.M_d, "k_e_hat": self.est.k_hat, "x_e_hat": self.est.x_e_hat,
                "b_e_hat": self.est.b_hat, "e_f": self.est.e_f, "df": self.df,
                "in_contact": float(getattr(self, "in_contact", 0.0))}


class PaperLawTwin(ReadableSignals, ForceControllerBase):
    """Readable (numpy + torch) version of the kernel controllers; same protocol and signals.

    Composes :func:`core.force.estimator.estimator_update`, (47), the torch network with
    :func:`core.force.rnn.rnn_twin_step` and :func:`core.force.impedance.semi_implicit_step`.
    About 100x slower than the kernel; used by the tests as the oracle.
    """

    def __init__(self, kind: str, dt: float, impedance: ImpedanceParams | None = None,
                 estimator: EstimatorParams | None = None, rnn: RNNParams | None = None,
                 x_d: float | None = None, learn: bool = True) -> None:
        if kind not in KINDS:
            raise InvalidParameter("kind", kind, "one of " + ", ".join(repr(k) for k in KINDS))
        self.kind = kind
        super().__init__(dt, impedance, estimator, rnn, x_d, learn)
        self.reset(math.nan, math.nan)

    def reset(self, x_m: float, xd_m: float) -> None:
        self.est = EstimatorState.initial(self.estimator)
        self.imp = ImpedanceState()
        self._first = True
        self._x0 = (float(x_m), float(xd_m))
        self.df_prev = 0.0
        if self.kind == "avic":
            st = RNNState.initial(self.rnn)
            self.net = ImpedanceRNN(self.rnn, st.theta)
            self.vel, self.z = st.vel, st.z
            self.K_d, self.B_d, self.M_d = self.rnn.K_d0, self.rnn.B_d0, self.rnn.M_d
        else:
            self.K_d, self.B_d, self.M_d = self.impedance.k, self.impedance.b, self.impedance.m
        self.x_d, self.df = math.nan, 0.0

    def step(self, f_meas: float, x_m: float, xd_m: float, f_d: float) -> float:
        if not all(math.isfinite(v) for v in (f_meas, x_m, xd_m, f_d)):
            raise SimulationDiverged(f"{self.kind} readable twin: non-finite input")
        if self.kind != "basic":
            estimator_update(self.est, self.estimator, self.dt, f_meas, x_m, xd_m)
        contact = f_meas > self.estimator.contact_threshold
        self.x_d = self.x_d_fixed if self.x_d_fixed is not None else adaptive_reference(self.est, f_d)
        df = f_meas - f_d
        if self._first:
            xm0, xdm0 = self._x0 if math.isfinite(self._x0[0]) else (x_m, xd_m)
            self.imp = ImpedanceState(self.x_d - xm0, -xdm0)
            self._first = False
        if self.kind == "avic":
            self.K_d, self.B_d = rnn_twin_step(self.net, self.vel, self.z, df, self.df_prev, self.imp.e,
                                                    self.imp.ed, self.est.k_hat, self.learn and contact,
                                                    zeta=floor_zeta(self.rnn, self.estimator.k_e0), dt=self.dt)
        self.imp.e, self.imp.ed = semi_implicit_step(self.imp.e, self.imp.ed, df, self.M_d, self.B_d, self.K_d,
                                                     self.dt)
        self.df = df
        self.df_prev = df
        self.in_contact = contact
        return self.x_d - self.imp.e

