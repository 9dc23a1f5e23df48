"""Compiled evaluation of a serial chain's model terms (the per-step fast path).

Pinocchio is the model: :class:`SerialChainKernel` extracts the joint
placements, axes and link inertias from a ``pinocchio.Model`` (after Pinocchio
has merged fixed links) and evaluates, in ONE numba call without allocation,
what the controller needs every step:

* ``M(q)`` by the composite-rigid-body formula in world coordinates
  (for revolute joints i <= j: ``M_ij = z_i . [I_Cj z_j + (c_Cj - p_i) x m_Cj (z_j x (c_Cj - p_j))]``),
* ``nle = C(q, qd) qd + G(q)`` by world-frame recursive Newton-Euler,
* tool pose and the 6 x n tool Jacobian (LOCAL_WORLD_ALIGNED).

Only chains of revolute joints (any axis; continuous ones as angles) are supported; other models keep
using Pinocchio directly.  Tests check every output against Pinocchio to 1e-12.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin
from numba import njit

from core.errors import InvalidParameter
from core.layout import Layout, field, field2, field3, stack_offsets

__all__ = ["SerialChainKernel", "MODEL", "WORK", "pack_model", "buffer_size", "bind", "terms_packed",
           "kin_packed", "packed_views"]

# ----------------------------------------------------------------------------- layouts
#: constant model arrays of a chain of ``n`` revolute joints (one flat buffer ``MD``)
MODEL = Layout("rbd_model", [("Rp", ("n", 3, 3)), ("pp", ("n", 3)), ("ax", ("n", 3)), ("Rt", (3, 3)),
                             ("pt", 3), ("mass", "n"), ("com", ("n", 3)), ("Icom", ("n", 3, 3)), ("g", 3)])
#: workspace ``B``: kinematics + Jacobian, M, nle and the dynamics scratch ``ws`` (``m = max(n, 8)``
#: rows), then a second kinematics workspace (suffix ``_k``) for a second configuration
WORK = Layout("rbd_work", [("R", ("n", 3, 3)), ("p", ("n", 3)), ("z", ("n", 3)), ("p_tool", 3),
                           ("R_tool", (3, 3)), ("J", (6, "n")), ("M", ("n", "n")), ("nle", "n"),
                           ("ws", (9, "m", 9)),
                           ("R_k", ("n", 3, 3)), ("p_k", ("n", 3)), ("z_k", ("n", 3)), ("p_tool_k", 3),
                           ("R_tool_k", (3, 3)), ("J_k", (6, "n"))])
(M_RP, M_PP, M_AX, M_RT, M_PT, M_MASS, M_COM, M_ICOM, M_G) = MODEL.indices(*MODEL.names)
(B_R, B_P, B_Z, B_PTOOL, B_RTOOL, B_J, B_M, B_NLE, B_WS,
 B_R_K, B_P_K, B_Z_K, B_PTOOL_K, B_RTOOL_K, B_J_K) = WORK.indices(*WORK.names)
#: rows of the dynamics scratch ``ws`` (9, m, 9)
WS_C, WS_IW, WS_W, WS_AL, WS_AP, WS_F, WS_NM, WS_TMP, WS_IO = range(9)
#: rows of ``SerialChainKernel.OFF`` (:func:`core.layout.stack_offsets` of MODEL, WORK)
ROW_MODEL, ROW_WORK = range(2)


def bind(n: int):
    """(bound MODEL, bound WORK) for a chain of ``n`` joints."""
    return MODEL.bind(n=n), WORK.bind(n=n, m=max(n, 8))

_AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0), "JointModelRZ": (0.0, 0.0, 1.0)}
# continuous (unbounded revolute) joints: Pinocchio's (cos, sin) coordinates, the suite's angle here (core.model)
_AXES.update({"JointModelRUBX": _AXES["JointModelRX"], "JointModelRUBY": _AXES["JointModelRY"],
              "JointModelRUBZ": _AXES["JointModelRZ"]})


@njit(cache=True, fastmath=False)
def _kinematics(q, Rp, pp, ax, Rt, pt, R, p, z, p_tool, R_tool):
    """World rotations R[i], joint origins p[i], world axes z[i], tool pose."""
    n = q.shape[0]
    for i in range(n):
        c = np.cos(q[i])
        s = np.sin(q[i])
        a0, a1, a2 = ax[i, 0], ax[i, 1], ax[i, 2]
        v = 1.0 - c
        # Rodrigues rotation about the local axis
        r00 = c + a0 * a0 * v
        r01 = a0 * a1 * v - a2 * s
        r02 = a0 * a2 * v + a1 * s
        r10 = a1 * a0 * v + a2 * s
        r11 = c + a1 * a1 * v
        r12 = a1 * a2 * v - a0 * s
        r20 = a2 * a0 * v - a1 * s
        r21 = a2 * a1 * v + a0 * s
        r22 = c + a2 * a2 * v
        for r in range(3):
            if i == 0:
                b0, b1, b2 = Rp[0, r, 0], Rp[0, r, 1], Rp[0, r, 2]
                p[0, r] = pp[0, r]
            else:
                # B = R[i-1] @ Rp[i]
                b0 = R[i - 1, r, 0] * Rp[i, 0, 0] + R[i - 1, r, 1] * Rp[i, 1, 0] + R[i - 1, r, 2] * Rp[i, 2, 0]
                b1 = R[i - 1, r, 0] * Rp[i, 0, 1] + R[i - 1, r, 1] * Rp[i, 1, 1] + R[i - 1, r, 2] * Rp[i, 2, 1]
                b2 = R[i - 1, r, 0] * Rp[i, 0, 2] + R[i - 1, r, 1] * Rp[i, 1, 2] + R[i - 1, r, 2] * Rp[i, 2, 2]
                p[i, r] = (p[i - 1, r] + R[i - 1, r, 0] * pp[i, 0] + R[i - 1, r, 1] * pp[i, 1]
                           + R[i - 1, r, 2] * pp[i, 2])
            R[i, r, 0] = b0 * r00 + b1 * r10 + b2 * r20
            R[i, r, 1] = b0 * r01 + b1 * r11 + b2 * r21
            R[i, r, 2] = b0 * r02 + b1 * r12 + b2 * r22
            z[i, r] = b0 * a0 + b1 * a1 + b2 * a2  # axis is invariant under its own rotation
    m = n - 1
    for r in range(3):
        p_tool[r] = p[m, r] + R[m, r, 0] * pt[0] + R[m, r, 1] * pt[1] + R[m, r, 2] * pt[2]
        for cidx in range(3):
            R_tool[r, cidx] = R[m, r, 0] * Rt[0, cidx] + R[m, r, 1] * Rt[1, cidx] + R[m, r, 2] * Rt[2, cidx]


@njit(cache=True)
def _jacobian(p, z, p_tool, J):
    n = p.shape[0]
    for i in range(n):
        dx = p_tool[0] - p[i, 0]
        dy = p_tool[1] - p[i, 1]
        dz = p_tool[2] - p[i, 2]
        J[0, i] = z[i, 1] * dz - z[i, 2] * dy
        J[1, i] = z[i, 2] * dx - z[i, 0] * dz
        J[2, i] = z[i, 0] * dy - z[i, 1] * dx
        J[3, i] = z[i, 0]
        J[4, i] = z[i, 1]
        J[5, i] = z[i, 2]


@njit(cache=True)
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def _dynamics(qd, g, mass, com, Icom, R, p, z, M, nle, ws):
    """M (CRBA, world frame) and nle (RNEA with qdd = 0) given the kinematics."""
    n = qd.shape[0]
    c = ws[WS_C]      # (n, 3) world com
    Iw = ws[WS_IW]    # (n, 3, 3) world inertia about com, flattened to 9 columns
    w = ws[WS_W]      # (n, 3) angular velocity
    al = ws[WS_AL]    # (n, 3) angular acceleration
    ap = ws[WS_AP]    # (n, 3) acceleration of joint origin
    f = ws[WS_F]      # (n, 3) force transmitted at joint i
    nm = ws[WS_NM]    # (n, 3) moment at joint i about p[i]
    tmp = ws[WS_TMP]  # scratch (>= 8 x 3)
    for i in range(n):
        for r in range(3):
            c[i, r] = p[i, r] + R[i, r, 0] * com[i, 0] + R[i, r, 1] * com[i, 1] + R[i, r, 2] * com[i, 2]
        # Iw = R Icom R^T
        for r in range(3):
            for s in range(3):
                acc = 0.0
                for a in range(3):
                    for b in range(3):
                        acc += R[i, r, a] * Icom[i, a, b] * R[i, s, b]
                Iw[i, 3 * r + s] = acc
    # ---- forward recursion (velocities, accelerations with qdd = 0, gravity as base acceleration)
    for i in range(n):
        for r in range(3):
            if i == 0:
                w[i, r] = z[i, r] * qd[i]
            else:
                w[i, r] = w[i - 1, r] + z[i, r] * qd[i]
        if i == 0:
            for r in range(3):
                al[i, r] = 0.0
                ap[i, r] = -g[r]
        else:
            # al_i = al_p + w_p x (z_i qd_i)
            tmp[0, 0] = z[i, 0] * qd[i]
            tmp[0, 1] = z[i, 1] * qd[i]
            tmp[0, 2] = z[i, 2] * qd[i]
            _cross(w[i - 1], tmp[0], tmp[1])
            # a_pi = a_pp + al_p x d + w_p x (w_p x d), d = p_i - p_p
            for r in range(3):
                tmp[2, r] = p[i, r] - p[i - 1, r]
            _cross(al[i - 1], tmp[2], tmp[3])
            _cross(w[i - 1], tmp[2], tmp[4])
            _cross(w[i - 1], tmp[4], tmp[5])
            for r in range(3):
                al[i, r] = al[i - 1, r] + tmp[1, r]
                ap[i, r] = ap[i - 1, r] + tmp[3, r] + tmp[5, r]
    # ---- backward recursion
    for i in range(n - 1, -1, -1):
        for r in range(3):
            tmp[2, r] = c[i, r] - p[i, r]  # r_c
        _cross(al[i], tmp[2], tmp[3])
        _cross(w[i], tmp[2], tmp[4])
        _cross(w[i], tmp[4], tmp[5])
        for r in range(3):
            tmp[6, r] = mass[i] * (ap[i, r] + tmp[3, r] + tmp[5, r])  # F_i
        # N_i = Iw al + w x (Iw w)
        for r in range(3):
            tmp[0, r] = Iw[i, 3 * r] * w[i, 0] + Iw[i, 3 * r + 1] * w[i, 1] + Iw[i, 3 * r + 2] * w[i, 2]
            tmp[1, r] = Iw[i, 3 * r] * al[i, 0] + Iw[i, 3 * r + 1] * al[i, 1] + Iw[i, 3 * r + 2] * al[i, 2]
        _cross(w[i], tmp[0], tmp[3])
        _cross(tmp[2], tmp[6], tmp[4])  # r_c x F
        for r in range(3):
            f[i, r] = tmp[6, r]
            nm[i, r] = tmp[1, r] + tmp[3, r] + tmp[4, r]
        if i < n - 1:
            for r in range(3):
                tmp[0, r] = p[i + 1, r] - p[i, r]
            _cross(tmp[0], f[i + 1], tmp[1])
            for r in range(3):
                f[i, r] += f[i + 1, r]
                nm[i, r] += nm[i + 1, r] + tmp[1, r]
        nle[i] = z[i, 0] * nm[i, 0] + z[i, 1] * nm[i, 1] + z[i, 2] * nm[i, 2]
    # ---- composite rigid bodies (reuse w: m*c sums, al: I about world origin diag handled below)
    mC = 0.0
    # composite first moment h = sum m c, composite inertia about world origin IO (3x3) in tmp rows
    for r in range(3):
        tmp[0, r] = 0.0  # h
    IO = ws[WS_IO]  # (1, 9) row 0
    for k in range(9):
        IO[0, k] = 0.0
    for j in range(n - 1, -1, -1):
        mj = mass[j]
        mC += mj
        for r in range(3):
            tmp[0, r] += mj * c[j, r]
        # IO += Iw + m (|c|^2 I - c c^T)
        cc = c[j, 0] * c[j, 0] + c[j, 1] * c[j, 1] + c[j, 2] * c[j, 2]
        for r in range(3):
            for s in range(3):
                IO[0, 3 * r + s] += Iw[j, 3 * r + s] - mj * c[j, r] * c[j, s]
            IO[0, 4 * r] += mj * cc
        # composite com
        for r in range(3):
            tmp[1, r] = tmp[0, r] / mC
        # I about composite com: IC = IO - mC (|cC|^2 I - cC cC^T)
        cc = tmp[1, 0] * tmp[1, 0] + tmp[1, 1] * tmp[1, 1] + tmp[1, 2] * tmp[1, 2]
        # N = IC z_j
        for r in range(3):
            acc = 0.0
            for s in range(3):
                icrs = IO[0, 3 * r + s] + mC * tmp[1, r] * tmp[1, s]
                if r == s:
                    icrs -= mC * cc
                acc += icrs * z[j, s]
            tmp[2, r] = acc
        # F = mC z_j x (cC - p_j)
        for r in range(3):
            tmp[3, r] = tmp[1, r] - p[j, r]
        _cross(z[j], tmp[3], tmp[4])
        for r in range(3):
            tmp[4, r] *= mC
        for i in range(j + 1):
            for r in range(3):
                tmp[5, r] = tmp[1, r] - p[i, r]
            _cross(tmp[5], tmp[4], tmp[6])
            v = (z[i, 0] * (tmp[2, 0] + tmp[6, 0]) + z[i, 1] * (tmp[2, 1] + tmp[6, 1])
                 + z[i, 2] * (tmp[2, 2] + tmp[6, 2]))
            M[i, j] = v
            M[j, i] = v


@njit(cache=True)
def _all_terms(q, qd, g, Rp, pp, ax, Rt, pt, mass, com, Icom, R, p, z, p_tool, R_tool, J, M, nle, ws):
    _kinematics(q, Rp, pp, ax, Rt, pt, R, p, z, p_tool, R_tool)
    _jacobian(p, z, p_tool, J)
    _dynamics(qd, g, mass, com, Icom, R, p, z, M, nle, ws)


class SerialChainKernel:
    """Preallocated buffers + compiled kernels for a revolute serial chain.

    After :meth:`terms` the attributes ``M``, ``nle``, ``p_tool``, ``R_tool`` and
    ``J`` hold the results (overwritten by the next call).  :meth:`kinematics`
    fills only the pose and Jacobian buffers of a second workspace
    (``p_tool_k``, ``R_tool_k``, ``J_k``) so the two can be used side by side
    (the hybrid controller evaluates the actual and the desired configuration).
    """

    def __init__(self, model: pin.Model, tool_frame_id: int) -> None:
        n = model.nv  # q is the suite's joint angles (continuous joints unwrapped, core.model), nv entries
        parents = list(model.parents)
        if parents != [0] + list(range(0, n)):
            raise InvalidParameter("model", model.name, "a serial chain (joint i's parent is joint i-1)")
        ax = np.zeros((n, 3))
        for i in range(1, n + 1):
            jm = model.joints[i]
            short = jm.shortname()
            if short in _AXES:
                ax[i - 1] = _AXES[short]
            elif short in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned"):
                ax[i - 1] = np.asarray(jm.extract().axis, dtype=float)
            else:
                raise InvalidParameter("model", short, "revolute joints only (RX, RY, RZ, RevoluteUnaligned and "
                                       "their continuous (unbounded) forms)")
        frame = model.frames[tool_frame_id]
        if frame.parentJoint != n:
            raise InvalidParameter("tool_frame", frame.name, "a frame attached to the last joint")
        self.n = n
        self.Rp = np.ascontiguousarray([model.jointPlacements[i].rotation for i in range(1, n + 1)], dtype=float)
        self.pp = np.ascontiguousarray([model.jointPlacements[i].translation for i in range(1, n + 1)], dtype=float)
        self.ax = ax
        self.Rt = np.ascontiguousarray(frame.placement.rotation, dtype=float)
        self.pt = np.ascontiguousarray(frame.placement.translation, dtype=float)
        self.mass = np.array([model.inertias[i].mass for i in range(1, n + 1)], dtype=float)
        self.com = np.ascontiguousarray([model.inertias[i].lever for i in range(1, n + 1)], dtype=float)
        self.Icom = np.ascontiguousarray([model.inertias[i].inertia for i in range(1, n + 1)], dtype=float)
        self.g = np.array(model.gravity.linear, dtype=float)
        # one workspace buffer B (layout WORK); every result attribute is a named view of it
        self.model_layout, self.work_layout = bind(n)
        self.MD = pack_model(self)
        self.B = self.work_layout.alloc()
        for name, view in vars(self.work_layout.views(self.B)).items():
            setattr(self, name, view)
        self.OFF = stack_offsets(self.model_layout, self.work_layout)

    def terms(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Fill M, nle, p_tool, R_tool, J at (q, qd)."""
        _terms_call(q, qd, self.MD, self.B, self.OFF)

    def kinematics(self, q: np.ndarray) -> None:
        """Fill p_tool_k, R_tool_k, J_k at q (second workspace)."""
        _kin_call(q, self.MD, self.B, self.OFF)

    def terms_unpacked(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Same as :meth:`terms` through the 20-array kernel (kept to measure the dispatch cost, core.bench)."""
        _all_terms(q, qd, self.g, self.Rp, self.pp, self.ax, self.Rt, self.pt, self.mass, self.com, self.Icom,
                   self.R, self.p, self.z, self.p_tool, self.R_tool, self.J, self.M, self.nle, self.ws)


# ---------------------------------------------------------------------------
# Packed representation for kernels that call the model inside a larger step
# (few arguments: numba's per-argument dispatch cost dominates at this size).
# Offsets come from the MODEL / WORK layouts (``om``, ``ob`` = their bound offsets).

def buffer_size(n: int) -> int:
    """Size of the workspace ``B`` (layout :data:`WORK`)."""
    return bind(n)[1].size


def pack_model(k: SerialChainKernel) -> np.ndarray:
    """All constant model arrays of ``k`` in one flat float64 array (layout :data:`MODEL`)."""
    bm = MODEL.bind(n=k.n)
    MD = bm.alloc()
    v = bm.views(MD)
    for name in MODEL.names:
        getattr(v, name)[...] = getattr(k, name)
    return MD


@njit(cache=True)
def model_views(MD, om, n):
    """Named model arrays of ``MD`` (layout :data:`MODEL`, bound offsets ``om``)."""
    return (field3(MD, om, M_RP, n, 3, 3), field2(MD, om, M_PP, n, 3), field2(MD, om, M_AX, n, 3),
            field2(MD, om, M_RT, 3, 3), field(MD, om, M_PT), field(MD, om, M_MASS), field2(MD, om, M_COM, n, 3),
            field3(MD, om, M_ICOM, n, 3, 3), field(MD, om, M_G))


@njit(cache=True)
def terms_packed(q, qd, MD, B, om, ob):
    """Kinematics, Jacobian, M and nle at (q, qd) into the first workspace of ``B``."""
    n = q.shape[0]
    Rp, pp, ax, Rt0, pt0, mass, com, Icom, g = model_views(MD, om, n)
    R = field3(B, ob, B_R, n, 3, 3)
    p = field2(B, ob, B_P, n, 3)
    z = field2(B, ob, B_Z, n, 3)
    p_tool = field(B, ob, B_PTOOL)
    R_tool = field2(B, ob, B_RTOOL, 3, 3)
    J = field2(B, ob, B_J, 6, n)
    _kinematics(q, Rp, pp, ax, Rt0, pt0, R, p, z, p_tool, R_tool)
    _jacobian(p, z, p_tool, J)
    M = field2(B, ob, B_M, n, n)
    nle = field(B, ob, B_NLE)
    ws = field3(B, ob, B_WS, 9, max(n, 8), 9)
    _dynamics(qd, g, mass, com, Icom, R, p, z, M, nle, ws)


@njit(cache=True)
def kin_packed(q, MD, B, om, ob):
    """Tool pose and Jacobian at q into the second workspace of ``B``."""
    n = q.shape[0]
    Rp, pp, ax, Rt0, pt0, mass, com, Icom, g = model_views(MD, om, n)
    R = field3(B, ob, B_R_K, n, 3, 3)
    p = field2(B, ob, B_P_K, n, 3)
    z = field2(B, ob, B_Z_K, n, 3)
    p_tool = field(B, ob, B_PTOOL_K)
    R_tool = field2(B, ob, B_RTOOL_K, 3, 3)
    J = field2(B, ob, B_J_K, 6, n)
    _kinematics(q, Rp, pp, ax, Rt0, pt0, R, p, z, p_tool, R_tool)
    _jacobian(p, z, p_tool, J)


@njit(cache=True)
def _terms_call(q, qd, MD, B, OFF):
    terms_packed(q, qd, MD, B, OFF[ROW_MODEL], OFF[ROW_WORK])


@njit(cache=True)
def _kin_call(q, MD, B, OFF):
    kin_packed(q, MD, B, OFF[ROW_MODEL], OFF[ROW_WORK])


def packed_views(B: np.ndarray, n: int) -> dict:
    """Named numpy views of a workspace buffer (for Python-side reading and tests)."""
    return vars(bind(n)[1].views(B))
