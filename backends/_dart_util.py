"""Helpers of the DART adapter: option validation and the native-contact workpiece."""
from __future__ import annotations

import numpy as np

from core._validate import as_float
from core.errors import InvalidParameter

DETECTORS = ("dart", "ode", "fcl", "bullet")


def _flag(name: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidParameter(name, value, "True or False")
    return bool(value)


def check_options(*, joint_limits, native_friction, collision_detector, workpiece_mass, contact_compensation):
    jl = _flag("joint_limits", joint_limits)
    nf = _flag("native_friction", native_friction)
    cc = _flag("contact_compensation", contact_compensation)
    if not isinstance(collision_detector, str) or collision_detector not in DETECTORS:
        raise InvalidParameter("collision_detector", collision_detector, " or ".join(repr(d) for d in DETECTORS))
    m = None
    if workpiece_mass is not None:
        m = as_float("workpiece_mass", workpiece_mass)
        if not (1e-4 <= m <= 100.0):
            raise InvalidParameter("workpiece_mass", workpiece_mass, "None or 1e-4 <= workpiece_mass <= 100 kg")
    return jl, nf, collision_detector, m, cc


def spring_mapping(k_e: float, b_e: float, dt: float, mass: float | None, compensate: bool):
    """(mass, k_joint, b_joint) of the sprung plate that give the contact stiffness ``k_e`` and damping ``b_e``.

    DART integrates the joint spring-damper implicitly in the forward dynamics
    (articulated inertia ``m + dt b + dt^2 k``) but applies the contact impulse
    through the explicit inertia ``m``; the plate then transmits
    ``[k (x + dt xd) + b xd] / D`` with ``D = 1 + (dt b + dt^2 k) / m`` (measured:
    the static-press stiffness equals ``k m / (m + dt^2 k)`` to 1e-4).  With
    ``compensate`` the joint gets ``k = k_e D*``, ``b = b_e D*``,
    ``D* = 1 / (1 - (dt b_e + dt^2 k_e) / m)``, which needs ``m > dt b_e + dt^2 k_e``.
    Default mass: ``2 (dt b_e + dt^2 k_e)`` (``D* = 2``; at least 1 g): as light
    as the compensation allows, because the plate's momentum ``m v`` is an
    impact impulse the massless analytic spring does not have (measured: 10 N
    one-step spikes at m = 0.1 kg, < 0.5 N at m = 7 g for k_e = 3500).
    """
    x = dt * b_e + dt * dt * k_e
    if mass is None:
        mass = max(1e-3, 2.0 * x)
    if not compensate:
        return mass, k_e, b_e
    if mass <= 1.25 * x:
        raise InvalidParameter("workpiece_mass", mass, f"> {1.25 * x:.6g} kg = 1.25 (dt b_e + dt^2 k_e), needed by "
                               "the stiffness compensation of DART's native contact")
    D = 1.0 / (1.0 - x / mass)
    return mass, k_e * D, b_e * D


def remove_collision_shapes(skel) -> None:
    """Remove the collision aspect of every shape of ``skel`` (visual shapes stay)."""
    for b in range(skel.getNumBodyNodes()):
        for sn in skel.getBodyNode(b).getShapeNodes():
            if sn.hasCollisionAspect():
                sn.removeCollisionAspect()


def _frame(normal: np.ndarray) -> np.ndarray:
    """Rotation whose z axis is ``normal`` (unit)."""
    a = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = a - (a @ normal) * normal
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(normal, x), normal])


class NativeWorkpiece:
    """A sprung rigid plate: DART's LCP contact in series with DART's implicit joint spring-damper.

    The plate is a skeleton of its own: a box (``PLATE_SIZE``) whose top face is
    the plane, on a prismatic joint along the inward normal ``n`` with
    ``DegreeOfFreedom.setSpringStiffness(k_e)`` / ``setDampingCoefficient(b_e)``,
    rest position 0, no gravity.  The robot touches it only with a probe sphere of
    radius ``PROBE_RADIUS`` on the tool body whose lowest point (along the tool
    z axis) is the tool point; every other robot collision shape is removed, and
    both contact shapes are frictionless (the analytic model (38) is normal-only).
    """

    PLATE_SIZE = (4.0, 4.0, 0.2)
    PROBE_RADIUS = 1e-4

    def __init__(self, plant, contact, default_detector: bool = False) -> None:
        import dartpy as dart

        from core.force.contact import Plane

        surf = contact.surface
        if not isinstance(surf, Plane):
            raise InvalidParameter("contact", surf, "a core.force.contact.Plane (or InclinedPlane) for DART's "
                                   "native contact; use mode='analytic' for other surfaces")
        self.plant = plant
        self.k_e, self.b_e = contact.k_e, contact.b_e
        n = np.asarray(surf.normal(surf.point), dtype=np.float64)
        self.n = n / np.linalg.norm(n)
        R = _frame(self.n)
        skel = plant.skeleton
        # ---- robot side: only the probe sphere collides
        remove_collision_shapes(skel)
        tool = skel.getBodyNode(plant.model.tool_frame)
        if tool is None:
            raise InvalidParameter("robot", plant.urdf_path, f"a URDF with a link named {plant.model.tool_frame!r} "
                                   "(DART's native contact attaches its probe to that link)")
        r = self.PROBE_RADIUS
        probe = tool.createShapeNode(dart.dynamics.SphereShape(r), "hfpc_tool_probe")
        probe.setRelativeTranslation(np.array([0.0, 0.0, -r]))
        probe.createCollisionAspect()
        probe.createDynamicsAspect().setFrictionCoeff(0.0)
        self.probe = probe
        # ---- workpiece: box on a sprung prismatic joint
        ws = dart.dynamics.Skeleton("hfpc_workpiece")
        jp = dart.dynamics.PrismaticJointProperties()
        jp.mName = "workpiece_normal"
        jp.mAxis = self.n
        T = dart.math.Isometry3()
        T.set_translation(np.asarray(surf.point, dtype=np.float64))
        jp.mT_ParentBodyToJoint = T
        joint, body = ws.createPrismaticJointAndBodyNodePair(None, jp)
        body.setGravityMode(False)
        self.mass, self.k_joint, self.b_joint = spring_mapping(self.k_e, self.b_e, plant.dt, plant.workpiece_mass,
                                                               plant.contact_compensation)
        body.setMass(self.mass)
        box = body.createShapeNode(dart.dynamics.BoxShape(np.array(self.PLATE_SIZE)), "hfpc_workpiece_box")
        Tb = dart.math.Isometry3()
        Tb.set_rotation(R)
        Tb.set_translation(0.5 * self.PLATE_SIZE[2] * self.n)
        box.setRelativeTransform(Tb)
        box.createCollisionAspect()
        box.createDynamicsAspect().setFrictionCoeff(0.0)
        dof = ws.getDof(0)
        dof.setSpringStiffness(self.k_joint)
        dof.setDampingCoefficient(self.b_joint)
        dof.setRestPosition(0.0)
        self.point0, self.rest = np.asarray(surf.point, dtype=np.float64).copy(), 0.0
        dof.setCoulombFriction(0.0)
        self.skel, self.joint, self.body, self.dof = ws, joint, body, dof
        w = plant.world
        w.addSkeleton(ws)
        cd = {"dart": dart.collision.DARTCollisionDetector, "ode": dart.collision.OdeCollisionDetector,
              "fcl": dart.collision.FCLCollisionDetector, "bullet": dart.collision.BulletCollisionDetector}
        if not default_detector:  # profile 'defaults': the world's own (FCL)
            w.setCollisionDetector(cd[plant.collision_detector]())
        self._f = np.zeros(3)
        self._xd_prev = 0.0

    def change(self, contact) -> None:
        """A moved (same normal) or stiffened workpiece: the spring's rest position and stiffness (same mass)."""
        from backends._contact_change import same_plane_point

        # the plane's offset along its normal becomes the spring's rest position: the plate is carried by the
        # spring, so the contact force is k (x_plate - rest), as (38) against the moved plane.  (Teleporting the
        # joint's parent frame instead made DART's rigid contact open and close every step of a ramp.)
        self.rest = float((same_plane_point(self.plant.contact, contact) - self.point0) @ self.n)
        self.dof.setRestPosition(self.rest)
        _, k, b = spring_mapping(contact.k_e, contact.b_e, self.plant.dt, self.mass, self.plant.contact_compensation)
        self.k_e, self.b_e, self.k_joint, self.b_joint = contact.k_e, contact.b_e, k, b
        self.dof.setSpringStiffness(k)
        self.dof.setDampingCoefficient(b)

    def reset(self) -> None:
        s = self.skel
        s.resetPositions()
        s.setPositions(np.array([self.rest]))  # at rest at the plane of the current contact
        s.resetVelocities()
        s.resetAccelerations()
        s.resetGeneralizedForces()
        s.clearConstraintImpulses()
        self._f[:] = 0.0
        self._xd_prev = 0.0

    def after_step(self) -> None:
        # joint-space constraint force on the plate's prismatic DOF = contact impulse / dt along n
        fn = self.skel.getConstraintForces()[0]
        np.multiply(self.n, fn if fn > 0.0 else 0.0, out=self._f)

    def force(self) -> np.ndarray:
        return self._f

    def snapshot(self):
        s = self.skel
        return (s.getPositions(), s.getVelocities(), s.getAccelerations(), s.getForces(), self._f.copy(),
                self._xd_prev)

    def restore(self, snap) -> None:
        s = self.skel
        s.setPositions(snap[0])
        s.setVelocities(snap[1])
        s.setAccelerations(snap[2])
        s.setForces(snap[3])
        self._f[:] = snap[4]
        self._xd_prev = snap[5]
