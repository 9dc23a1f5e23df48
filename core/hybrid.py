"""Hybrid force/position composition (Fig. 1, eq. (4)) for the 6-DOF arm.

Default reading (``mode="admittance"``, docs/RECONSTRUCTION.md §2, the
"position-based hybrid" of equations.md):

1. task frame: the surface's inward normal ``n`` (constant over a planar face)
   and the path tangent; selection ``S = diag(1,1,0,1,1,1)`` in that frame
   (x, y tangential and all rotations position-controlled; z = n force-controlled);
2. force loop along ``n`` only: ``f_n = n . f_sensor``, ``x_m = n . p_tool``
   (shifted so the nominal surface sits at ``x_e_nominal``), the force controller
   (basic impedance / AIC / AVIC, :mod:`core.force.controllers`) returns the
   commanded normal coordinate ``x_c``;
3. composite pose ``p_c = S p_path + (I - S) x_c n`` with the path orientation;
4. joint references by damped-least-squares IK (one warm-started DLS iteration
   per control step), ``qd_d = J^+ v_c`` and ``qdd_d`` = backward difference of
   ``qd_d`` through a first-order low-pass (time constant ``qdd_filter_tau``);
5. all six joints driven by DOB-NFTSMC (25) (:mod:`core.position._kernels`).

The task (path, surface, force schedule) is described in :mod:`core.task`.
The whole step runs in one numba kernel (model terms included, through the
compiled serial-chain kernel of :mod:`core._rbd`).

``mode="joint_literal"`` is the literal reading of (4): ``tau = S tau_p + (I - S) tau_f``
with ``S`` applied to *joint* torques, ``tau_p`` the DOB-NFTSMC torque tracking the
path-only IK, and ``tau_f = J^T n f_cmd + G`` for joint 3 with
``f_cmd = f_d + k_f (f_d - f_n)`` (Raibert-Craig style force command).  It is
provided to show what the paper's formula does when taken at its word.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from core._rbd import SerialChainKernel, buffer_size, kin_packed, pack_model, packed_views, terms_packed
from core._validate import as_float
from core.errors import InvalidParameter, InvalidShape, SimulationDiverged
from core.force.controllers import S_BD, S_KD, S_KH, S_TH, S_XD, force_step
from core.model import RobotModel
from core.params import DOBParams, NFTSMCParams
from core.position._kernels import W_TAU, W_TAU_PREV, W_XI, W_Z, controller_step, make_const, make_work
from core.task import CubicPath, GrindingTask, _frame_eval, _path_eval, tool_orientation

__all__ = ["CubicPath", "GrindingTask", "HybridController", "SELECTION", "tool_orientation"]

SELECTION = np.diag([1.0, 1.0, 0.0, 1.0, 1.0, 1.0])  # S of (4), task frame [t1 t2 n r1 r2 r3]

# ----------------------------------------------------------------------------- the compiled step

# hybrid state vector HS
(H_TPREV, H_FIRST, H_XCPREV, H_FN, H_FD, H_XM, H_XDM, H_XC, H_LAM, H_TAUF, H_DT, H_STATUS) = range(12)
H_QD0 = 16  # then q_d (n), qd_d (n), qdd_d (n), err (6), A (36), y (6), L (36)


@njit(cache=True)
def _log3(R, out):
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    c = 0.5 * (tr - 1.0)
    c = min(1.0, max(-1.0, c))
    th = math.acos(c)
    if th < 1e-6:
        f = 0.5 + th * th / 12.0
    else:
        f = 0.5 * th / math.sin(th)
    out[0] = f * (R[2, 1] - R[1, 2])
    out[1] = f * (R[0, 2] - R[2, 0])
    out[2] = f * (R[1, 0] - R[0, 1])


@njit(cache=True)
def _dls_solve(J, lam, rhs, A, L, y, out):
    """out = J^T (J J^T + lam^2 I)^{-1} rhs for a 6 x n J (Cholesky, in place)."""
    n = J.shape[1]
    for i in range(6):
        for j in range(6):
            acc = 0.0
            for k in range(n):
                acc += J[i, k] * J[j, k]
            A[i, j] = acc + (lam * lam if i == j else 0.0)
    for j in range(6):
        d = A[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        d = math.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, 6):
            acc = A[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / d
    for i in range(6):
        acc = rhs[i]
        for k in range(i):
            acc -= L[i, k] * y[k]
        y[i] = acc / L[i, i]
    for i in range(5, -1, -1):
        acc = y[i]
        for k in range(i + 1, 6):
            acc -= L[k, i] * y[k]
        y[i] = acc / L[i, i]
    for k in range(n):
        acc = 0.0
        for i in range(6):
            acc += J[i, k] * y[i]
        out[k] = acc


@njit(cache=True)
def _hybrid_step(t, q, qd, wrench, MD, B, TK, HS, FB, W, C, mode):
    """One control step; the torque is left in ``W[n + W_TAU]``.  Returns a status code (0 = ok)."""
    n = q.shape[0]
    tang = TK[0:3]
    xe_nom = TK[3]
    nf = int(TK[4])
    ftimes = TK[5:5 + nf]
    fvals = TK[5 + nf:5 + 2 * nf]
    o_f = 5 + 2 * nf
    nfr = int(TK[o_f])
    FRAME = TK[o_f + 1:o_f + 1 + nfr]
    PATH = TK[o_f + 1 + nfr:]
    q_d = HS[H_QD0:H_QD0 + n]
    qd_d = HS[H_QD0 + n:H_QD0 + 2 * n]
    qdd_d = HS[H_QD0 + 2 * n:H_QD0 + 3 * n]
    o = H_QD0 + 3 * n
    err = HS[o:o + 6]
    A = HS[o + 6:o + 42].reshape((6, 6))
    y = HS[o + 42:o + 48]
    L = HS[o + 48:o + 84].reshape((6, 6))
    pp = HS[o + 84:o + 87]
    vp = HS[o + 87:o + 90]
    ap = HS[o + 90:o + 93]
    vc = HS[o + 93:o + 99]
    dq = HS[o + 99:o + 99 + n]
    nrm = HS[o + 99 + n:o + 102 + n]
    Rdes = HS[o + 102 + n:o + 111 + n].reshape((3, 3))
    # --- model terms at the measured state
    terms_packed(q, qd, MD, B)
    p_tool = B[9 * n + 3 * n + 3 * n:9 * n + 3 * n + 3 * n + 3]
    oJ = 9 * n + 3 * n + 3 * n + 12
    J = B[oJ:oJ + 6 * n].reshape((6, n))
    oM = oJ + 6 * n
    M = B[oM:oM + n * n].reshape((n, n))
    nle = B[oM + n * n:oM + n * n + n]
    # --- local task frame at the path point: inward normal n(t), path offset d(t)
    _path_eval(PATH, t, pp, vp, ap)
    d_path = _frame_eval(FRAME, t, nrm)
    # desired orientation: z = n, x = tangent projected on the local tangent plane
    tn = tang[0] * nrm[0] + tang[1] * nrm[1] + tang[2] * nrm[2]
    xx0 = tang[0] - tn * nrm[0]
    xx1 = tang[1] - tn * nrm[1]
    xx2 = tang[2] - tn * nrm[2]
    nx = math.sqrt(xx0 * xx0 + xx1 * xx1 + xx2 * xx2)
    xx0 /= nx
    xx1 /= nx
    xx2 /= nx
    Rdes[0, 0], Rdes[1, 0], Rdes[2, 0] = xx0, xx1, xx2
    Rdes[0, 1] = nrm[1] * xx2 - nrm[2] * xx1
    Rdes[1, 1] = nrm[2] * xx0 - nrm[0] * xx2
    Rdes[2, 1] = nrm[0] * xx1 - nrm[1] * xx0
    Rdes[0, 2], Rdes[1, 2], Rdes[2, 2] = nrm[0], nrm[1], nrm[2]
    # --- force loop along the normal (x grows into the work; the surface sits at x_e_nominal)
    x_m = xe_nom + d_path
    xd_m = 0.0
    f_n = 0.0
    for r in range(3):
        x_m += nrm[r] * (p_tool[r] - pp[r])
        v = 0.0
        for k in range(n):
            v += J[r, k] * qd[k]
        xd_m += nrm[r] * v
        f_n += nrm[r] * wrench[r]
    f_d = fvals[0]
    for i in range(nf):
        if t >= ftimes[i]:
            f_d = fvals[i]
    first = HS[H_FIRST] != 0.0
    dt_ctl = HS[H_DT]
    dt_obs = 0.0 if first else t - HS[H_TPREV]
    x_c = force_step(FB, f_n, x_m, xd_m, f_d)
    if x_c != x_c:
        return 1
    # --- composite command: tangential from the path, normal from the force loop
    xn_path = xe_nom + d_path
    vn_path = 0.0
    for r in range(3):
        vn_path += nrm[r] * vp[r]
    xcd = 0.0 if first else (x_c - HS[H_XCPREV]) / dt_ctl
    for r in range(3):
        vc[r] = vp[r] - vn_path * nrm[r] + xcd * nrm[r]
        vc[3 + r] = 0.0
    lam = HS[H_LAM]
    # --- IK: one warm-started DLS iteration toward (p_c, R_des), then qd_d = J^+ v_c
    kin_packed(q_d, MD, B)
    m8 = max(n, 8)
    ok_ = 9 * n + 3 * n + 3 * n + 3 + 9 + 6 * n + n * n + n + 9 * m8 * 9
    p_k = B[ok_ + 15 * n:ok_ + 15 * n + 3]
    R_k = B[ok_ + 15 * n + 3:ok_ + 15 * n + 12].reshape((3, 3))
    J_k = B[ok_ + 15 * n + 12:ok_ + 21 * n + 12].reshape((6, n))
    for r in range(3):
        err[r] = pp[r] + (x_c - xn_path) * nrm[r] - p_k[r]
    # rotation error log(R_des R_k^T) (world frame); reuse A as scratch for the product
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += Rdes[i, k] * R_k[j, k]
            A[i, j] = acc
    _log3(A[:3, :3], err[3:6])
    _dls_solve(J_k, lam, err, A, L, y, dq)
    for k in range(n):
        q_d[k] += dq[k]
    _dls_solve(J_k, lam, vc, A, L, y, dq)
    tau_f = HS[H_TAUF]
    for k in range(n):
        if first:
            qdd_d[k] = 0.0
        else:
            raw = (dq[k] - qd_d[k]) / dt_ctl
            qdd_d[k] += dt_ctl / (tau_f + dt_ctl) * (raw - qdd_d[k])
        qd_d[k] = dq[k]
    # --- DOB + NFTSMC on all joints (the DOB integrates the torque applied last step)
    for k in range(n):
        W[n + W_TAU_PREV, k] = W[n + W_TAU, k]
    okd = controller_step(W, C, q, qd, q_d, qd_d, qdd_d, M, nle, dt_obs, mode)
    HS[H_TPREV] = t
    HS[H_FIRST] = 0.0
    HS[H_XCPREV] = x_c
    HS[H_FN] = f_n
    HS[H_FD] = f_d
    HS[H_XM] = x_m
    HS[H_XDM] = xd_m
    HS[H_XC] = x_c
    if not okd:
        return 2
    for k in range(n):
        if not math.isfinite(W[n + W_TAU, k]):
            return 3
    return 0


_STATUS = {1: "force loop produced a non-finite command", 2: "DOB: M + dt*Y not positive definite",
           3: "non-finite joint torque"}


class HybridController:
    """AVIC/AIC/basic-impedance force loop + DOB-NFTSMC position loop (JointController protocol).

    Parameters
    ----------
    model : RobotModel (a revolute serial chain; the compiled kernel is built from it)
    task : GrindingTask
    force_controller : a kernel-backed controller of :mod:`core.force.controllers`
        (``make_force_controller("basic" | "aic" | "avic", ...)``), built for the control step
    nftsmc : NFTSMCParams (dof 6)
    dob : DOBParams (dof 6)
    dt : control step (s), must equal the plant's step
    mode : ``"admittance"`` (default) or ``"joint_literal"`` (see the module docstring)
    ik_damping : DLS damping lambda (m)
    qdd_filter_tau : time constant (s) of the low-pass on the differentiated ``qd_d``
    k_f : force gain of the ``joint_literal`` mode (m/N)
    """

    signal_names = ("f_n", "f_d", "x_m", "x_c", "x_d", "K_d", "B_d", "k_e_hat", "x_e_hat",
                    "e1", "e2", "e3", "e4", "e5", "e6", "xi1", "xi2", "xi3", "xi4", "xi5", "xi6")

    def __init__(self, model: RobotModel, task: GrindingTask, force_controller, nftsmc: NFTSMCParams,
                 dob: DOBParams, *, dt: float = 1e-3, mode: str = "admittance", ik_damping: float = 1e-3,
                 qdd_filter_tau: float = 0.005, k_f: float = 0.5) -> None:
        if not isinstance(model, RobotModel):
            raise InvalidParameter("model", model, "a core.model.RobotModel")
        if not isinstance(task, GrindingTask):
            raise InvalidParameter("task", task, "a core.hybrid.GrindingTask")
        if not isinstance(nftsmc, NFTSMCParams) or nftsmc.dof != model.dof:
            raise InvalidParameter("nftsmc", nftsmc, f"an NFTSMCParams with dof={model.dof}")
        if not isinstance(dob, DOBParams) or dob.dof != model.dof:
            raise InvalidParameter("dob", dob, f"a DOBParams with dof={model.dof}")
        buf = getattr(force_controller, "buffer", None)
        if not isinstance(buf, np.ndarray) or not callable(getattr(force_controller, "reset", None)):
            raise InvalidParameter("force_controller", force_controller,
                                   "a kernel-backed controller from core.force.controllers")
        if mode not in ("admittance", "joint_literal"):
            raise InvalidParameter("mode", mode, "'admittance' or 'joint_literal'")
        self.dt = as_float("dt", dt)
        if self.dt <= 0:
            raise InvalidParameter("dt", dt, "dt > 0")
        if abs(float(force_controller.dt) - self.dt) > 1e-15:
            raise InvalidParameter("force_controller", force_controller.dt, f"a controller built with dt={self.dt}")
        self.ik_damping = as_float("ik_damping", ik_damping)
        if self.ik_damping <= 0:
            raise InvalidParameter("ik_damping", ik_damping, "ik_damping > 0")
        self.qdd_filter_tau = as_float("qdd_filter_tau", qdd_filter_tau)
        if self.qdd_filter_tau < 0:
            raise InvalidParameter("qdd_filter_tau", qdd_filter_tau, "qdd_filter_tau >= 0")
        self.k_f = as_float("k_f", k_f)
        self.model, self.task, self.force_controller = model, task, force_controller
        self.nftsmc, self.dob_params, self.mode = nftsmc, dob, mode
        self.dof = n = model.dof
        self._kernel = SerialChainKernel(model.model, model.tool_id)
        self._MD = pack_model(self._kernel)
        self._B = np.zeros(buffer_size(n))
        self._views = packed_views(self._B, n)
        self._TK = np.ascontiguousarray(task.packed())
        self._HS = np.zeros(H_QD0 + 3 * n + 111 + n)
        self._W = make_work(n)
        self._C = make_const(np.ascontiguousarray(dob.Y), nftsmc.packed())
        self._mode_code = int(nftsmc.switching_code)
        self.q_d = self._HS[H_QD0:H_QD0 + n]
        self.qd_d = self._HS[H_QD0 + n:H_QD0 + 2 * n]
        self.qdd_d = self._HS[H_QD0 + 2 * n:H_QD0 + 3 * n]
        self.last_tau = self._W[n + W_TAU]
        self.last_xi_hat = self._W[n + W_XI]
        self._last_q = np.zeros(n)

    # ------------------------------------------------------------ protocol
    def reset(self, t: float, q, qd) -> None:
        q = np.asarray(q, dtype=np.float64)
        qd = np.asarray(qd, dtype=np.float64)
        if q.shape != (self.dof,) or qd.shape != (self.dof,):
            raise InvalidShape("q/qd", (q.shape, qd.shape), f"shape ({self.dof},)")
        self._HS[:] = 0.0
        self._HS[H_FIRST] = 1.0
        self._HS[H_LAM] = self.ik_damping
        self._HS[H_TAUF] = self.qdd_filter_tau
        self._HS[H_DT] = self.dt
        self._HS[H_TPREV] = float(t)
        self._W[:] = 0.0
        self._W[self.dof + W_Z] = np.ascontiguousarray(self.dob_params.Y) @ qd  # xi_hat(0) = 0
        p, _ = self.model.fk(q)
        J = self.model.jacobian(q)
        nrm = np.zeros(3)
        d = _frame_eval(self.task.frame_table(), float(t), nrm)
        x_m = self.task.x_e_nominal + d + float(nrm @ (p - self.task.path(float(t))[0]))
        self.force_controller.reset(x_m, float(nrm @ (J[:3] @ qd)))
        # the desired configuration starts at the measured one (the standoff pose)
        self.q_d[:] = q

    def __call__(self, t: float, q, qd, wrench, out: np.ndarray) -> np.ndarray:
        self._last_q[:] = q
        if self.mode == "joint_literal":
            return self._literal(t, q, qd, wrench, out)
        st = _hybrid_step(float(t), q, qd, wrench, self._MD, self._B, self._TK, self._HS,
                          self.force_controller.buffer, self._W, self._C, self._mode_code)
        if st:
            raise SimulationDiverged(_STATUS.get(st, "hybrid step failed"), t)
        out[:] = self.last_tau
        return out

    def signals(self, out: np.ndarray) -> None:
        HS, n = self._HS, self.dof
        fb = self.force_controller.buffer  # read the kernel state directly (no per-step dict)
        out[0] = HS[H_FN]
        out[1] = HS[H_FD]
        out[2] = HS[H_XM]
        out[3] = HS[H_XC]
        out[4] = fb[S_XD]
        out[5] = fb[S_KD]
        out[6] = fb[S_BD]
        out[7] = fb[S_KH]
        out[8] = fb[S_TH] / fb[S_KH]
        out[9:9 + n] = self._last_q - self.q_d
        out[9 + n:9 + 2 * n] = self.last_xi_hat

    # ------------------------------------------------------------ literal (4)
    def _literal(self, t, q, qd, wrench, out):
        """tau = S tau_p + (I - S) tau_f, S = diag(1,1,0,1,1,1) on joint torques (eq. (4) literally)."""
        n = self.dof
        HS = self._HS
        first = HS[H_FIRST] != 0.0
        nrm = self.task.normal
        p_path, v_path, _ = self.task.path(t)
        R_des = self.task.orientation
        # position channel: IK of the path only (no force offset)
        qd_prev = self.qd_d.copy()
        q_ik, _ = self.model.ik_dls(p_path, self.q_d, R_target=R_des, max_iter=2, damping=self.ik_damping)
        J = self.model.jacobian(q_ik)
        v = np.concatenate([v_path, np.zeros(3)])
        self.qd_d[:] = J.T @ np.linalg.solve(J @ J.T + self.ik_damping**2 * np.eye(6), v)
        self.qdd_d[:] = 0.0 if first else (self.qd_d - qd_prev) / self.dt
        self.q_d[:] = q_ik
        W = self._W
        W[n + W_TAU_PREV] = W[n + W_TAU]
        dt_obs = 0.0 if first else t - HS[H_TPREV]
        M, nle = self.model.terms(np.asarray(q, float), np.asarray(qd, float))
        controller_step(W, self._C, q, qd, self.q_d, self.qd_d, self.qdd_d, M, nle, dt_obs, self._mode_code)
        tau_p = W[n + W_TAU].copy()
        f_n = float(nrm @ np.asarray(wrench)[:3])
        f_d = self.task.f_d_at(t)
        f_cmd = f_d + self.k_f * (f_d - f_n)
        Jq = self.model.jacobian(q)
        tau_f = Jq[:3].T @ (nrm * f_cmd) + self.model.gravity(q)
        S = np.diag(SELECTION)  # same diagonal, read as joint selection
        W[n + W_TAU] = S * tau_p + (1.0 - S) * tau_f
        HS[H_TPREV], HS[H_FIRST], HS[H_FN], HS[H_FD] = t, 0.0, f_n, f_d
        out[:] = W[n + W_TAU]
        return out
