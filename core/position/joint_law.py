"""The ``JointLaw`` interface: a DOB-based joint tracking law with a compiled step.

A joint law (docs/ARCHITECTURE.md, "Layouts and laws") is

* a **state**: the work buffer ``W`` (:func:`core.position._kernels.make_work`,
  named rows ``W_*``: observer state ``z``, last torque, ``xi_hat``, surface,
  torque, ...) and a constant buffer ``C`` = ``Y`` (n rows) stacked on the law's
  parameter rows (named ``*_ROWS`` below);
* a **compiled step** ``step(W, C, q, qd, q_d, qd_d, qdd_d, M, nle, dt, code) -> ok``:
  the DOB update over ``dt`` with ``W[n + W_TAU_PREV]`` (skipped if ``dt <= 0``),
  then the law's torque into ``W[n + W_TAU]``; ``code`` is the law's own integer
  option (NFTSMC / SMC switching function) and ``ok`` the DOB success flag;
* a **readable reference**: :class:`core.position.controller.DOBTrackingController`
  with the same law (``tests/test_joint_laws.py`` checks them equal).

Implementations: DOB-NFTSMC (25) (:func:`core.position._kernels.controller_step`),
DOB-SMC and DOB-PID (the Fig. 8/9 baselines of :mod:`core.position.baselines`).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from core._linalg import computed_torque
from core.errors import InvalidParameter
from core.params import DOBParams, NFTSMCParams, PIDParams, SMCParams
from core.position._kernels import (
    W_E,
    W_FHAT,
    W_R,
    W_S,
    W_TAU,
    W_TAU_PREV,
    W_V,
    W_W,
    W_XI,
    W_YQ,
    W_Z,
    _dob_core,
    controller_step,
    make_const,
    make_work,
)
from core.switching import atan_scalar, fal_scalar, sat_scalar, sgn_scalar, tanh_scalar, theta_scalar

__all__ = ["JointLaw", "NFTSMCLaw", "SMCLaw", "PIDLaw", "JOINT_LAWS", "make_joint_law", "smc_step", "pid_step"]

SMC_ROWS = ("c", "h", "delta", "kappa", "phi")
S_C, S_H, S_DELTA, S_KAPPA, S_PHI = range(len(SMC_ROWS))
SMC_CODES = {"sgn": 0, "sat": 1, "atan": 2, "tanh": 3, "theta": 4, "fal": 5}
PID_ROWS = ("Kp", "Kd", "Ki")
P_KP, P_KD, P_KI = range(len(PID_ROWS))


@njit(cache=True)
def _observe(W, C, qd, M, nle, dt):
    """DOB update (backward Euler) with the last torque, or xi_hat = z - Y qd at dt <= 0."""
    n = qd.shape[0]
    Y = C[:n]
    z = W[n + W_Z]
    xi = W[n + W_XI]
    if dt > 0.0:
        return _dob_core(z, W[n + W_TAU_PREV], qd, M, nle, W[n + W_FHAT], Y, dt, xi, W[:n],
                         W[n + W_R], W[n + W_W], W[n + W_YQ])
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += Y[i, j] * qd[j]
        xi[i] = z[i] - acc
    return True


@njit(cache=True)
def _torque(W, M, nle, n):
    """tau = M v + nle + xi_hat with v in row W_V."""
    computed_torque(M, W[n + W_V], nle, W[n + W_XI], W[n + W_TAU], n)


@njit(cache=True)
def _switch(s, d, kappa, phi, code):
    """The SMC switching term by code (``core.params.SMC_SWITCHING`` order), from core.switching's twins."""
    if code == 0:
        return sgn_scalar(s)
    if code == 1:
        return sat_scalar(s, d)
    if code == 2:
        return atan_scalar(s, d)
    if code == 3:
        return tanh_scalar(s, d)
    if code == 4:
        return theta_scalar(s, d)
    return fal_scalar(s, kappa, phi)


@njit(cache=True)
def smc_step(W, C, q, qd, q_d, qd_d, qdd_d, M, nle, dt, code):
    """DOB-SMC: ``tau = M (qdd_d - c ed - h Psi(s)) + nle + xi_hat``, ``s = ed + c e``."""
    n = q.shape[0]
    P = C[n:]
    ok = _observe(W, C, qd, M, nle, dt)
    s_out = W[n + W_S]
    v = W[n + W_V]
    for i in range(n):
        e = q[i] - q_d[i]
        ed = qd[i] - qd_d[i]
        s = ed + P[S_C, i] * e
        s_out[i] = s
        v[i] = qdd_d[i] - P[S_C, i] * ed - P[S_H, i] * _switch(s, P[S_DELTA, i], P[S_KAPPA, i], P[S_PHI, i], code)
    _torque(W, M, nle, n)
    return ok


@njit(cache=True)
def pid_step(W, C, q, qd, q_d, qd_d, qdd_d, M, nle, dt, code):
    """DOB-PID (computed-torque form): ``tau = M (qdd_d - Kp e - Kd ed - Ki int e) + nle + xi_hat``."""
    n = q.shape[0]
    P = C[n:]
    ok = _observe(W, C, qd, M, nle, dt)
    e_int = W[n + W_E]
    v = W[n + W_V]
    for i in range(n):
        e = q[i] - q_d[i]
        ed = qd[i] - qd_d[i]
        e_int[i] += e * dt
        v[i] = qdd_d[i] - P[P_KP, i] * e - P[P_KD, i] * ed - P[P_KI, i] * e_int[i]
    _torque(W, M, nle, n)
    return ok


class JointLaw:
    """A DOB joint law: buffers ``W``, ``C``, option ``code`` and the compiled step (see module doc)."""

    kind = "base"
    compiled_step = None

    def __init__(self, params, dob: DOBParams, P: np.ndarray, code: int) -> None:
        if not isinstance(dob, DOBParams) or dob.dof != params.dof:
            raise InvalidParameter("dob", dob, f"a DOBParams with dof={params.dof}")
        self.params, self.dob, self.dof, self.code = params, dob, int(params.dof), int(code)
        self.W = make_work(self.dof)
        self.C = make_const(np.ascontiguousarray(dob.Y), np.ascontiguousarray(P, dtype=np.float64))

    def reset(self, qd: np.ndarray) -> None:
        """Zero the state; ``z = Y qd`` so that ``xi_hat(0) = 0``."""
        self.W[:] = 0.0
        self.W[self.dof + W_Z] = np.ascontiguousarray(self.dob.Y) @ np.asarray(qd, dtype=np.float64)

    @property
    def tau(self) -> np.ndarray:
        return self.W[self.dof + W_TAU]

    @property
    def xi_hat(self) -> np.ndarray:
        return self.W[self.dof + W_XI]


class NFTSMCLaw(JointLaw):
    """DOB-NFTSMC (25), the paper's law."""

    kind = "nftsmc"
    compiled_step = controller_step

    def __init__(self, params: NFTSMCParams, dob: DOBParams) -> None:
        if not isinstance(params, NFTSMCParams):
            raise InvalidParameter("params", params, "an NFTSMCParams")
        super().__init__(params, dob, params.packed(), params.switching_code)


class SMCLaw(JointLaw):
    """DOB-SMC baseline (Figs 8/9)."""

    kind = "smc"
    compiled_step = smc_step

    def __init__(self, params: SMCParams, dob: DOBParams) -> None:
        if not isinstance(params, SMCParams):
            raise InvalidParameter("params", params, "an SMCParams")
        n = params.dof
        P = np.vstack([np.broadcast_to(np.asarray(getattr(params, r), dtype=float), (n,)) for r in SMC_ROWS])
        super().__init__(params, dob, P, SMC_CODES[params.switching])


class PIDLaw(JointLaw):
    """DOB-PID baseline (computed-torque form, Figs 8/9)."""

    kind = "pid"
    compiled_step = pid_step

    def __init__(self, params: PIDParams, dob: DOBParams) -> None:
        if not isinstance(params, PIDParams):
            raise InvalidParameter("params", params, "a PIDParams")
        n = params.dof
        P = np.vstack([np.broadcast_to(np.asarray(getattr(params, r), dtype=float), (n,)) for r in PID_ROWS])
        super().__init__(params, dob, P, 0)


JOINT_LAWS = {"nftsmc": NFTSMCLaw, "smc": SMCLaw, "pid": PIDLaw}
_BY_PARAMS = {NFTSMCParams: NFTSMCLaw, SMCParams: SMCLaw, PIDParams: PIDLaw}


def make_joint_law(params, dob: DOBParams) -> JointLaw:
    """The joint law for a parameter object (NFTSMCParams / SMCParams / PIDParams)."""
    cls = _BY_PARAMS.get(type(params))
    if cls is None:
        raise InvalidParameter("params", params, "an NFTSMCParams, SMCParams or PIDParams")
    return cls(params, dob)
