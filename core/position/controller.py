"""Joint-space tracking controller: NDOB (5)-(11) + a position law (NFTSMC (25), PID or SMC).

Implements the ``JointController`` protocol of docs/ARCHITECTURE.md.  Per call at
time ``t_k`` with measurement ``(q_k, qd_k)``:

1. ``(M, nle) = model.terms(q_k, qd_k)``;
2. observer step over ``dt = t_k - t_{k-1}`` with the torque ``tau_{k-1}`` that was
   applied during it (backward Euler, see :mod:`core.position.observer`); skipped
   on the first call after :meth:`reset` (``xi_hat = 0`` there by construction);
3. errors ``e = q - q_d``, ``ed = qd - qd_d`` (12) and the selected law with ``xi_hat``.

The NFTSMC path runs in one numba kernel (:func:`core.position._kernels.dob_nftsmc_step`);
PID/SMC use the numpy laws of :mod:`core.position.baselines` with the same observer.
The wrench argument is not used: contact torques reach the controller through ``xi``.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from core.errors import InvalidParameter, InvalidShape, SimulationDiverged
from core.params import DOBParams, NFTSMCParams, PIDParams, SMCParams
from core.position._kernels import (
    W_FHAT,
    W_S,
    W_TAU,
    W_TAU_PREV,
    W_XI,
    W_Z,
    controller_step,
    dob_implicit_kernel,
    make_const,
    make_scratch,
    make_work,
)
from core.position.baselines import pid_torque, smc_surface, smc_torque
from core.position.observer import DOBState, dob_init

__all__ = ["DOBTrackingController", "LAWS"]

LAWS = {"nftsmc": NFTSMCParams, "pid": PIDParams, "smc": SMCParams}


class DOBTrackingController:
    """DOB-based joint tracking controller (``law`` in ``{"nftsmc", "pid", "smc"}``).

    Parameters
    ----------
    model : object with ``terms(q, qd) -> (M, nle)``, ``M`` symmetric ``(dof, dof)``,
        ``nle = C qd + G`` (e.g. :class:`core.model.RobotModel`).
    law : ``"nftsmc"`` (params: :class:`NFTSMCParams`), ``"pid"`` (:class:`PIDParams`)
        or ``"smc"`` (:class:`SMCParams`).
    params, dob_params : law and observer parameters (same ``dof``).
    reference : ``reference(t) -> (q_d, qd_d, qdd_d)``; may be ``None`` if only
        :meth:`torque` is used (hybrid composer).
    dt : step used by :meth:`torque` when it is called without ``t``.
    friction : optional ``friction(qd) -> F_hat`` kept explicitly in the observer (5).

    Attributes ``last_xi_hat``, ``last_s`` (surface of the law; zeros for PID),
    ``last_tau`` hold the values of the most recent step.
    """

    def __init__(self, model: Any, law: str, params: Any, dob_params: DOBParams,
                 reference: Callable[[float], tuple] | None = None, *, dt: float | None = None,
                 friction: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        if law not in LAWS:
            raise InvalidParameter("law", law, "one of 'nftsmc', 'pid', 'smc'")
        if not isinstance(params, LAWS[law]):
            raise InvalidParameter("params", params, f"a {LAWS[law].__name__} for law={law!r}")
        if not isinstance(dob_params, DOBParams):
            raise InvalidParameter("dob_params", dob_params, "a DOBParams")
        if dob_params.dof != params.dof:
            raise InvalidParameter("dob_params", dob_params, f"dof == params.dof == {params.dof}")
        if not callable(getattr(model, "terms", None)):
            raise InvalidParameter("model", model, "an object with a terms(q, qd) -> (M, nle) method")
        if dt is not None and not (isinstance(dt, (int, float)) and np.isfinite(dt) and dt > 0):
            raise InvalidParameter("dt", dt, "None or a finite dt > 0")
        self.model = model
        self.law = law
        self.params = params
        self.dob_params = dob_params
        self.reference = reference
        self.dt = None if dt is None else float(dt)
        self.friction = friction
        self.dof = int(params.dof)
        n = self.dof
        self._Y = np.ascontiguousarray(dob_params.Y)
        P = params.packed() if law == "nftsmc" else np.zeros((10, n))
        self._C = make_const(self._Y, P)
        self._mode = params.switching_code if law == "nftsmc" else 0
        self._scratch = make_scratch(n)
        # per-step vectors live in rows of one work buffer (views), see core.position._kernels
        self._W = make_work(n)
        W = self._W
        self.state: DOBState = DOBState(z=W[n + W_Z])
        self.last_xi_hat = W[n + W_XI]
        self.last_s = W[n + W_S]
        self.last_tau = W[n + W_TAU]
        self._tau_prev = W[n + W_TAU_PREV]
        self._F_hat = W[n + W_FHAT]
        self.e_int = np.zeros(n)
        self._t_prev: float | None = None

    # ------------------------------------------------------------------ protocol
    def reset(self, t: float, q, qd) -> None:
        """Start a run at ``(t, q, qd)``: ``z = Y qd`` (``xi_hat = 0``), integral and last torque zero."""
        qd = self._v("qd", qd)
        self._v("q", q)
        self._W[:] = 0.0
        self.state = DOBState(z=self._W[self.dof + W_Z])
        self.state.z[:] = dob_init(qd, self.dob_params).z
        self.e_int[:] = 0.0
        self._t_prev = float(t)

    def __call__(self, t: float, q, qd, wrench, out: np.ndarray | None = None) -> np.ndarray:
        if self.reference is None:
            raise InvalidParameter("reference", None, "a callable reference(t) -> (q_d, qd_d, qdd_d)")
        q_d, qd_d, qdd_d = self.reference(t)
        return self.torque(q, qd, q_d, qd_d, qdd_d, out, t=t)

    # ------------------------------------------------------------------ core step
    def torque(self, q, qd, q_d, qd_d, qdd_d, out: np.ndarray | None = None, *,
               t: float | None = None) -> np.ndarray:
        """Joint torque for given references (used by the hybrid composer).

        The observer step length is ``t - t_prev`` if ``t`` is given, else ``self.dt``.
        """
        if self._t_prev is None:
            raise InvalidParameter("reset", None, "reset(t, q, qd) called before the first step")
        if t is None:
            if self.dt is None:
                raise InvalidParameter("t", None, "a time (or construct the controller with dt=...)")
            dt = self.dt
            self._t_prev += dt
        else:
            dt = float(t) - self._t_prev
            if dt < 0.0:
                raise InvalidParameter("t", t, f"t >= previous step time {self._t_prev}")
            self._t_prev = float(t)
        n = self.dof
        q, qd = self._v("q", q), self._v("qd", qd)
        q_d, qd_d, qdd_d = self._v("q_d", q_d), self._v("qd_d", qd_d), self._v("qdd_d", qdd_d)
        M, nle = self.model.terms(q, qd)
        M = np.ascontiguousarray(M, dtype=np.float64)
        nle = np.ascontiguousarray(nle, dtype=np.float64)
        if M.shape != (n, n) or nle.shape != (n,):
            raise InvalidShape("model.terms", (M.shape, nle.shape), f"(({n}, {n}), ({n},))")
        if self.friction is not None:
            self._F_hat[:] = self.friction(qd)
        self._tau_prev[:] = self.last_tau
        if self.law == "nftsmc":
            ok = controller_step(self._W, self._C, q, qd, q_d, qd_d, qdd_d, M, nle, dt, self._mode)
            if not ok:
                raise SimulationDiverged("DOB: M + dt*Y not positive definite")
        else:
            self._observe(dt, qd, M, nle, self._F_hat)
            e = q - q_d
            ed = qd - qd_d
            xi = self.last_xi_hat
            if self.law == "pid":
                self.e_int += e * dt
                pid_torque(e, ed, self.e_int, qdd_d, M, nle, xi, self.params, out=self.last_tau)
            else:
                smc_torque(e, ed, qdd_d, M, nle, xi, self.params, out=self.last_tau)
                self.last_s[:] = smc_surface(e, ed, self.params)
        if out is None:
            return self.last_tau.copy()
        out[...] = self.last_tau
        return out

    def _observe(self, dt: float, qd, M, nle, F_hat) -> None:
        if dt <= 0.0:
            self.last_xi_hat[:] = self.state.z - self._Y @ qd
            return
        ok = dob_implicit_kernel(self.state.z, self._tau_prev, qd, M, nle, F_hat, self._Y, dt,
                                 self.last_xi_hat, self._scratch)
        if not ok:
            raise SimulationDiverged("DOB: M + dt*Y not positive definite")

    def _v(self, name: str, x) -> np.ndarray:
        a = np.ascontiguousarray(x, dtype=np.float64)
        if a.shape != (self.dof,):
            raise InvalidShape(name, x, f"shape ({self.dof},)", f"got shape {a.shape}")
        return a
