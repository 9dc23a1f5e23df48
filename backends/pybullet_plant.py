"""PyBullet plant adapter (Featherstone ``btMultiBody``, torque control at a fixed step).

Normalisations applied after loading the URDF with PyBullet's own loader (see
docs/backends/pybullet.md for the measurements behind each one):

* private ``DIRECT`` physics client per plant; every call passes ``physicsClientId``;
* ``loadURDF(..., useFixedBase=True, flags=URDF_USE_INERTIA_FROM_FILE | URDF_IGNORE_VISUAL_SHAPES)``:
  masses, centres of mass and inertias exactly as in the file (PyBullet otherwise
  recomputes inertias from the collision shapes), root welded to the world,
  visual meshes not loaded (a ``DIRECT`` client never draws them); the parent
  directory of every ``package://`` package is added to the search path so that
  collision meshes resolve;
* joints are mapped to Pinocchio's order **by name**, never with
  ``URDF_MAINTAIN_LINK_ORDER``: that flag corrupts PyBullet's heap (segfault,
  ``malloc(): unaligned tcache chunk``) on URDFs with a massless ``world`` root
  and zero-mass frame links, such as the ROS UR5/UR10 descriptions.  M(q) and
  inverse dynamics are permuted from PyBullet's DOF order;
* linear / angular damping (default 0.04) and joint damping set to 0 on every link;
* the maximal joint velocity (``btMultiBody::m_maxCoordinateVelocity``, default
  100 rad/s, a silent clamp) raised to ``1e6`` rad/s (divergence is detected by
  ``Plant.qd_max`` instead);
* the default velocity motors (created by the loader with the URDF effort as max
  force) switched off with ``VELOCITY_CONTROL, forces=0``: no force clamp;
* joint limits: ``joint_limits=False`` (default) widens them to +-1e30 and sets the
  limit force to 0 so that all engines agree; ``True`` keeps PyBullet's limit
  constraints from the URDF;
* ``setPhysicsEngineParameter(fixedTimeStep=dt, numSubSteps=0,
  deterministicOverlappingPairs=1)``: exactly one semi-implicit Euler step per
  ``step()`` (``qd += dt qdd; q += dt qd``, like the reference plant).

Model terms come from PyBullet's own inverse-dynamics library
(``calculateMassMatrix``, ``calculateInverseDynamics``), which works on a
separate ``btInverseDynamics::MultiBodyTree``: the simulation state is not
touched by these queries (tested), so no save/restore is needed around them.
"""
from __future__ import annotations

import weakref
from pathlib import Path

import numpy as np
import pybullet as pb

from backends._profiles import resolve as resolve_profile
from backends.base import Plant
from core._urdf import package_dirs
from core._validate import check_int
from core.errors import InvalidParameter
from core.plant_models import FrictionParams

__all__ = ["PyBulletPlant"]

_REVOLUTE = (pb.JOINT_REVOLUTE, pb.JOINT_PRISMATIC)
_MAX_JOINT_VELOCITY = 1.0e6  # rad/s (or 10 qd_max): far above qd_max, the engine clamp never acts
_NO_LIMIT = 1.0e30


def _disconnect(cid: int) -> None:
    try:
        if pb.isConnected(physicsClientId=cid):
            pb.disconnect(physicsClientId=cid)
    except Exception:  # pragma: no cover - interpreter shutdown
        pass


def _remove_state(cid: int, sid: int) -> None:
    try:
        if pb.isConnected(physicsClientId=cid):
            pb.removeState(sid, physicsClientId=cid)
    except Exception:  # pragma: no cover - interpreter shutdown
        pass


class _Snapshot:
    """An in-memory ``saveState`` of the world (PyBullet serialises the whole dynamics world).

    The engine state is freed when the snapshot object is garbage collected.
    """

    __slots__ = ("cid", "sid", "fresh", "__weakref__")

    def __init__(self, cid: int, sid: int, fresh: bool) -> None:
        self.cid, self.sid, self.fresh = cid, sid, fresh
        weakref.finalize(self, _remove_state, cid, sid)


class PyBulletPlant(Plant):
    """PyBullet plant: PyBullet's Featherstone multibody, torque control, semi-implicit Euler at ``dt``.

    Engine options
    --------------
    joint_limits : bool
        Enforce the URDF joint limits with PyBullet's limit constraints (default
        ``False``: not enforced, so that every engine agrees).
    native_friction : bool
        ``False`` (default): friction (2) is applied by :class:`Plant` as a joint
        torque, identical on every engine.  ``True``: the given ``friction`` is
        mapped onto PyBullet's own joint dynamics instead: ``f_v`` -> ``jointDamping``
        (applied by PyBullet as ``-f_v qd`` with the velocity at the start of the
        step, same as the base class) and ``f_c + f_o`` -> the max force of a
        zero-velocity motor (a constraint: true stiction, not the ``tanh`` of (2));
        ``self.friction`` is then zero and ``self.engine_friction`` holds the
        parameters.
    solver_iterations : int
        PGS iterations of PyBullet's constraint solver (contacts, limits, motors), default 50.
    profile : str
        ``"normalised"`` (default), ``"native"`` or ``"defaults"`` (see :mod:`backends._profiles`);
        ``"defaults"`` keeps PyBullet's loader (inertia recomputed from the collision
        shapes), link damping, joint damping from the URDF, the 100 rad/s velocity
        clamp, URDF joint limits and robot-workpiece collisions; only the timestep,
        gravity and the velocity motors (off, as torque control needs) are set.
    """

    name = "pybullet"
    native_contact_supported = True

    @classmethod
    def check_options(cls, **options) -> None:
        """PyBullet's own options (and the profile's and the base options); ``make()`` runs the same checks."""
        o = options
        if o.get("joint_limits") is not None and not isinstance(o["joint_limits"], bool):
            raise InvalidParameter("joint_limits", o["joint_limits"], "None, True or False")
        if "solver_iterations" in o:
            check_int("solver_iterations", o["solver_iterations"], 1, 10000)
        if "profile" in o or "native_friction" in o:
            resolve_profile(o.get("profile", "normalised"), None, o.get("native_friction"))
        super().check_options(**o)

    def __init__(self, robot=None, dt: float = 1e-3, contact=None, *, friction=None, sensor=None,
                 qd_max: float = 100.0, gravity=(0.0, 0.0, -9.81), joint_limits: bool | None = None,
                 native_friction: bool | None = None, solver_iterations: int = 50, tool_frame: str | None = None,
                 profile: str = "normalised") -> None:
        self.check_options(joint_limits=joint_limits, solver_iterations=solver_iterations)
        profile, contact, native_friction = resolve_profile(profile, contact, native_friction)
        self.profile = profile
        if joint_limits is None:
            joint_limits = profile == "defaults"
        solver_iterations = int(solver_iterations)
        super().__init__(robot, dt, contact, friction=None if native_friction else friction, sensor=sensor,
                         qd_max=qd_max, gravity=gravity, tool_frame=tool_frame)
        if native_friction:
            if friction is None:
                friction = FrictionParams.none(self.dof)
            if not isinstance(friction, FrictionParams) or friction.dof != self.dof:
                raise InvalidParameter("friction", friction, f"a core.plant_models.FrictionParams with dof={self.dof}")
        self.engine_friction = friction if native_friction else FrictionParams.none(self.dof)
        self.joint_limits = joint_limits
        self.native_friction = native_friction
        self.solver_iterations = solver_iterations
        self._cid = -1
        self._cid = cid = pb.connect(pb.DIRECT)
        if cid < 0:  # pragma: no cover
            raise RuntimeError("pybullet.connect(DIRECT) failed")
        self._finalizer = weakref.finalize(self, _disconnect, cid)
        try:
            self._build()
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------ building
    def _build(self) -> None:
        cid = self._cid
        defaults = self.profile == "defaults"
        if defaults:
            pb.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSolverIterations=self.solver_iterations,
                                         physicsClientId=cid)
        else:
            pb.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSubSteps=0,
                                         numSolverIterations=self.solver_iterations,
                                         deterministicOverlappingPairs=1, contactSlop=0.0, physicsClientId=cid)
        pb.setGravity(*(float(x) for x in self.gravity_vector), physicsClientId=cid)
        for d in sorted({str(Path(v).parent) for v in package_dirs(self.urdf_path).values()}):
            pb.setAdditionalSearchPath(d, physicsClientId=cid)
        flags = pb.URDF_IGNORE_VISUAL_SHAPES  # never URDF_MAINTAIN_LINK_ORDER
        if not defaults:
            flags |= pb.URDF_USE_INERTIA_FROM_FILE
        from backends._meshes import check_meshes

        check_meshes(self.urdf_path, visual=False)  # a missing mesh is named, not a pybullet.error
        rid = pb.loadURDF(self.urdf_path, useFixedBase=True, flags=flags, physicsClientId=cid)
        if rid < 0:  # pragma: no cover
            raise InvalidParameter("robot", self.urdf_path, "a URDF PyBullet can load")
        self._rid = rid
        nj = pb.getNumJoints(rid, physicsClientId=cid)
        by_name: dict[str, int] = {}
        self._link_index: dict[str, int] = {}
        for j in range(nj):
            info = pb.getJointInfo(rid, j, physicsClientId=cid)
            self._link_index[info[12].decode()] = j
            if info[2] in _REVOLUTE:
                by_name[info[1].decode()] = j
        missing = [n for n in self.model.joint_names if n not in by_name]
        if missing or len(by_name) != self.dof:
            raise InvalidParameter("robot", self.urdf_path,
                                   "a URDF whose movable joints PyBullet and Pinocchio agree on",
                                   f"pinocchio {self.model.joint_names}, pybullet {sorted(by_name)}")
        self._jidx = [by_name[n] for n in self.model.joint_names]
        # PyBullet's model-term queries use its DOF order (movable joints by joint index):
        # Pinocchio joint i is PyBullet DOF self._perm[i]
        order = sorted(self._jidx)
        self._perm = np.array([order.index(j) for j in self._jidx], dtype=int)
        self._identity = bool(np.all(self._perm == np.arange(self.dof)))
        # ---- normalisation: no damping, no velocity clamp, no sleeping
        vmax = max(_MAX_JOINT_VELOCITY, 10.0 * self.qd_max)
        for link in range(-1, nj if not defaults else -1):
            pb.changeDynamics(rid, link, linearDamping=0.0, angularDamping=0.0,
                              activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=cid)
            if link >= 0:
                pb.changeDynamics(rid, link, jointDamping=0.0, maxJointVelocity=vmax, physicsClientId=cid)
        if not self.joint_limits:
            for j in self._jidx:
                pb.changeDynamics(rid, j, jointLowerLimit=-_NO_LIMIT, jointUpperLimit=_NO_LIMIT, jointLimitForce=0.0,
                                  physicsClientId=cid)
        # ---- velocity motors off (or: native Coulomb friction) and native viscous friction
        ef = self.engine_friction
        motor_force = (ef.f_c + ef.f_o).tolist()
        pb.setJointMotorControlArray(rid, self._jidx, pb.VELOCITY_CONTROL, targetVelocities=[0.0] * self.dof,
                                     forces=motor_force, physicsClientId=cid)
        if not (defaults and self.native_friction and not np.any(ef.f_v)):  # defaults: the URDF's joint damping
            for j, fv in zip(self._jidx, ef.f_v.tolist()):
                pb.changeDynamics(rid, j, jointDamping=fv, physicsClientId=cid)
        # ---- native contact: a static plane workpiece
        self._plane = -1
        self._tool_link = -1
        if self.contact is not None and self.contact.mode == "native":
            self._build_native_contact()
        self._q = np.zeros(self.dof)
        self._qd = np.zeros(self.dof)
        self._zero_f = np.zeros(3)
        self._fresh = True  # no solver step since the last reset: contact force is not yet defined
        self._base_state = pb.saveState(physicsClientId=cid)
        self._read_state()

    def _build_native_contact(self) -> None:
        from core.force.contact import Plane

        c, cid, rid = self.contact, self._cid, self._rid
        surf = c.surface
        if not isinstance(surf, Plane):
            raise InvalidParameter("contact", type(surf).__name__,
                                   "a core.force.contact.Plane or InclinedPlane surface (mode='native' on pybullet)")
        tool = self.model.tool_frame
        if tool not in self._link_index:
            raise InvalidParameter("contact", tool, "a tool frame that is a URDF link (PyBullet collides links)")
        self._tool_link = tl = self._link_index[tool]
        if not pb.getCollisionShapeData(rid, tl, physicsClientId=cid):
            raise InvalidParameter("contact", tool, "a tool link with a collision shape")
        n_in = np.array(surf.normal(surf.point), dtype=float)  # into the material
        shape = pb.createCollisionShape(pb.GEOM_PLANE, planeNormal=(-n_in).tolist(), physicsClientId=cid)
        self._plane = pl = pb.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape,
                                              basePosition=[float(x) for x in surf.point], physicsClientId=cid)
        self._n_in = n_in
        # Series combination in Bullet: k = 1/(1/k0 + 1/k1), b = b0 + b1 -> put 2 k_e and b_e/2 on each side.
        for body, link in ((pl, -1), (rid, tl)):
            pb.changeDynamics(body, link, contactStiffness=2.0 * c.k_e, contactDamping=0.5 * c.b_e,
                              lateralFriction=0.0, spinningFriction=0.0, rollingFriction=0.0, restitution=0.0,
                              physicsClientId=cid)
        # only the tool touches the workpiece (an infinite plane would otherwise cut through the arm)
        for link in range(-1, pb.getNumJoints(rid, physicsClientId=cid)):
            if link != tl:
                pb.setCollisionFilterPair(rid, pl, link, -1, 0, physicsClientId=cid)

    def _engine_set_contact(self, contact) -> None:
        """A moved (same normal) or stiffened native workpiece: plane position, contact stiffness and damping."""
        from backends._contact_change import same_plane_point

        p = same_plane_point(self.contact, contact)
        cid = self._cid
        pb.resetBasePositionAndOrientation(self._plane, [float(x) for x in p], [0.0, 0.0, 0.0, 1.0],
                                           physicsClientId=cid)
        for body, link in ((self._plane, -1), (self._rid, self._tool_link)):
            pb.changeDynamics(body, link, contactStiffness=2.0 * contact.k_e, contactDamping=0.5 * contact.b_e,
                              physicsClientId=cid)

    # ------------------------------------------------------------ engine hooks
    def _read_state(self) -> None:
        q, qd = self._q, self._qd
        for i, s in enumerate(pb.getJointStates(self._rid, self._jidx, physicsClientId=self._cid)):
            q[i] = s[0]  # position
            qd[i] = s[1]  # velocity

    def _engine_reset(self, q, qd) -> None:
        cid, rid = self._cid, self._rid
        pb.restoreState(self._base_state, physicsClientId=cid)  # drops contact manifolds / warm starts
        for j, qi, qdi in zip(self._jidx, q.tolist(), qd.tolist()):
            pb.resetJointState(rid, j, qi, qdi, physicsClientId=cid)
        self._fresh = True
        self._read_state()

    def _engine_step(self, tau_total) -> None:
        cid = self._cid
        pb.setJointMotorControlArray(self._rid, self._jidx, pb.TORQUE_CONTROL, forces=tau_total.tolist(),
                                     physicsClientId=cid)
        pb.stepSimulation(physicsClientId=cid)
        self._fresh = False
        self._read_state()

    def _engine_q_qd(self):
        return self._q, self._qd

    def _to_pb(self, v) -> list:
        if self._identity:
            return v.tolist()
        out = np.empty(self.dof)
        out[self._perm] = v
        return out.tolist()

    def _engine_mass_matrix(self, q):
        M = np.array(pb.calculateMassMatrix(self._rid, self._to_pb(q), physicsClientId=self._cid))
        return M if self._identity else M[np.ix_(self._perm, self._perm)]

    def _engine_gravity(self, q):
        z = [0.0] * self.dof
        g = np.array(pb.calculateInverseDynamics(self._rid, self._to_pb(q), z, z, physicsClientId=self._cid))
        return g if self._identity else g[self._perm]

    def _engine_inverse_dynamics(self, q, qd, qdd):
        tau = np.array(pb.calculateInverseDynamics(self._rid, self._to_pb(q), self._to_pb(qd), self._to_pb(qdd),
                                                   physicsClientId=self._cid))
        return tau if self._identity else tau[self._perm]

    def raw_step(self, tau_total) -> None:
        """The engine's own calls alone (for ``backends.bench``): set the torques, ``stepSimulation``."""
        pb.setJointMotorControlArray(self._rid, self._jidx, pb.TORQUE_CONTROL, forces=tau_total.tolist(),
                                     physicsClientId=self._cid)
        pb.stepSimulation(physicsClientId=self._cid)

    def _engine_snapshot(self):
        return _Snapshot(self._cid, pb.saveState(physicsClientId=self._cid), self._fresh)

    def _engine_restore(self, snap) -> None:
        if not isinstance(snap, _Snapshot) or snap.cid != self._cid:
            raise InvalidParameter("snap", snap, "a snapshot taken from this PyBulletPlant")
        pb.restoreState(snap.sid, physicsClientId=self._cid)
        self._fresh = snap.fresh
        self._read_state()

    def _engine_contact_force(self):
        """Force the tool exerts on the workpiece, from PyBullet's contact solver (normal + friction impulses / dt)."""
        if self._fresh:
            return self._zero_f
        f = np.zeros(3)
        for cp in pb.getContactPoints(self._rid, self._plane, self._tool_link, -1, physicsClientId=self._cid):
            # cp[7]: normal on B (the plane) pointing towards A (the tool): the force ON the tool is +normalForce * n
            f -= cp[9] * np.asarray(cp[7])
            f -= cp[10] * np.asarray(cp[11])
            f -= cp[12] * np.asarray(cp[13])
        return f

    # ------------------------------------------------------------ misc
    def engine_settings(self) -> dict:
        """The engine settings in force (read back from PyBullet)."""
        cid, rid = self._cid, self._rid
        out = {"profile": self.profile, "integrator": "semi-implicit Euler (btMultiBody)"}
        out.update({k: v for k, v in pb.getPhysicsEngineParameters(physicsClientId=cid).items()
                    if not isinstance(v, (list, tuple))})
        dyn = [pb.getDynamicsInfo(rid, j, physicsClientId=cid) for j in self._jidx]
        out["joint_damping"] = [pb.getJointInfo(rid, j, physicsClientId=cid)[6] for j in self._jidx]
        out["local_inertia_diagonal"] = [list(d[2]) for d in dyn]
        out["inertia_from_file"] = self.profile != "defaults"
        # PyBullet has no getter for these: the values set (or PyBullet's documented defaults)
        defaults = self.profile == "defaults"
        out["link_linear_angular_damping"] = 0.04 if defaults else 0.0
        out["max_joint_velocity"] = 100.0 if defaults else max(_MAX_JOINT_VELOCITY, 10.0 * self.qd_max)
        out["joint_limits_enforced"] = self.joint_limits
        out["velocity_motors"] = "off (max force f_c + f_o: native Coulomb)" if self.native_friction else "off"
        return out

    def versions(self) -> dict:
        from importlib.metadata import version

        return {"pybullet": version("pybullet")}

    def close(self) -> None:
        fin = getattr(self, "_finalizer", None)
        if fin is not None:
            fin()

    def __del__(self) -> None:
        self.close()
