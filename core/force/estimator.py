"""Adaptive environment estimator (47)-(57) and a Kalman/RLS estimator for comparison.

Regressor (49): ``e_f = f_hat - f_e = A B`` with ``A = [xd_m, x_m, -1]`` and
``B = [b_hat - b_e, k_hat - k_e, k_hat x_hat - k_e x_e]``; the estimate (48) is
``f_hat = b_hat xd_m + k_hat x_m - theta_hat`` with ``theta_hat := k_hat x_hat_e``.

Update law (55)-(57), ``Bdot = -Gamma A^T e_f`` with ``Gamma = P^-1`` (literal,
``gain_convention="inverse"``: gamma_i = 1/lambda_i) or ``Gamma = diag(lambda)``
(``"direct"``), integrated with forward Euler at the control step (the integral
form (57) evaluated by the rectangle rule)::

    b_hat     -= dt gamma_b xd_m e_f
    k_hat      = max(k_min, k_hat - dt gamma_k x_m e_f)
    theta_hat += dt gamma_th e_f

The update runs only in contact (measured force > ``contact_threshold``): outside
contact (38) is not linear in the regressor and e_f carries no information.
Adaptive reference (47): ``x_d = x_hat_e + f_d / k_hat = (theta_hat + f_d) / k_hat``.

Discrete Lyapunov property: with V = B^T P B (54) and fixed true parameters one step
changes V by ``-dt e_f^2 (2 - dt A Gamma A^T)``, i.e. V is non-increasing whenever
``dt A Gamma A^T <= 2`` (always true at dt = 0.2 ms); the k_min clamp is a
projection onto an axis-aligned half-space containing the true B = 0 and therefore
never increases V either.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core._validate import as_float, check_positive
from core.errors import InvalidParameter
from core.force.params import EstimatorParams, KalmanEstimatorParams

__all__ = [
    "EstimatorState",
    "AdaptiveEnvironmentEstimator",
    "estimator_update",
    "adaptive_reference",
    "lyapunov_V",
    "KalmanEnvironmentEstimator",
]


@dataclass
class EstimatorState:
    """Estimates of (57): b_hat [N s/m], k_hat [N/m], theta_hat = k_hat x_hat_e [N]; last e_f [N]."""

    b_hat: float
    k_hat: float
    theta_hat: float
    e_f: float = 0.0
    in_contact: bool = False

    @classmethod
    def initial(cls, params: EstimatorParams) -> EstimatorState:
        return cls(params.b_e0, params.k_e0, params.theta0)

    @property
    def x_e_hat(self) -> float:
        return self.theta_hat / self.k_hat

    def copy(self) -> EstimatorState:
        return EstimatorState(self.b_hat, self.k_hat, self.theta_hat, self.e_f, self.in_contact)


def estimator_update(state: EstimatorState, params: EstimatorParams, dt: float,
                     f_meas: float, x_m: float, xd_m: float) -> EstimatorState:
    """One step of the adaptive law (55)-(57), in place; returns ``state``.

    ``state.e_f`` receives the estimation error (49) computed *before* the update
    (0 when out of contact).
    """
    g = params.gammas
    if f_meas > params.contact_threshold:
        e_f = state.b_hat * xd_m + state.k_hat * x_m - state.theta_hat - f_meas  # (48)-(49)
        state.b_hat = state.b_hat - dt * g[0] * xd_m * e_f
        state.k_hat = max(params.k_min, state.k_hat - dt * g[1] * x_m * e_f)
        state.theta_hat = state.theta_hat + dt * g[2] * e_f
        state.e_f = e_f
        state.in_contact = True
    else:
        state.e_f = 0.0
        state.in_contact = False
    return state


def adaptive_reference(state: EstimatorState, f_d: float) -> float:
    """Adaptive reference trajectory (47): ``x_d = x_hat_e + f_d / k_hat``."""
    return (state.theta_hat + f_d) / state.k_hat


def lyapunov_V(state: EstimatorState, params: EstimatorParams, b_e: float, k_e: float, x_e: float) -> float:
    """Lyapunov function (54) ``V = B^T P B``, P = diag(lambda) (inverse convention) or its inverse.

    P is the matrix for which the implemented law is ``Bdot = -P^-1 A^T e_f``, i.e.
    ``P = diag(1/gamma)``; for the literal convention this is ``diag(lambda)``.
    """
    bvec = np.array([state.b_hat - b_e, state.k_hat - k_e, state.theta_hat - k_e * x_e])
    p = 1.0 / params.gammas
    return float(bvec @ (p * bvec))


class AdaptiveEnvironmentEstimator:
    """Convenience object around :func:`estimator_update` (readable reference, not the hot path)."""

    def __init__(self, params: EstimatorParams, dt: float) -> None:
        if not isinstance(params, EstimatorParams):
            raise InvalidParameter("params", params, "an EstimatorParams")
        self.params = params
        self.dt = as_float("dt", dt)
        check_positive("dt", self.dt)
        self.state = EstimatorState.initial(params)

    def reset(self) -> None:
        self.state = EstimatorState.initial(self.params)

    def update(self, f_meas: float, x_m: float, xd_m: float) -> float:
        estimator_update(self.state, self.params, self.dt, f_meas, x_m, xd_m)
        return self.state.e_f

    def reference(self, f_d: float) -> float:
        return adaptive_reference(self.state, f_d)

    @property
    def k_e_hat(self) -> float:
        return self.state.k_hat

    @property
    def x_e_hat(self) -> float:
        return self.state.x_e_hat

    @property
    def b_e_hat(self) -> float:
        return self.state.b_hat


class KalmanEnvironmentEstimator:
    """Recursive least squares / Kalman filter on the regressor of (49) (filterpy).

    State ``theta = [b_e, k_e, k_e x_e]`` modelled as a random walk (F = I,
    Q = diag(q_std^2)); measurement ``f_e = H theta + v`` with ``H = [xd_m, x_m, -1]``
    (because ``f = b_e xd + k_e x - k_e x_e``) and ``R = r_std^2``.  Updates only in
    contact (same threshold as the adaptive estimator); ``k_hat`` reported and used
    in the reference is floored at ``k_min``.
    """

    def __init__(self, params: KalmanEstimatorParams | None = None,
                 init: EstimatorParams | None = None) -> None:
        self.params = KalmanEstimatorParams() if params is None else params
        self.init = EstimatorParams() if init is None else init
        if not isinstance(self.params, KalmanEstimatorParams):
            raise InvalidParameter("params", params, "a KalmanEstimatorParams")
        if not isinstance(self.init, EstimatorParams):
            raise InvalidParameter("init", init, "an EstimatorParams")
        self.reset()

    def reset(self) -> None:
        from filterpy.kalman import KalmanFilter  # imported on first use: it imports scipy.stats (~1-5 s)

        kf = KalmanFilter(dim_x=3, dim_z=1)
        kf.x = np.array([[self.init.b_e0], [self.init.k_e0], [self.init.theta0]])
        kf.F = np.eye(3)
        kf.P = np.diag(np.asarray(self.params.p0_std) ** 2)
        kf.Q = np.diag(np.asarray(self.params.q_std) ** 2)
        kf.R = np.array([[self.params.r_std ** 2]])
        kf.H = np.array([[0.0, 0.0, -1.0]])
        self.kf = kf
        self.e_f = 0.0

    def update(self, f_meas: float, x_m: float, xd_m: float) -> float:
        """Predict + (in contact) update with ``H = [xd_m, x_m, -1]``; returns the prior e_f."""
        self.kf.predict()
        if f_meas > self.init.contact_threshold:
            h = np.array([[xd_m, x_m, -1.0]])
            self.e_f = float((h @ self.kf.x)[0, 0]) - f_meas
            self.kf.update(np.array([[f_meas]]), H=h)
        else:
            self.e_f = 0.0
        return self.e_f

    @property
    def b_e_hat(self) -> float:
        return float(self.kf.x[0, 0])

    @property
    def k_e_hat(self) -> float:
        return max(self.init.k_min, float(self.kf.x[1, 0]))

    @property
    def x_e_hat(self) -> float:
        return float(self.kf.x[2, 0]) / self.k_e_hat

    def reference(self, f_d: float) -> float:
        """Adaptive reference (47) from the KF estimates."""
        return self.x_e_hat + f_d / self.k_e_hat
