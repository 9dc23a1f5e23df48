"""DART (dartpy) plant adapter.

Loading and normalisation (see docs/backends/dart.md):

* the URDF is parsed by ``dartpy.utils.DartLoader`` from its absolute path with
  ``Options.mDefaultRootJointType = FIXED`` (otherwise DART gives the root link a
  6-DOF ``FreeJoint``) and every ``package://`` package of the file registered
  with ``addPackageDirectory`` (found by :func:`core._urdf.package_dirs`; DART
  loads the meshes); inertias are taken from the file (DART never recomputes
  them from geometry);
* every DOF: damping, spring stiffness, Coulomb friction set to 0 and force
  limits set to +-inf (DART does not clamp ``setForces`` anyway; the infinite
  limits make sure no constraint ever uses the URDF effort limits);
* position limits are not enforced (DART's default) unless ``joint_limits=True``;
* the world's deactivation ("sleeping") is switched off: DART 6.20 enables it by
  default and would freeze a slowly moving arm;
* integration: ``World.step`` is semi-implicit Euler (``qd += dt qdd`` then
  ``q += dt qd``), the reference plant's scheme; the torque is set with
  ``Skeleton.setForces`` before each step and cleared by DART after it.

Native contact (``Contact(mode='native')``, planes only): the workpiece is a DART
skeleton of its own, a box whose top face is the plane, mounted on a prismatic
joint along the plane normal with DART's (implicit) joint spring ``k_e`` and
damper ``b_e``; the tool-tip collision sphere of the URDF touches it through
DART's rigid LCP contact.  The series rigid contact + joint spring gives the
requested stiffness; the contact force is read from the workpiece joint (see
``_dart_util.py`` and docs/backends/dart.md for the measured stiffness).
"""
from __future__ import annotations

from pathlib import Path

import dartpy as dart
import numpy as np

from backends._dart_util import NativeWorkpiece, check_options, remove_collision_shapes
from backends._profiles import resolve as resolve_profile
from backends.base import Plant
from core._urdf import package_dirs
from core.errors import InvalidParameter
from core.plant_models import FrictionParams

__all__ = ["DartPlant"]


def _load_skeleton(urdf_path: str):
    loader = dart.utils.DartLoader()
    opts = dart.utils.DartLoader.Options()
    opts.mDefaultRootJointType = dart.utils.DartLoader.RootJointType.FIXED
    loader.setOptions(opts)
    for pkg, d in package_dirs(urdf_path).items():  # package:// URIs resolve against these
        loader.addPackageDirectory(pkg, d)
    from backends._meshes import check_meshes

    check_meshes(urdf_path)  # a missing mesh is named before DART parses the file
    skel = loader.parseSkeleton(str(Path(urdf_path).resolve()))
    if skel is None:
        raise InvalidParameter("robot", urdf_path, "a URDF that dartpy.utils.DartLoader can parse")
    return skel


class DartPlant(Plant):
    """Fixed-base arm simulated by DART (``dartpy``) at a fixed step ``dt``.

    Engine options
    --------------
    joint_limits : bool
        Enforce the URDF position limits with DART's joint-limit constraint
        (velocity limits are widened to infinity so that only positions are
        limited).  Default ``False``: not enforced, like every other plant.
    native_friction : bool
        Apply ``friction`` through DART's own joint model instead of the base
        class torque: ``f_c + f_o`` -> ``DegreeOfFreedom.setCoulombFriction``
        (constraint-based Coulomb friction with true stiction), ``f_v`` ->
        ``setDampingCoefficient`` (implicit viscous damping).  The ``tanh``
        smoothing ``eps`` of (2) has no DART counterpart.  Default ``False``.
    collision_detector : str
        Narrow phase for native contact: ``'dart'`` (default, exact sphere-box),
        ``'ode'``, ``'fcl'`` or ``'bullet'``.
    workpiece_mass : float or None
        Mass (kg) of the sprung workpiece body of native contact; ``None``
        (default): ``max(1e-3, 2 (dt b_e + dt^2 k_e))``.
    contact_compensation : bool
        Native contact: scale the plate's joint spring/damper so that the
        contact stiffness/damping equal ``k_e``/``b_e`` despite DART's
        explicit-inertia impulse step (default ``True``; ``False`` gives the raw
        DART stiffness ``k_e m / (m + dt b_e + dt^2 k_e)``).
    """

    name = "dart"
    native_contact_supported = True

    @classmethod
    def check_options(cls, **options) -> None:
        """DART's own options through ``_dart_util.check_options`` (which ``__init__`` calls too; None is the
        profile's choice for the two flags), the profile's and the base options."""
        o = options
        d = {"joint_limits": False, "native_friction": False, "collision_detector": "dart", "workpiece_mass": None,
             "contact_compensation": True}
        check_options(**{k: d[k] if o.get(k) is None and k in ("joint_limits", "native_friction") else o.get(k, d[k])
                         for k in d})
        if "profile" in o or "native_friction" in o:
            resolve_profile(o.get("profile", "normalised"), None, o.get("native_friction"))
        super().check_options(**o)

    def __init__(self, robot=None, dt: float = 1e-3, contact=None, *, friction=None, sensor=None,
                 qd_max: float = 100.0, gravity=(0.0, 0.0, -9.81), joint_limits: bool | None = None,
                 native_friction: bool | None = None, collision_detector: str = "dart",
                 workpiece_mass: float | None = None, contact_compensation: bool = True,
                 tool_frame: str | None = None, profile: str = "normalised") -> None:
        profile, contact, native_friction = resolve_profile(profile, contact, native_friction)
        self.profile = profile
        if joint_limits is None:  # DART's loader does not enforce URDF limits by default, in any profile
            joint_limits = False
        # with native_friction DART applies the friction itself: the base class gets none (never twice)
        native = native_friction is True
        super().__init__(robot, dt, contact, friction=None if native else friction, sensor=sensor, qd_max=qd_max,
                         gravity=gravity, tool_frame=tool_frame)
        opts = check_options(joint_limits=joint_limits, native_friction=native_friction,
                             collision_detector=collision_detector, workpiece_mass=workpiece_mass,
                             contact_compensation=contact_compensation)
        (self.joint_limits, self.native_friction, self.collision_detector, self.workpiece_mass,
         self.contact_compensation) = opts
        if native:
            if friction is None:
                friction = FrictionParams.none(self.dof)
            if not isinstance(friction, FrictionParams) or friction.dof != self.dof:
                raise InvalidParameter("friction", friction, f"a core.plant_models.FrictionParams with dof={self.dof}")
        self.engine_friction = friction if native else FrictionParams.none(self.dof)

        self._skel = _load_skeleton(self.urdf_path)
        skel = self._skel
        if skel.getNumDofs() != self.dof:
            raise InvalidParameter("robot", self.urdf_path, "a URDF DART loads with the same DOFs as Pinocchio",
                                   f"DART {skel.getNumDofs()} vs Pinocchio {self.dof}")
        names = [skel.getDof(i).getName() for i in range(self.dof)]
        if names != list(self.model.joint_names):
            raise InvalidParameter("robot", self.urdf_path, "a URDF whose DOF order is the same in DART and "
                                   "Pinocchio", f"DART {names} vs Pinocchio {self.model.joint_names}")
        defaults = profile == "defaults"
        if not defaults:
            self._normalise_joints()
        else:  # the loader's joint damping, friction and springs stay; torque control needs FORCE actuators
            self._defaults_joints()

        w = dart.simulation.World()
        w.setTimeStep(self.dt)
        w.setGravity(self.gravity_vector)
        if not defaults:
            deact = w.getDeactivationOptions()
            deact.mEnabled = False
            w.setDeactivationOptions(deact)
        w.addSkeleton(skel)
        self._world = w
        self._workpiece = None
        if self.contact is not None and self.contact.mode == "native":
            self._workpiece = NativeWorkpiece(self, self.contact, default_detector=defaults)
        elif not defaults:
            # no contact handled by DART: drop the robot's collision shapes so that the per-step
            # collision query has nothing to test (measured 14.8 -> 11.4 us per World.step);
            # ConstraintSolver.getCollisionOption() returns a copy, so enableContact cannot be switched off
            skel.disableSelfCollisionCheck()
            remove_collision_shapes(skel)
        self._q = np.zeros(self.dof)
        self._qd = np.zeros(self.dof)
        self._read_state()

    # ------------------------------------------------------------ normalise
    def _normalise_joints(self) -> None:
        inf = np.inf
        fr = self.engine_friction
        for i in range(self.dof):
            d = self._skel.getDof(i)
            d.setSpringStiffness(0.0)
            d.setRestPosition(0.0)
            d.setForceLowerLimit(-inf)
            d.setForceUpperLimit(inf)
            if self.native_friction:
                d.setCoulombFriction(float(fr.f_c[i] + fr.f_o[i]))
                d.setDampingCoefficient(float(fr.f_v[i]))
            else:
                d.setCoulombFriction(0.0)
                d.setDampingCoefficient(0.0)
            if self.joint_limits:
                d.setVelocityLowerLimit(-inf)
                d.setVelocityUpperLimit(inf)
        for j in range(self._skel.getNumJoints()):
            jt = self._skel.getJoint(j)
            if jt.getNumDofs() > 0:
                jt.setActuatorType(dart.dynamics.ActuatorType.FORCE)
                jt.setLimitEnforcement(bool(self.joint_limits))

    def _defaults_joints(self) -> None:
        fr = self.engine_friction
        for i in range(self.dof):
            d = self._skel.getDof(i)
            if np.any(fr.f_c + fr.f_o) or np.any(fr.f_v):  # a friction= given: mapped as in 'native'
                d.setCoulombFriction(float(fr.f_c[i] + fr.f_o[i]))
                d.setDampingCoefficient(float(fr.f_v[i]))
        for j in range(self._skel.getNumJoints()):
            jt = self._skel.getJoint(j)
            if jt.getNumDofs() > 0:
                jt.setActuatorType(dart.dynamics.ActuatorType.FORCE)
                if self.joint_limits:
                    jt.setLimitEnforcement(True)

    def engine_settings(self) -> dict:
        """The engine settings in force (read back from DART)."""
        w, s = self._world, self._skel
        dofs = [s.getDof(i) for i in range(self.dof)]
        cs = w.getConstraintSolver()
        return {"profile": self.profile, "integrator": "semi-implicit Euler (World.step; DART 6 has no other)",
                "timestep": w.getTimeStep(), "constraint_solver": type(cs).__name__,
                "collision_detector": cs.getCollisionDetector().getType(),
                "deactivation": bool(w.getDeactivationOptions().mEnabled),
                "self_collision": bool(s.getSelfCollisionCheck()),
                "damping": [d.getDampingCoefficient() for d in dofs],
                "coulomb_friction": [d.getCoulombFriction() for d in dofs],
                "spring_stiffness": [d.getSpringStiffness() for d in dofs],
                "limit_enforcement": [bool(s.getJoint(j).areLimitsEnforced()) for j in range(s.getNumJoints())
                                      if s.getJoint(j).getNumDofs() > 0]}

    # ------------------------------------------------------------ engine hooks
    def _read_state(self) -> None:
        self._q[:] = self._skel.getPositions()
        self._qd[:] = self._skel.getVelocities()

    def _engine_reset(self, q, qd) -> None:
        skel = self._skel
        skel.setPositions(q)
        skel.setVelocities(qd)
        skel.resetAccelerations()
        skel.resetGeneralizedForces()
        skel.clearExternalForces()
        skel.clearConstraintImpulses()
        self._world.setTime(0.0)
        if self._workpiece is not None:
            self._workpiece.reset()
        self._read_state()

    def _engine_step(self, tau_total) -> None:
        self._skel.setForces(tau_total)
        self._world.step()
        self._read_state()
        if self._workpiece is not None:
            self._workpiece.after_step()

    def _engine_set_contact(self, contact) -> None:
        self._workpiece.change(contact)

    def _engine_q_qd(self):
        return self._q, self._qd

    def raw_step(self, tau_total) -> None:
        """The engine's own calls alone (for ``backends.bench``): ``setForces``, ``World.step``."""
        self._skel.setForces(tau_total)
        self._world.step()

    def _save(self):
        s = self._skel
        return (s.getPositions(), s.getVelocities(), s.getAccelerations(), s.getForces())

    def _load(self, saved) -> None:
        s = self._skel
        s.setPositions(saved[0])
        s.setVelocities(saved[1])
        s.setAccelerations(saved[2])
        s.setForces(saved[3])

    def _engine_mass_matrix(self, q):
        saved = self._save()
        try:
            self._skel.setPositions(q)
            M = np.array(self._skel.getMassMatrix())
        finally:
            self._load(saved)
        return 0.5 * (M + M.T)

    def _engine_gravity(self, q):
        saved = self._save()
        try:
            self._skel.setPositions(q)
            g = np.array(self._skel.getGravityForces())
        finally:
            self._load(saved)
        return g

    def _engine_inverse_dynamics(self, q, qd, qdd):
        saved = self._save()
        s = self._skel
        try:
            s.setPositions(q)
            s.setVelocities(qd)
            s.setAccelerations(qdd)
            # no external forces, no joint damping/spring terms: tau = M qdd + C qd + G
            s.computeInverseDynamics(False, False, False)
            tau = np.array(s.getForces())
        finally:
            self._load(saved)
        return tau

    def _engine_snapshot(self):
        s = self._skel
        snap = {"robot": self._save() + (s.getCommands(), s.getJointConstraintImpulses()),
                "time": self._world.getTime()}
        if self._workpiece is not None:
            snap["workpiece"] = self._workpiece.snapshot()
        return snap

    def _engine_restore(self, snap) -> None:
        r = snap["robot"]
        self._load(r[:4])
        self._skel.setCommands(r[4])
        self._skel.setJointConstraintImpulses(r[5])
        self._world.setTime(snap["time"])
        if self._workpiece is not None:
            self._workpiece.restore(snap["workpiece"])
        self._read_state()

    def _engine_contact_force(self) -> np.ndarray:
        return self._workpiece.force()

    # ------------------------------------------------------------ extras
    @property
    def world(self):
        """The ``dartpy.simulation.World`` (for inspection; do not step it directly)."""
        return self._world

    @property
    def skeleton(self):
        return self._skel

    def versions(self) -> dict:
        return {"dartpy": dart.__version__}

    def close(self) -> None:
        w = getattr(self, "_world", None)
        if w is not None:
            w.removeAllSkeletons()
            self._world = None
