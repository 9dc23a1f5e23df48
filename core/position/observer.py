"""Nonlinear disturbance observer (NDOB), eqs (5)-(11), in the paper's sign convention.

Plant: ``M(q) qdd + C(q, qd) qd + G(q) + xi = tau`` (xi lumps friction, ``J^T f_e``,
external torques and model error).  Observer (5)/(6) with ``Y := gamma_tilde^{-1}``::

    dz/dt  = -l z + l (tau - C qd - G - F_hat + p),   l = Y M^{-1},   p = Y qd
    xi_hat = z - p

so that the error ``xi_tilde = xi - xi_hat`` obeys (9) ``dxi_tilde/dt = dxi/dt - Y M^{-1} xi_tilde``
and ``V_do = xi_tilde^T gamma_tilde^T M gamma_tilde xi_tilde`` (10) satisfies (11).
This is Chen et al. 2000 with ``xi = -tau_d``.  Initialisation ``z(0) = Y qd(0)`` gives
``xi_hat(0) = 0``.

Discretisation (one controller step ``[t_{k-1}, t_k]``, torque ``tau_{k-1}`` held):
with ``u = tau - nle - F_hat + Y qd`` the z-dynamics are ``dz/dt = Y M^{-1} (u - z)``,
linear in ``z``.  We use backward (implicit) Euler with ``(qd, M, nle)`` taken at the
*end* of the step (the newest measurement)::

    (M + dt Y) w = u - z_{k-1},     z_k = z_{k-1} + dt Y w

i.e. ``z_k = z_{k-1} + dt Y M^{-1} (u - z_k)`` solved exactly with one SPD solve.
For constant ``M``, ``nle``, ``xi`` it gives the error contraction
``xi_tilde_k = (M + dt Y)^{-1} M xi_tilde_{k-1}`` exactly (tested): unconditionally
stable and monotone for every ``dt``.  Rejected alternatives (see
docs/RECONSTRUCTION.md (section P)): explicit Euler (needs start-of-step values to be
consistent; error factor ``I - dt Y M^{-1}`` oscillates for ``dt lambda > 1`` and
diverges beyond 2), and the zero-order-hold matrix exponential with ``u`` frozen at
the end of the step (inconsistent: an O(dt) bias of ``xi_hat`` remains even for
constant ``M`` and ``xi``, because ``u`` contains ``Y qd``, which moves within the step).
With time-varying ``M``/``nle`` every scheme that freezes them over a step leaves an
O(dt) residual in ``xi_hat`` (V_do floor ~ dt^2, measured in tests/test_observer.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from core._validate import state_matrix, state_vector
from core.errors import SimulationDiverged
from core.params import DOBParams

__all__ = ["DOBState", "dob_init", "dob_estimate", "dob_update", "dob_lyapunov"]


@dataclass
class DOBState:
    """Mutable observer state: the internal variable ``z`` of (5)."""

    z: np.ndarray

    def copy(self) -> DOBState:
        return DOBState(z=np.array(self.z, dtype=np.float64, copy=True))


def _vec(name: str, x, n: int) -> np.ndarray:
    return state_vector(name, x, n)


def dob_init(qd0, params: DOBParams) -> DOBState:
    """State with ``z(0) = p(qd(0)) = Y qd(0)``, so that ``xi_hat(0) = 0``."""
    qd = _vec("qd0", qd0, params.dof)
    return DOBState(z=params.Y @ qd)


def dob_estimate(state: DOBState, qd, params: DOBParams) -> np.ndarray:
    """``xi_hat = z - p(x) = z - Y qd`` (5)."""
    return state.z - params.Y @ _vec("qd", qd, params.dof)


def dob_update(state: DOBState, tau, qd, M, nle, dt: float, params: DOBParams,
               F_hat=None) -> np.ndarray:
    """Advance ``state.z`` over one step of length ``dt`` (in place) and return ``xi_hat``.

    ``tau`` is the torque applied during the step; ``qd``, ``M``, ``nle = C qd + G``
    are evaluated at the end of the step (backward Euler, see the module docstring).
    ``F_hat`` is an explicitly modelled friction torque (default 0: xi absorbs all friction).
    """
    n = params.dof
    tau = _vec("tau", tau, n)
    qd = _vec("qd", qd, n)
    nle = _vec("nle", nle, n)
    M = state_matrix("M", M, n)
    fh = np.zeros(n) if F_hat is None else _vec("F_hat", F_hat, n)
    Y = params.Y
    u = tau - nle - fh + Y @ qd
    z = state.z
    try:
        c, low = scipy.linalg.cho_factor(M + dt * Y, lower=True)
    except np.linalg.LinAlgError:
        raise SimulationDiverged("DOB: M + dt*Y not positive definite") from None
    w = scipy.linalg.cho_solve((c, low), u - z)
    z_new = z + dt * (Y @ w)
    state.z = z_new
    return z_new - Y @ qd


def dob_lyapunov(xi_tilde, M, params: DOBParams) -> float:
    """``V_do = xi_tilde^T gamma_tilde^T M gamma_tilde xi_tilde`` (10), ``gamma_tilde = Y^{-1}``."""
    g = np.linalg.solve(params.Y, np.asarray(xi_tilde, dtype=np.float64))
    return float(g @ (np.asarray(M, dtype=np.float64) @ g))
