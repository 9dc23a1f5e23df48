"""Recurrent variable-impedance network (60)-(62): torch definition + numba hot path.

Structure (docs/EQUATIONS.md section 8; the paper's Table 1 is lost):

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

Split by idea: :mod:`core.force.rnn_net` (the torch definition, the only module
importing torch; it is the gradient oracle), :mod:`core.force.rnn_kernels` (the
numba hot path, tested equal to it to 1e-12; the weight/config/scratch layouts)
and :mod:`core.force.rnn_init` (least-squares initialisation).  This module
re-exports them (the torch names lazily) and holds the stand-alone learner.
"""
from __future__ import annotations

import numpy as np

from core._validate import as_float
from core.force.params import RNNParams
from core.force.rnn_init import RNNState, init_theta, initial_state_z
from core.force.rnn_kernels import (
    OUT_BD,
    OUT_KD,
    R_SIZE,
    RNN_WORK,
    rnn_config,
    rnn_forward,
    rnn_grad,
    rnn_online_step,
    rnn_update,
    theta_slices,
    work_size,
)

__all__ = [  # plus the lazily imported torch names ImpedanceRNN, rnn_twin_step
    "RNNState",
    "ImpedanceRNNLearner",
    "init_theta",
    "initial_state_z",
    "theta_slices",
    "rnn_config",
    "rnn_forward",
    "rnn_grad",
    "rnn_update",
    "rnn_online_step",
    "work_size",
    "R_SIZE",
]

_TORCH_NAMES = ("ImpedanceRNN", "rnn_twin_step")


def __getattr__(name: str):
    if name in _TORCH_NAMES:  # imported on first use only: torch is slow to import
        from core.force import rnn_net
        return getattr(rnn_net, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class ImpedanceRNNLearner:
    """Stand-alone online network (kernel-backed): ``step(df, e, ed, k_hat) -> (K_d, B_d)``.

    Non-finite arguments raise :class:`InvalidParameter` (a caller error); inside the
    controllers a non-finite force raises :class:`core.errors.SimulationDiverged`.
    Finite inputs of any magnitude are accepted (saturated at df_clip / delta_max).
    ``dt``: the step between calls, required when ``params.rate_basis == "per_second"``.
    """

    def __init__(self, params: RNNParams | None = None, learn: bool = True, k_hat0: float = 0.0,
                 dt: float | None = None) -> None:
        self.params = RNNParams() if params is None else params
        self.learn = bool(learn)
        self._cfg = rnn_config(self.params, k_hat0=as_float("k_hat0", k_hat0), dt=dt)
        self._work = np.zeros(work_size(self.params))
        self._out = RNN_WORK.bind(n1=self.params.n1, n2=self.params.n2, nth=self.params.n_theta).slice("out")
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
        out = self._work[self._out]
        return float(out[OUT_KD]), float(out[OUT_BD])
