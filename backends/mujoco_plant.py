"""MuJoCo plant adapter (``backends.make("mujoco")``).

The URDF is loaded by MuJoCo's own compiler (``mujoco.MjSpec.from_file``) and
normalised in memory before compilation (see docs/backends/mujoco.md):

* ``fusestatic`` on (fixed links are merged into their moving parent; masses and
  inertias are summed exactly), ``balanceinertia`` off, ``boundmass`` and
  ``boundinertia`` 0, ``inertiafromgeom`` FALSE (the URDF ``<inertial>`` is the
  only source of mass, as in Pinocchio), visual geometry discarded;
* every joint: armature, damping, frictionloss and stiffness 0, the URDF effort
  limit NOT turned into a force clamp (``actfrclimited`` false), joint limits
  enforced only with ``joint_limits=True``;
* mesh geometry is skipped: every mesh geom and mesh asset is deleted before
  compilation (MuJoCo reads neither ``package://`` URIs nor ``.dae`` files, and the
  adapter never lets robot geometry collide, so meshes have no effect on the
  dynamics); primitive collision geometry is kept but switched off
  (``contype = conaffinity = 0``); ``<mimic>`` couplings the importer turns into
  equality constraints are deleted (Pinocchio, PyBullet and DART treat a mimic
  joint as an independent joint);
  contact is disabled altogether (``mjDSBL_CONTACT``) unless native contact is
  asked, which adds one small sphere at the tool point and one plane;
* ``opt.timestep = dt``, ``opt.integrator = Euler`` (semi-implicit; with zero
  damping it is plain ``qd += dt qdd; q += dt qd``), ``opt.gravity`` as given,
  ``mjDSBL_AUTORESET`` set so that a blown-up state surfaces as a
  :class:`~backends.base.PlantDivergence` instead of MuJoCo's silent reset.

Joint torques go through ``qfrc_applied`` (no actuators).  ``M(q)``, ``G(q)`` and
inverse dynamics come from ``mj_fullM``, ``qfrc_bias`` and ``mj_inverse`` on an
auxiliary model copy (constraints and passive forces disabled) with its own
``MjData``, so the simulation state is never touched.

Native contact (``Contact(mode="native")`` on a :class:`core.force.contact.Plane`):
frictionless (``condim = 1``) sphere-plane contact with constant impedance
``d`` (``solimp = (d, d, 0.001, 0.5, 2)``) and ``solref`` in the direct form
``(-k_e W (1 - d), -b_e W (1 - d))`` where ``W`` is the constraint's diagonal
approximation ``efc_diagApprox`` (``body_invweight0`` of the tool body, constant).
In static equilibrium the solver force is then exactly ``k_e * penetration``;
in motion it is ``(k_e pen + b_e pen_rate) / (1 + d A / (W (1 - d)))`` minus a
``d a0`` term, i.e. within ~``d`` (1e-4 by default) of eq. (38).
"""
from __future__ import annotations

import copy

import mujoco
import numpy as np

from backends._profiles import resolve as resolve_profile
from backends.base import Plant
from core._validate import as_float
from core.errors import InvalidParameter
from core.plant_models import FrictionParams

__all__ = ["MujocoPlant"]

_MIN_IMP, _MAX_IMP = 1e-4, 0.9999  # mjMINIMP, mjMAXIMP
_CONTACT_GEOM = "hfpc_tool_contact"
_PLANE_GEOM = "hfpc_workpiece"
_ZERO3 = np.zeros(3)
_FRICTIONLESS = int(mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS)


_INTEGRATORS = {"Euler": mujoco.mjtIntegrator.mjINT_EULER, "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT, "RK4": mujoco.mjtIntegrator.mjINT_RK4}


def _drop_meshes_and_mimic(spec: mujoco.MjSpec) -> None:
    """Delete mesh assets (MuJoCo reads neither package:// nor .dae) and the importer's mimic equalities."""
    for g in list(spec.geoms):
        if g.type == mujoco.mjtGeom.mjGEOM_MESH:
            spec.delete(g)
    for mesh in list(spec.meshes):
        spec.delete(mesh)
    for eq in list(spec.equalities):
        spec.delete(eq)


def _quat_z_to(z: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) rotating the z axis onto the unit vector ``z``."""
    q = np.zeros(4)
    mujoco.mju_quatZ2Vec(q, np.asarray(z, dtype=np.float64))
    return q


class MujocoPlant(Plant):
    """MuJoCo-integrated arm, torque-controlled at the fixed step ``dt``.

    Engine options
    --------------
    native_friction : bool
        ``False`` (default): no engine friction; friction (2) of ``friction=`` is
        applied as a joint torque by the base class, identically on every engine.
        ``True``: MuJoCo's own joint friction: ``friction=`` is mapped to
        ``dof_damping = f_v`` (integrated implicitly by MuJoCo's Euler) and
        ``dof_frictionloss = f_c + f_o`` (MuJoCo's soft Coulomb friction
        constraint); with ``friction=None`` the URDF's ``<dynamics damping
        friction>`` values are used.  The base-class friction is then zero.
    joint_limits : bool
        ``False`` (default): URDF position limits are not enforced (so all
        engines agree); ``True``: MuJoCo's soft joint-limit constraints.
    contact_impedance : float
        Constant constraint impedance ``d`` of the native contact, in
        [1e-4, 0.9999].  Small ``d`` (default 1e-4) makes the contact an explicit
        spring-damper (eq. 38); large ``d`` makes it MuJoCo's usual stiff,
        mass-scaled constraint (the static stiffness stays ``k_e``).
    contact_radius : float
        Radius (m) of the contact sphere placed at the tool point (its deepest
        point along the tool z axis is the tool point), default 1e-4 m.
    """

    name = "mujoco"
    native_contact_supported = True

    @classmethod
    def check_options(cls, **options) -> None:
        """MuJoCo's own options (and the profile's and the base options); ``make()`` runs the same checks."""
        o = options
        if o.get("joint_limits") is not None and not isinstance(o["joint_limits"], bool):
            raise InvalidParameter("joint_limits", o["joint_limits"], "None, True or False")
        if o.get("integrator") is not None and o["integrator"] not in _INTEGRATORS:
            raise InvalidParameter("integrator", o["integrator"], f"None or one of {sorted(_INTEGRATORS)}")
        if "contact_impedance" in o and not (_MIN_IMP <= as_float("contact_impedance", o["contact_impedance"])
                                             <= _MAX_IMP):
            raise InvalidParameter("contact_impedance", o["contact_impedance"], f"{_MIN_IMP} <= d <= {_MAX_IMP}")
        if "contact_radius" in o and not (0.0 < as_float("contact_radius", o["contact_radius"]) <= 0.1):
            raise InvalidParameter("contact_radius", o["contact_radius"], "0 < radius <= 0.1 m")
        if "profile" in o or "native_friction" in o:
            resolve_profile(o.get("profile", "normalised"), None, o.get("native_friction"))
        super().check_options(**o)

    def __init__(self, robot=None, dt: float = 1e-3, contact=None, *, friction=None, sensor=None,
                 qd_max: float = 100.0, gravity=(0.0, 0.0, -9.81), native_friction: bool | None = None,
                 joint_limits: bool | None = None, contact_impedance: float = 1e-4,
                 contact_radius: float = 1e-4, tool_frame: str | None = None, profile: str = "normalised",
                 integrator: str | None = None) -> None:
        self.check_options(joint_limits=joint_limits, integrator=integrator, contact_impedance=contact_impedance,
                           contact_radius=contact_radius)
        profile, contact, native_friction = resolve_profile(profile, contact, native_friction)
        self.profile = profile
        if joint_limits is None:
            joint_limits = profile == "defaults"
        self._integrator_name = integrator
        imp, rad = float(contact_impedance), float(contact_radius)
        native_fp = friction if native_friction else None
        super().__init__(robot, dt, contact, friction=None if native_friction else friction, sensor=sensor,
                         qd_max=qd_max, gravity=gravity, tool_frame=tool_frame)
        if native_fp is not None and (not isinstance(native_fp, FrictionParams) or native_fp.dof != self.dof):
            raise InvalidParameter("friction", native_fp, f"a core.plant_models.FrictionParams with dof={self.dof}")
        self.native_friction = native_friction
        self.native_friction_params = native_fp
        self.joint_limits = joint_limits
        self.contact_impedance = imp
        self.contact_radius = rad
        self._native = contact is not None and contact.mode == "native"

        spec = self._load_spec()
        self._normalise(spec, native_fp)
        if self._native:
            self._add_native_contact(spec)
        try:
            m = spec.compile()
        except Exception as exc:  # mujoco.FatalError / ValueError from the compiler
            raise InvalidParameter("robot", self.urdf_path, "a URDF MuJoCo can compile", str(exc)) from None
        self._check_model(m)
        self._m = m
        self._d = mujoco.MjData(m)
        self.contact_diag_approx = 0.0
        if self._native:
            self._map_native_contact()
        # auxiliary model + data for the model-term queries: rigid-body terms only
        self._m_aux = copy.copy(m)  # mj_copyModel: independent deep copy
        self._m_aux.opt.disableflags |= (mujoco.mjtDisableBit.mjDSBL_CONSTRAINT | mujoco.mjtDisableBit.mjDSBL_SPRING
                                         | mujoco.mjtDisableBit.mjDSBL_DAMPER | mujoco.mjtDisableBit.mjDSBL_CONTACT)
        self._d_aux = mujoco.MjData(self._m_aux)
        # cached views and buffers (no per-step allocation)
        d = self._d
        self._qpos, self._qvel, self._qfrc = d.qpos, d.qvel, d.qfrc_applied
        self._sig = int(mujoco.mjtState.mjSTATE_INTEGRATION)
        self._nstate = mujoco.mj_stateSize(m, self._sig)
        self._fc = np.zeros(3)
        # the only constraint rows are contact rows unless limits, frictionloss or robot collisions are on
        self._contact_rows_only = not (joint_limits or np.any(m.dof_frictionloss) or profile == "defaults")
        self._euler = int(m.opt.integrator) == int(mujoco.mjtIntegrator.mjINT_EULER)
        self.integrator = mujoco.mjtIntegrator(int(m.opt.integrator)).name[len("mjINT_"):]

    # ------------------------------------------------------------ model build
    def _load_spec(self) -> mujoco.MjSpec:
        try:
            return mujoco.MjSpec.from_file(self.urdf_path)
        except Exception as exc:
            raise InvalidParameter("robot", self.urdf_path, "a URDF MuJoCo can parse", str(exc)) from None

    def _normalise(self, spec: mujoco.MjSpec, native_fp: FrictionParams | None) -> None:
        if self._integrator_name is not None:
            spec.option.integrator = _INTEGRATORS[self._integrator_name]
        if self.profile == "defaults":
            self._defaults(spec, native_fp)
            return
        c = spec.compiler
        c.fusestatic = True
        c.balanceinertia = False
        c.boundmass = 0.0
        c.boundinertia = 0.0
        c.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        c.settotalmass = -1.0
        c.discardvisual = True
        o = spec.option
        o.timestep = self.dt
        if self._integrator_name is None:
            o.integrator = mujoco.mjtIntegrator.mjINT_EULER
        o.gravity = self.gravity_vector
        dis = mujoco.mjtDisableBit
        o.disableflags |= int(dis.mjDSBL_AUTORESET)
        if not self._native:
            o.disableflags |= int(dis.mjDSBL_CONTACT)
        names = self.model.joint_names
        for j in spec.joints:
            j.armature = 0.0
            j.stiffness = _ZERO3  # [linear, polynomial terms...] in MuJoCo 4
            j.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
            if not self.joint_limits:
                j.limited = mujoco.mjtLimited.mjLIMITED_FALSE
            if not self.native_friction:
                j.damping = _ZERO3
                j.frictionloss = 0.0
            elif native_fp is not None:
                i = names.index(j.name) if j.name in names else None
                if i is not None:
                    j.damping = np.array([native_fp.f_v[i], 0.0, 0.0])
                    j.frictionloss = float(native_fp.f_c[i] + native_fp.f_o[i])
        for g in list(spec.geoms):
            if g.type == mujoco.mjtGeom.mjGEOM_MESH:
                spec.delete(g)
            else:
                g.contype = 0
                g.conaffinity = 0
        for a in list(spec.actuators):  # the URDF importer adds none; be safe
            spec.delete(a)
        _drop_meshes_and_mimic(spec)

    def _defaults(self, spec: mujoco.MjSpec, native_fp: FrictionParams | None) -> None:
        """profile='defaults': MuJoCo's URDF import as is (compiler, integrator, solver, joint damping and
        frictionloss from the URDF, URDF joint limits, robot collisions on), plus what torque control at dt
        needs: the timestep, gravity, no auto-reset (divergence must raise), meshes MuJoCo cannot read dropped."""
        o = spec.option
        o.timestep = self.dt
        o.gravity = self.gravity_vector
        o.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        names = self.model.joint_names
        for j in spec.joints:
            if not self.joint_limits:
                j.limited = mujoco.mjtLimited.mjLIMITED_FALSE
            if native_fp is not None and j.name in names:
                i = names.index(j.name)
                j.damping = np.array([native_fp.f_v[i], 0.0, 0.0])
                j.frictionloss = float(native_fp.f_c[i] + native_fp.f_o[i])
        for a in list(spec.actuators):
            spec.delete(a)
        _drop_meshes_and_mimic(spec)

    def engine_settings(self) -> dict:
        """The engine settings in force (read back from the compiled model)."""
        m, o = self._m, self._m.opt
        return {"profile": self.profile, "integrator": self.integrator, "timestep": float(o.timestep),
                "solver": mujoco.mjtSolver(int(o.solver)).name, "iterations": int(o.iterations),
                "tolerance": float(o.tolerance), "ls_iterations": int(o.ls_iterations),
                "cone": mujoco.mjtCone(int(o.cone)).name, "noslip_iterations": int(o.noslip_iterations),
                "impratio": float(o.impratio), "disableflags": int(o.disableflags),
                "contact_enabled": not (int(o.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_CONTACT)),
                "dof_damping": m.dof_damping.tolist(), "dof_armature": m.dof_armature.tolist(),
                "dof_frictionloss": m.dof_frictionloss.tolist(), "jnt_limited": m.jnt_limited.astype(bool).tolist(),
                "colliding_geoms": int(np.sum((m.geom_contype != 0) | (m.geom_conaffinity != 0))),
                "geom_solref": m.geom_solref[0].tolist() if m.ngeom else None,
                "geom_solimp": m.geom_solimp[0].tolist() if m.ngeom else None}

    def _add_native_contact(self, spec: mujoco.MjSpec) -> None:
        from core.force.contact import Plane

        surf = self.contact.surface
        if not isinstance(surf, Plane):
            raise InvalidParameter("contact", surf, "a core.force.contact.Plane (or InclinedPlane) for native "
                                   "contact on MuJoCo; use mode='analytic' for other surfaces")
        body = spec.body(self.model.tool_frame)
        if body is None:
            raise InvalidParameter("contact", self.model.tool_frame,
                                   "a tool frame that is a URDF link (MuJoCo attaches the contact sphere to it)")
        r = self.contact_radius
        imp = self.contact_impedance
        solimp = [imp, imp, 0.001, 0.5, 2.0]
        body.add_geom(name=_CONTACT_GEOM, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0.0, 0.0],
                      pos=[0.0, 0.0, -r], contype=2, conaffinity=0, condim=1, margin=0.0, gap=0.0,
                      solimp=solimp, mass=0.0, density=0.0, group=3)
        n_in = np.asarray(surf.normal(None), dtype=np.float64)  # into the workpiece; plane z points out
        self._n_in = n_in.copy()
        self._n_in_t = tuple(float(x) for x in n_in)
        spec.worldbody.add_geom(name=_PLANE_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0],
                                pos=np.asarray(surf.point, dtype=np.float64), quat=_quat_z_to(-n_in),
                                contype=0, conaffinity=2, condim=1, margin=0.0, gap=0.0, solimp=solimp,
                                group=3)

    def _check_model(self, m: mujoco.MjModel) -> None:
        names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(m.njnt)]
        if m.nq != self.dof or m.nv != self.dof or names != list(self.model.joint_names):
            raise InvalidParameter("robot", self.urdf_path,
                                   "a URDF whose joints MuJoCo and Pinocchio order identically",
                                   f"mujoco {names} vs pinocchio {self.model.joint_names}")

    def _map_native_contact(self) -> None:
        m = self._m
        gs = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, _CONTACT_GEOM)
        gp = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, _PLANE_GEOM)
        self._geom_tool, self._geom_plane = gs, gp
        # diagonal approximation of the contact normal row (mj_diagApprox): translational
        # invweight0 of the two bodies; the world's is 0.  Constant (computed at qpos0).
        W = float(m.body_invweight0[m.geom_bodyid[gs], 0] + m.body_invweight0[m.geom_bodyid[gp], 0])
        if not W > 0.0:
            raise InvalidParameter("contact", self.model.tool_frame, "a tool body with non-zero inverse weight")
        self.contact_diag_approx = W
        imp = self.contact_impedance
        solref = np.array([-self.contact.k_e * W * (1.0 - imp), -self.contact.b_e * W * (1.0 - imp)])
        m.geom_solref[gs] = solref
        m.geom_solref[gp] = solref
        self.contact_solref = solref

    def _engine_set_contact(self, contact) -> None:
        """A moved (same normal) or stiffened native workpiece: plane position and solref, then ``mj_forward``."""
        from backends._contact_change import same_plane_point

        p = same_plane_point(self.contact, contact)
        m, imp, W = self._m, self.contact_impedance, self.contact_diag_approx
        m.geom_pos[self._geom_plane] = p
        solref = np.array([-contact.k_e * W * (1.0 - imp), -contact.b_e * W * (1.0 - imp)])
        m.geom_solref[self._geom_tool] = solref
        m.geom_solref[self._geom_plane] = solref
        self.contact_solref = solref
        mujoco.mj_forward(m, self._d)  # the next step skips the position stage: collide at the new plane now

    # ----------------------------------------------------------- engine hooks
    def _engine_reset(self, q, qd) -> None:
        m, d = self._m, self._d
        mujoco.mj_resetData(m, d)
        self._qpos[:] = q
        self._qvel[:] = qd
        if self._native:
            mujoco.mj_forward(m, d)

    def _engine_step(self, tau_total) -> None:
        np.copyto(self._qfrc, tau_total)
        if self._native and not self._euler:
            mujoco.mj_step(self._m, self._d)
            mujoco.mj_forward(self._m, self._d)
        elif self._native:
            # position/velocity stages are current (mj_forward at the end of the last step);
            # solve with the new torque, integrate, then forward at the new state so the
            # contact force read afterwards belongs to it.
            m, d = self._m, self._d
            mujoco.mj_forwardSkip(m, d, mujoco.mjtStage.mjSTAGE_VEL, 0)
            mujoco.mj_Euler(m, d)
            mujoco.mj_forward(m, d)
        else:
            mujoco.mj_step(self._m, self._d)

    def _engine_q_qd(self):
        return self._qpos, self._qvel

    def raw_step(self, tau_total) -> None:
        """The engine's own calls alone (for ``backends.bench``): write ``qfrc_applied``, ``mj_step``."""
        np.copyto(self._qfrc, tau_total)
        mujoco.mj_step(self._m, self._d)

    def _engine_mass_matrix(self, q):
        m, d = self._m_aux, self._d_aux
        d.qpos[:] = q
        mujoco.mj_fwdPosition(m, d)
        M = np.zeros((self.dof, self.dof))
        mujoco.mj_fullM(m, d, M)
        return M

    def _engine_gravity(self, q):
        m, d = self._m_aux, self._d_aux
        d.qpos[:] = q
        d.qvel[:] = 0.0
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_fwdVelocity(m, d)
        return d.qfrc_bias.copy()

    def _engine_inverse_dynamics(self, q, qd, qdd):
        m, d = self._m_aux, self._d_aux
        d.qpos[:] = q
        d.qvel[:] = qd
        d.qacc[:] = qdd
        mujoco.mj_inverse(m, d)
        return d.qfrc_inverse.copy()

    def _engine_snapshot(self):
        st = np.empty(self._nstate)
        mujoco.mj_getState(self._m, self._d, st, self._sig)
        return st

    def _engine_restore(self, snap) -> None:
        mujoco.mj_setState(self._m, self._d, snap, self._sig)
        if self._native:
            mujoco.mj_forward(self._m, self._d)

    def _engine_contact_force(self):
        """Force the tool exerts on the workpiece (3,), from the contact solver at the current state.

        The only contacts are frictionless (condim 1) tool-sphere/plane contacts, so the
        solver's normal forces ``efc_force`` of the contact rows, times the plane's inward
        normal, are the whole contact force (equal to summing ``mj_contactForce`` along
        each contact frame; see the tests).
        """
        d = self._d
        f = self._fc
        if d.ncon == 0:
            f[:] = 0.0
            return f
        frc = d.efc_force
        fn = 0.0
        if self._contact_rows_only:
            for i in range(d.nefc):  # plain loop: nefc is 1 here, numpy reductions cost more
                fn += float(frc[i])
        else:
            typ = d.efc_type
            for i in range(d.nefc):
                if typ[i] == _FRICTIONLESS:
                    fn += float(frc[i])
        n0, n1, n2 = self._n_in_t
        f[0], f[1], f[2] = n0 * fn, n1 * fn, n2 * fn
        return f

    def contact_force_from_frames(self) -> np.ndarray:
        """Same force as :meth:`_engine_contact_force`, summed with ``mj_contactForce`` per contact frame."""
        m, d = self._m, self._d
        f = np.zeros(3)
        cf = np.zeros(6)
        con = d.contact
        for i in range(d.ncon):
            mujoco.mj_contactForce(m, d, i, cf)
            # frame row 0: normal from geom1 to geom2; geom1 exerts +cf[0] * normal on geom2
            sign = -1.0 if con.geom2[i] == self._geom_tool else 1.0
            f += (sign * cf[0]) * con.frame[i, :3]
        return f

    # ---------------------------------------------------------------- extras
    @property
    def mj_model(self) -> mujoco.MjModel:
        """The compiled simulation model (read it, do not edit it)."""
        return self._m

    @property
    def mj_data(self) -> mujoco.MjData:
        return self._d

    def versions(self) -> dict:
        return {"mujoco": mujoco.__version__}

    def close(self) -> None:
        pass
