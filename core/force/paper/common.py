"""Shared Python side of the paper's three force laws (basic impedance, AIC, AVIC).

:class:`ForceControllerBase` validates the common parameters (dt, impedance, estimator,
network, fixed x_d, learning flag); :class:`KernelForceController` adds the kernel buffer and
fills the estimator and impedance fields of the common header (:mod:`core.force.law`).
"""
from __future__ import annotations

import math

from core._validate import as_float, check_positive
from core.errors import InvalidParameter
from core.force.law import KernelForceLaw
from core.force.params import EstimatorParams, ImpedanceParams, RNNParams

__all__ = ["ForceControllerBase", "KernelForceController", "KINDS", "IMPEDANCE_FIELDS"]

#: the paper's laws (the readable twin :class:`core.force.paper.twin.PaperLawTwin` runs these kinds)
KINDS = ("basic", "aic", "avic")
#: the fixed impedance (m, b, k) fields of the basic and AIC layouts
IMPEDANCE_FIELDS = (("m", 1), ("b", 1), ("k", 1))

class ForceControllerBase:
    kind = "base"

    def __init__(self, dt: float, impedance: ImpedanceParams | None, estimator: EstimatorParams | None,
                 rnn: RNNParams | None, x_d: float | None, learn: bool) -> None:
        self.dt = as_float("dt", dt)
        check_positive("dt", self.dt)
        self.impedance = ImpedanceParams() if impedance is None else impedance
        self.estimator = EstimatorParams() if estimator is None else estimator
        self.rnn = RNNParams() if (rnn is None and self.kind == "avic") else rnn
        for name, val, cls in (("impedance", self.impedance, ImpedanceParams),
                               ("estimator", self.estimator, EstimatorParams)):
            if not isinstance(val, cls):
                raise InvalidParameter(name, val, f"a {cls.__name__}")
        if self.rnn is not None and not isinstance(self.rnn, RNNParams):
            raise InvalidParameter("rnn", self.rnn, "an RNNParams")
        self.x_d_fixed = None if x_d is None else as_float("x_d", x_d)
        self.learn = bool(learn)


class KernelForceController(ForceControllerBase, KernelForceLaw):
    def __init__(self, dt, impedance=None, estimator=None, rnn=None, x_d=None, learn=True) -> None:
        super().__init__(dt, impedance, estimator, rnn, x_d, learn)
        self.reset(math.nan, math.nan)

    def _fill(self, v) -> None:
        ep = self.estimator
        v.gamma_b[0], v.gamma_k[0], v.gamma_t[0] = ep.gammas
        v.k_min[0], v.threshold[0] = ep.k_min, ep.contact_threshold
        v.b_hat[0], v.k_hat[0], v.theta_hat[0] = ep.b_e0, ep.k_e0, ep.theta0
        if hasattr(v, "m"):
            ip = self.impedance
            v.m[0], v.b[0], v.k[0] = ip.m, ip.b, ip.k
            v.K_d[0], v.B_d[0], v.M_d[0] = ip.k, ip.b, ip.m
