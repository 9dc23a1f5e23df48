"""Compiled stages of the hybrid step (core.hybrid) and their buffer layouts.

One control step = :func:`measure` (model terms, task frame, force-loop inputs)
-> a force law's compiled step (x_c) -> :func:`command` (composite pose, IK,
joint references) -> a joint law's compiled step (torque) -> checks.
:func:`fused_step` fuses them for a registered force law (:mod:`core.force.registry`) and a
built-in joint law: one numba call, the law's own specialised copy of :func:`_hybrid_template`
(cached on disk); :class:`core.hybrid.HybridController` calls the stages one by one from Python
for any other ``ForceLaw`` / ``JointLaw`` (measured by ``python -m core.bench``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from core._linalg import cholesky_inplace, cholesky_solve, log3
from core._rbd import B_J, B_J_K, B_M, B_NLE, B_PTOOL, B_PTOOL_K, B_RTOOL_K, kin_packed, terms_packed
from core.force.registry import LawEntry, specialise
from core.layout import Layout, field, field2
from core.position._kernels import W_TAU, W_TAU_PREV, controller_step
from core.position.joint_law import pid_step, smc_step
from core.task import GrindingTask, _frame_eval, _path_eval

#: joint laws fused into the hybrid step (their index is the law id; the force law is the
#: specialised copy's own compiled step, see :func:`fused_step`)
FUSED_JOINT_LAWS = ("nftsmc", "smc", "pid")
JL_NFTSMC, JL_SMC, JL_PID = range(3)

#: hybrid state ``HS``: scalar header (compile-time offsets), then the per-step vectors
HYBRID = Layout("hybrid_state", [
    ("t_prev", 1), ("first", 1), ("xc_prev", 1), ("f_n", 1), ("f_d", 1), ("x_m", 1), ("xd_m", 1), ("x_c", 1),
    ("lam", 1), ("tau_f", 1), ("dt", 1), ("status", 1), ("d_path", 1), ("joint_law", 1),
    ("joint_code", 1), ("ns_gain", 1),
    ("q_d", "n"), ("qd_d", "n"), ("qdd_d", "n"), ("err", 6), ("A", (6, 6)), ("y", 6), ("L", (6, 6)),
    ("pp", 3), ("vp", 3), ("ap", 3), ("vc", 6), ("dq", "n"), ("nrm", 3), ("Rdes", (3, 3)),
    ("q_post", "n"), ("ns", "n"), ("q_pf", "n")])
(H_TPREV, H_FIRST, H_XCPREV, H_FN, H_FD, H_XM, H_XDM, H_XC, H_LAM, H_TAUF, H_DT, H_STATUS,
 H_DPATH, H_JLAW, H_JCODE, H_NSK) = HYBRID.offsets(
    "t_prev", "first", "xc_prev", "f_n", "f_d", "x_m", "xd_m", "x_c", "lam", "tau_f", "dt", "status", "d_path",
    "joint_law", "joint_code", "ns_gain")
(I_QD, I_QDD, I_QDDD, I_ERR, I_A, I_Y, I_L, I_PP, I_VP, I_AP, I_VC, I_DQ, I_NRM, I_RDES, I_QPOST,
 I_NS, I_QPF) = HYBRID.indices("q_d", "qd_d", "qdd_d", "err", "A", "y", "L", "pp", "vp", "ap", "vc", "dq", "nrm",
                               "Rdes", "q_post", "ns", "q_pf")
#: the packed task ``TK`` (:meth:`core.task.GrindingTask.packed`)
TASK = Layout("grinding_task", [("tangent", 3), ("xe_nom", 1), ("n_sched", 1), ("f_times", "nf"), ("f_vals", "nf"),
                                ("n_frame", 1), ("frame", "nfr"), ("path", "npath")])
T_XENOM = TASK.offset("xe_nom")
(T_TANG, T_FTIMES, T_FVALS, T_FRAME, T_PATH) = TASK.indices("tangent", "f_times", "f_vals", "frame", "path")
#: rows of the hybrid's offsets table ``OFF`` (:func:`core.layout.stack_offsets`)
ROW_MODEL, ROW_WORK, ROW_HS, ROW_TASK = range(4)


def bind_task(task: GrindingTask) -> tuple:
    """(packed task, its bound TASK layout), checked against each other."""
    tk = np.ascontiguousarray(task.packed())
    bt = TASK.bind(nf=task._sched.shape[0], nfr=task.frame_table().size, npath=task.path.packed().size)
    bt.check(tk)
    return tk, bt


@njit(cache=True)
def dls_solve(J, lam, rhs, A, L, y, out):
    """out = J^T (J J^T + lam^2 I)^{-1} rhs for a 6 x n J (Cholesky in L; A is not used)."""
    n = J.shape[1]
    for i in range(6):
        for j in range(6):
            acc = 0.0
            for k in range(n):
                acc += J[i, k] * J[j, k]
            L[i, j] = acc + (lam * lam if i == j else 0.0)
    if not cholesky_inplace(L, 6):
        for k in range(n):
            out[k] = math.nan
        return
    cholesky_solve(L, rhs, y, 6)
    for k in range(n):
        acc = 0.0
        for i in range(6):
            acc += J[i, k] * y[i]
        out[k] = acc


@njit(cache=True)
def posture_rate(J, lam, k_ns, q, q_post, e6, A, L, y, out):
    """out = k_ns (I - J^+ J)(q_post - q), J^+ the DLS inverse of :func:`dls_solve` (the null-space posture task)."""
    n = J.shape[1]
    for i in range(6):
        acc = 0.0
        for k in range(n):
            acc += J[i, k] * (q_post[k] - q[k])
        e6[i] = acc
    dls_solve(J, lam, e6, A, L, y, out)
    for k in range(n):
        out[k] = k_ns * ((q_post[k] - q[k]) - out[k])


@njit(cache=True)
def measure(t, q, qd, wrench, MD, B, TK, HS, OFF):
    """Stage 1: model terms, local task frame, the force loop's inputs (f_n, x_m, xd_m, f_d) into HS."""
    n = q.shape[0]
    om, ob, oh, ot = OFF[ROW_MODEL], OFF[ROW_WORK], OFF[ROW_HS], OFF[ROW_TASK]
    tang = field(TK, ot, T_TANG)
    xe_nom = TK[T_XENOM]
    ftimes = field(TK, ot, T_FTIMES)
    fvals = field(TK, ot, T_FVALS)
    nf = ftimes.shape[0]
    FRAME = field(TK, ot, T_FRAME)
    PATH = field(TK, ot, T_PATH)
    pp = field(HS, oh, I_PP)
    vp = field(HS, oh, I_VP)
    ap = field(HS, oh, I_AP)
    nrm = field(HS, oh, I_NRM)
    Rdes = field2(HS, oh, I_RDES, 3, 3)
    # --- model terms at the measured state
    terms_packed(q, qd, MD, B, om, ob)
    p_tool = field(B, ob, B_PTOOL)
    J = field2(B, ob, B_J, 6, n)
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
    HS[H_FN] = f_n
    HS[H_FD] = f_d
    HS[H_XM] = x_m
    HS[H_XDM] = xd_m
    HS[H_DPATH] = d_path


@njit(cache=True)
def command(t, q, x_c, MD, B, TK, HS, OFF, W):
    """Stage 2 (after the force law gave x_c): composite command, IK, q_d / qd_d / qdd_d; returns dt_obs."""
    n = q.shape[0]
    om, ob, oh = OFF[ROW_MODEL], OFF[ROW_WORK], OFF[ROW_HS]
    xe_nom = TK[T_XENOM]
    d_path = HS[H_DPATH]
    q_d = field(HS, oh, I_QD)
    qd_d = field(HS, oh, I_QDD)
    qdd_d = field(HS, oh, I_QDDD)
    err = field(HS, oh, I_ERR)
    A = field2(HS, oh, I_A, 6, 6)
    y = field(HS, oh, I_Y)
    L = field2(HS, oh, I_L, 6, 6)
    pp = field(HS, oh, I_PP)
    vp = field(HS, oh, I_VP)
    vc = field(HS, oh, I_VC)
    dq = field(HS, oh, I_DQ)
    nrm = field(HS, oh, I_NRM)
    Rdes = field2(HS, oh, I_RDES, 3, 3)
    first = HS[H_FIRST] != 0.0
    dt_ctl = HS[H_DT]
    dt_obs = 0.0 if first else t - HS[H_TPREV]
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
    kin_packed(q_d, MD, B, om, ob)
    p_k = field(B, ob, B_PTOOL_K)
    R_k = field2(B, ob, B_RTOOL_K, 3, 3)
    J_k = field2(B, ob, B_J_K, 6, n)
    for r in range(3):
        err[r] = pp[r] + (x_c - xn_path) * nrm[r] - p_k[r]
    # rotation error log(R_des R_k^T) (world frame); reuse A as scratch for the product
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += Rdes[i, k] * R_k[j, k]
            A[i, j] = acc
    log3(A[:3, :3], err[3:6])
    dls_solve(J_k, lam, err, A, L, y, dq)
    for k in range(n):
        q_d[k] += dq[k]
    kns = HS[H_NSK]  # null-space posture task (core.hybrid step 6; 0 = off, the default for n <= 6)
    if kns > 0.0:
        ns = field(HS, oh, I_NS)
        # the task's target q_pf goes from the start pose (reset) to q_post at the rate k_ns (backward Euler),
        # so that the posture loop (rate k_ns) on it is critically damped: qd_d starts at 0, no velocity step
        qpf = field(HS, oh, I_QPF)
        qpost = field(HS, oh, I_QPOST)
        a_ns = dt_ctl * kns / (1.0 + dt_ctl * kns)
        for k in range(n):
            qpf[k] += a_ns * (qpost[k] - qpf[k])
        posture_rate(J_k, lam, kns, q_d, qpf, err, A, L, y, ns)
        for k in range(n):
            q_d[k] += dt_ctl * ns[k]
    dls_solve(J_k, lam, vc, A, L, y, dq)
    if kns > 0.0:
        for k in range(n):
            dq[k] += ns[k]
    tau_f = HS[H_TAUF]
    for k in range(n):
        if first:
            qdd_d[k] = 0.0
        else:
            raw = (dq[k] - qd_d[k]) / dt_ctl
            qdd_d[k] += dt_ctl / (tau_f + dt_ctl) * (raw - qdd_d[k])
        qd_d[k] = dq[k]
    # --- the joint law integrates, in its DOB, the torque applied last step
    for k in range(n):
        W[n + W_TAU_PREV, k] = W[n + W_TAU, k]
    HS[H_TPREV] = t
    HS[H_FIRST] = 0.0
    HS[H_XCPREV] = x_c
    HS[H_XC] = x_c
    return dt_obs


@njit(cache=True)
def torque_finite(W, n):
    for k in range(n):
        if not math.isfinite(W[n + W_TAU, k]):
            return False
    return True


@njit(cache=True)
def joint_dispatch(law, W, C, q, qd, q_d, qd_d, qdd_d, M, nle, dt, code):
    """The built-in joint laws fused into the hybrid kernel (index in FUSED_JOINT_LAWS)."""
    if law == JL_NFTSMC:
        return controller_step(W, C, q, qd, q_d, qd_d, qdd_d, M, nle, dt, code)
    if law == JL_SMC:
        return smc_step(W, C, q, qd, q_d, qd_d, qdd_d, M, nle, dt, code)
    return pid_step(W, C, q, qd, q_d, qd_d, qdd_d, M, nle, dt, code)


#: in each specialised copy of :func:`_hybrid_template`, the force law's compiled step
_FORCE_STEP = None


def _hybrid_template(t, q, qd, wrench, MD, B, TK, HS, OFF, FB, W, C):
    """One fused control step: the force law ``_FORCE_STEP`` (this copy's), the built-in joint law of id
    ``HS[H_JLAW]`` with option ``HS[H_JCODE]``.

    The torque is left in ``W[n + W_TAU]``.  Returns a status code (0 = ok).
    """
    n = q.shape[0]
    measure(t, q, qd, wrench, MD, B, TK, HS, OFF)
    x_c = _FORCE_STEP(FB, HS[H_FN], HS[H_XM], HS[H_XDM], HS[H_FD])
    if x_c != x_c:
        return 1
    dt_obs = command(t, q, x_c, MD, B, TK, HS, OFF, W)
    ob, oh = OFF[ROW_WORK], OFF[ROW_HS]
    okd = joint_dispatch(int(HS[H_JLAW]), W, C, q, qd, field(HS, oh, I_QD), field(HS, oh, I_QDD),
                         field(HS, oh, I_QDDD), field2(B, ob, B_M, n, n), field(B, ob, B_NLE), dt_obs,
                         int(HS[H_JCODE]))
    if not okd:
        return 2
    if not torque_finite(W, n):
        return 3
    return 0


def fused_step(law: LawEntry):
    """The fused hybrid step of the registered force law ``law`` (its own compiled copy, cached)."""
    return specialise(_hybrid_template, law)
