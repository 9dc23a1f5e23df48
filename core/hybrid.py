"""Hybrid force/position composition (Fig. 1, eq. (4)) for the 6-DOF arm.

Default reading (``mode="admittance"``, docs/RECONSTRUCTION.md §2, the
"position-based hybrid" of docs/EQUATIONS.md):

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
5. all joints driven by a DOB joint law: DOB-NFTSMC (25) by default
   (:mod:`core.position.joint_law`: also DOB-SMC, DOB-PID);
6. on an arm with more than 6 joints, a null-space posture task (ours, not the paper's; off for
   n <= 6, so a 6-joint arm's step is unchanged): the IK update and ``qd_d`` get
   ``k_ns (I - J^+ J)(q_pf - q_d)`` with ``J^+`` the same DLS inverse and ``k_ns = NULLSPACE_GAIN`` (1/s) unless
   ``nullspace_gain=`` says otherwise (:func:`core._hybrid_kernel.posture_rate`).  The target ``q_pf`` starts
   at the start pose and goes to ``q_post`` at the same rate (``q_pf' = k_ns (q_post - q_pf)``), so the
   null-space motion is critically damped and starts from rest (a posture step would put a velocity step
   in ``qd_d``).  ``q_post`` is, by default, the configuration the redundancy is used for: the rule of
   :mod:`core.robot_nullspace`, computed from the model at ``reset``, descends the tool's predicted
   deflection under the nominal contact wrench (``|P J Y^-1 J^T w|``, the position-controlled directions
   ``P``, the DOB gain ``Y``) along the start pose's self-motion manifold, at most ``MAX_ARC`` = 1 rad and
   0.15 rad inside the joint limits; ``posture=`` sets ``q_post`` instead (the start pose: a task that
   holds it; docs/ROBOT.md, "n > 6", gives the measurements).

The task (path, surface, force schedule) is described in :mod:`core.task`.
The force law is any :class:`core.force.law.ForceLaw`, the joint law any
:class:`core.position.joint_law.JointLaw`.  With the built-in laws the whole step
runs in one cached numba kernel (:func:`core._hybrid_kernel.fused_step`, model
terms included through :mod:`core._rbd`); with any other law the compiled stages
and the laws' compiled steps are called one after the other from Python
(same arithmetic, about 2-3 us more per step: ``python -m core.bench``).

``mode="joint_literal"`` is the literal reading of (4): ``tau = S tau_p + (I - S) tau_f``
with ``S`` applied to *joint* torques, ``tau_p`` the DOB-NFTSMC torque tracking the
path-only IK, and ``tau_f = J^T n f_cmd + G`` for joint 3 with
``f_cmd = f_d + k_f (f_d - f_n)`` (Raibert-Craig style force command).  It is
provided to show what the paper's formula does when taken at its word.
"""
from __future__ import annotations

import numpy as np

from core import _hybrid_kernel as K
from core._hybrid_kernel import (  # noqa: F401  (re-exported: layouts and helpers of the hybrid step)
    FUSED_JOINT_LAWS,
    H_DT,
    H_FD,
    H_FIRST,
    H_FN,
    H_LAM,
    H_TAUF,
    H_TPREV,
    H_XC,
    H_XDM,
    H_XM,
    HYBRID,
    TASK,
    bind_task,
    dls_solve,
)
from core._linalg import log3
from core._rbd import SerialChainKernel, pack_model
from core._rbd import bind as bind_rbd
from core._validate import as_float, state_vector
from core.errors import InvalidParameter, InvalidShape, SimulationDiverged
from core.force.law import H_BD, H_KD, H_KH, H_TH, H_XD, check_law
from core.force.registry import entry_of
from core.layout import stack_offsets
from core.model import RobotModel
from core.params import DOBParams
from core.position._kernels import W_TAU, W_TAU_PREV, controller_step
from core.position.joint_law import JointLaw, make_joint_law
from core.robot_nullspace import compliance_posture
from core.task import CubicPath, GrindingTask, _frame_eval, tool_orientation

__all__ = ["CubicPath", "GrindingTask", "HybridController", "SELECTION", "tool_orientation", "NULLSPACE_GAIN"]

#: k_ns (1/s) of the null-space posture task on arms with more than 6 joints (step 6 of the module doc)
NULLSPACE_GAIN = 2.0

SELECTION = np.diag([1.0, 1.0, 0.0, 1.0, 1.0, 1.0])  # S of (4), task frame [t1 t2 n r1 r2 r3]

_log3 = log3  # former private names, kept for callers
_dls_solve = dls_solve

_FUSED_JOINT = {"nftsmc": controller_step, "smc": K.smc_step, "pid": K.pid_step}

_STATUS = {1: "force loop produced a non-finite command", 2: "DOB: M + dt*Y not positive definite",
           3: "non-finite joint torque"}


class HybridController:
    """Force law along the normal + DOB joint law on all joints (JointController protocol).

    Parameters
    ----------
    model : RobotModel (a revolute serial chain; the compiled kernel is built from it)
    task : GrindingTask
    force_controller : any :class:`core.force.law.ForceLaw` built for the control step, e.g.
        ``make_force_controller("basic" | "aic" | "avic", dt)``.  Its state buffer is advanced in
        place by this controller's step (it is the law's state, not a copy).
    nftsmc : the joint law: an :class:`NFTSMCParams` (the paper's DOB-NFTSMC), an
        :class:`SMCParams` or :class:`PIDParams` (baselines), or a :class:`JointLaw` instance
        (then ``dob`` must be the law's own DOBParams)
    dob : DOBParams (dof 6)
    dt : control step (s), must equal the plant's step
    mode : ``"admittance"`` (default) or ``"joint_literal"`` (see the module docstring)
    ik_damping : DLS damping lambda (m)
    qdd_filter_tau : time constant (s) of the low-pass on the differentiated ``qd_d``
    k_f : force gain of the ``joint_literal`` mode (m/N)
    nullspace_gain : k_ns (1/s) of the null-space posture task; None: ``NULLSPACE_GAIN`` on an arm with
        more than 6 joints, 0 (off) otherwise; must be 0 for n <= 6 (no null space)
    posture : the null-space task's joint configuration ``q_post`` (dof); None: the rule of
        :mod:`core.robot_nullspace` from the configuration at ``reset`` (step 6 of the module doc)
    """

    signal_names = ("f_n", "f_d", "x_m", "x_c", "x_d", "K_d", "B_d", "k_e_hat", "x_e_hat",
                    "e1", "e2", "e3", "e4", "e5", "e6", "xi1", "xi2", "xi3", "xi4", "xi5", "xi6")
    _SIG_E = signal_names.index("e1")
    _SIG_XI = signal_names.index("xi1")

    def __init__(self, model: RobotModel, task: GrindingTask, force_controller, nftsmc,
                 dob: DOBParams, *, dt: float = 1e-3, mode: str = "admittance", ik_damping: float = 1e-3,
                 qdd_filter_tau: float = 0.005, k_f: float = 0.5, nullspace_gain: float | None = None,
                 posture=None) -> None:
        if not isinstance(model, RobotModel):
            raise InvalidParameter("model", model, "a core.model.RobotModel")
        if model.dof < 6:
            raise InvalidParameter("model", model, "an arm with at least 6 joints (the task is a full 6-D tool pose: "
                                   "3 positions and 3 rotations)", f"{model.dof} joints")
        if not isinstance(task, GrindingTask):
            raise InvalidParameter("task", task, "a core.hybrid.GrindingTask")
        if not isinstance(dob, DOBParams) or dob.dof != model.dof:
            raise InvalidParameter("dob", dob, f"a DOBParams with dof={model.dof}")
        if isinstance(nftsmc, JointLaw):
            law = nftsmc
            if law.dob is not dob:
                raise InvalidParameter("dob", dob, "the JointLaw's own DOBParams")
        else:
            law = make_joint_law(nftsmc, dob)
        if law.dof != model.dof:
            raise InvalidParameter("nftsmc", nftsmc, f"joint-law parameters with dof={model.dof}")
        check_law(force_controller)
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
        self.nullspace_gain = (NULLSPACE_GAIN if model.dof > 6 else 0.0) if nullspace_gain is None else \
            as_float("nullspace_gain", nullspace_gain)
        if self.nullspace_gain < 0 or (model.dof <= 6 and self.nullspace_gain != 0):
            raise InvalidParameter("nullspace_gain", nullspace_gain, "k_ns >= 0 on an arm with more than 6 joints, "
                                   f"0 on a {model.dof}-joint arm (no null space)")
        self.model, self.task, self.force_controller = model, task, force_controller
        self.joint_law, self.dob_params, self.mode = law, dob, mode
        self.nftsmc = law.params
        self.dof = n = model.dof
        if n != 6:  # the joint signals e1..en, xi1..xin (the class attribute is the 6-joint arm's)
            self.signal_names = self.signal_names[:self._SIG_E] + tuple(f"e{j + 1}" for j in range(n)) + \
                tuple(f"xi{j + 1}" for j in range(n))
            self._SIG_XI = self._SIG_E + n
        self._kernel = SerialChainKernel(model.model, model.tool_id)
        self._MD = pack_model(self._kernel)
        bm, bw = bind_rbd(n)
        self._B = bw.alloc()
        self._TK, bt = bind_task(task)
        bh = HYBRID.bind(n=n)
        self._HS = bh.alloc()
        self._OFF = stack_offsets(bm, bw, bh, bt)
        hv = bh.views(self._HS)
        wv = bw.views(self._B)
        self._M, self._nle = wv.M, wv.nle
        self._W, self._C = law.W, law.C
        self.q_d, self.qd_d, self.qdd_d = hv.q_d, hv.qd_d, hv.qdd_d
        self.q_post, self.q_pf = hv.q_post, hv.q_pf
        self._posture = None if posture is None else state_vector("posture", posture, n, finite=True).copy()
        self.last_tau = law.tau
        self.last_xi_hat = law.xi_hat
        self._last_q = np.zeros(n)
        # fused (one cached kernel) for a registered force law and a built-in joint law, else staged
        entry = entry_of(force_controller)
        fused = (entry is not None and law.kind in FUSED_JOINT_LAWS
                 and type(law).compiled_step is _FUSED_JOINT.get(law.kind))
        self.fused = bool(fused)
        self._fused_step = K.fused_step(entry) if fused else None
        #: the registered force law's entry when fused (core.compiled_loop.closed_loop_for takes it)
        self.force_law_entry = entry if fused else None
        self._law_ids = (FUSED_JOINT_LAWS.index(law.kind) if fused else -1, law.code)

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
        self._HS[K.H_JLAW], self._HS[K.H_JCODE] = self._law_ids
        self._HS[K.H_NSK] = self.nullspace_gain
        self.joint_law.reset(qd)  # xi_hat(0) = 0
        p, _ = self.model.fk(q)
        J = self.model.jacobian(q)
        nrm = np.zeros(3)
        d = _frame_eval(self.task.frame_table(), float(t), nrm)
        x_m = self.task.x_e_nominal + d + float(nrm @ (p - self.task.path(float(t))[0]))
        self.force_controller.reset(x_m, float(nrm @ (J[:3] @ qd)))
        # the desired configuration starts at the measured one (the standoff pose)
        self.q_d[:] = q
        if self.nullspace_gain > 0.0:  # n > 6 only (refused on n <= 6): step 6 of the module doc
            self.q_post[:] = compliance_posture(self.model, q, nrm, self.dob_params.Y) if \
                self._posture is None else self._posture
            self.q_pf[:] = q  # the task's target starts at the start pose
        else:  # not read (the task is off)
            self.q_post[:] = q if self._posture is None else self._posture

    def __call__(self, t: float, q, qd, wrench, out: np.ndarray) -> np.ndarray:
        self._last_q[:] = q
        if self.mode == "joint_literal":
            return self._literal(t, q, qd, wrench, out)
        if self.fused:
            st = self._fused_step(float(t), q, qd, wrench, self._MD, self._B, self._TK, self._HS, self._OFF,
                                  self.force_controller.buffer, self._W, self._C)
        else:
            st = self._staged(float(t), q, qd, wrench)
        if st:
            raise SimulationDiverged(_STATUS.get(st, "hybrid step failed"), t)
        out[:] = self.last_tau
        return out

    def _staged(self, t, q, qd, wrench) -> int:
        """The same step as the fused one (:func:`core._hybrid_kernel.fused_step`), stage by stage (any laws)."""
        HS = self._HS
        K.measure(t, q, qd, wrench, self._MD, self._B, self._TK, HS, self._OFF)
        x_c = type(self.force_controller).compiled_step(self.force_controller.buffer, HS[K.H_FN], HS[K.H_XM],
                                                        HS[K.H_XDM], HS[K.H_FD])
        if x_c != x_c:
            return 1
        dt_obs = K.command(t, q, x_c, self._MD, self._B, self._TK, HS, self._OFF, self._W)
        law = self.joint_law
        if not type(law).compiled_step(self._W, self._C, q, qd, self.q_d, self.qd_d, self.qdd_d, self._M,
                                       self._nle, dt_obs, law.code):
            return 2
        return 0 if K.torque_finite(self._W, self.dof) else 3

    def signals(self, out: np.ndarray) -> None:
        HS, n = self._HS, self.dof
        fb = self.force_controller.buffer  # the law's state header (core.force.law.HEADER), read in place
        out[0] = HS[H_FN]
        out[1] = HS[H_FD]
        out[2] = HS[H_XM]
        out[3] = HS[H_XC]
        out[4] = fb[H_XD]
        out[5] = fb[H_KD]
        out[6] = fb[H_BD]
        out[7] = fb[H_KH]
        out[8] = fb[H_TH] / fb[H_KH]
        out[self._SIG_E:self._SIG_E + n] = self._last_q - self.q_d
        out[self._SIG_XI:self._SIG_XI + n] = self.last_xi_hat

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
        law = self.joint_law
        type(law).compiled_step(W, self._C, q, qd, self.q_d, self.qd_d, self.qdd_d, M, nle, dt_obs, law.code)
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
