"""Engine-neutral plant interface (dm_control ``Physics`` style).

:class:`Plant` owns everything that must be *identical* on every engine:
friction (2) applied as a joint torque, joint disturbances, external tool
wrenches, the analytic contact (38) computed from the tool pose on the shared
Pinocchio model and applied through ``J^T``, the force/torque sensor model, the
divergence check and the snapshot bookkeeping.  Engine subclasses implement the
small ``_engine_*`` hooks only.
"""
from __future__ import annotations

import os
from abc import ABC, abstractmethod

import numpy as np

from backends._contact import Contact, PlantState, is_plane
from backends._contact_change import change as _contact_change
from core._fastchecks import all_finite, state_status
from core._rbd import SerialChainKernel
from core._validate import as_float, state_vector
from core.errors import HfpcError, InvalidParameter, InvalidShape, SimulationDiverged
from core.model import RobotModel
from core.plant_models import ForceSensor, FrictionParams, SensorParams, StribeckFriction
from core.plant_step import (
    LOG,
    NEED_CONTACT,
    PLANT,
    STATUS_TEXT,
    contact_update,
    load_friction,
    post_engine,
    pre_engine,
    sense,
    tool_kinematics,
)

_T = PLANT.index("t")
_NOISE_BLOCK = 2048  # sensor samples of noise drawn per refill
_NO_LOG = np.zeros((1, 1))
_new, _UNSET = object.__new__, object()
_ND, _F8 = np.ndarray, np.dtype(np.float64)  # the step's fast type check (identity: builtin dtypes are singletons)

__all__ = ["Plant", "PlantState", "Contact", "PlantDivergence", "BackendNotInstalled", "UnknownBackend"]


def _plant_model(robot, gravity, tool_frame=None) -> RobotModel:
    """The shared Pinocchio model of the plant's URDF.

    The tool frame is ``tool_frame``, default ``tool_tip``: a URDF without it raises
    the same ``InvalidParameter`` as ``RobotModel()`` (naming the URDF's last frame),
    so pass ``tool_frame=NAME`` for other robots.  The sensor frame is optional.
    """
    from core._urdf import frame_names
    from core.model import SENSOR_FRAME, TOOL_FRAME, _resolve_urdf

    path = _resolve_urdf(robot)
    sensor = SENSOR_FRAME if SENSOR_FRAME in frame_names(path) else None
    tool = TOOL_FRAME if tool_frame is None else tool_frame
    return RobotModel(path, tool_frame=tool, sensor_frame=sensor, gravity=gravity)


class PlantDivergence(SimulationDiverged):
    """The plant state became non-finite or left its envelope (|qd| > qd_max)."""


class BackendNotInstalled(HfpcError, ImportError):
    """The simulator behind a backend is not installed; the message names the pip extra."""

    def __init__(self, name: str, module: str, extra: str) -> None:
        self.name, self.module, self.extra = name, module, extra
        super().__init__(f"backend {name!r} needs the Python module {module!r}, which is not installed; "
                         f"install it with: pip install 'hfpc-suite[{extra}]'")


class UnknownBackend(HfpcError, ValueError):
    """No backend of that name; the message suggests close matches."""


class Plant(ABC):
    """A torque-controlled fixed-base arm integrated at a fixed step ``dt``.

    Subclasses implement ``_engine_reset``, ``_engine_step``, ``_engine_q_qd``,
    ``_engine_mass_matrix``, ``_engine_gravity``, ``_engine_inverse_dynamics``,
    ``_engine_snapshot`` / ``_engine_restore`` and, for native contact,
    ``_engine_contact_force``.
    """

    name = "abstract"
    native_contact_supported = False

    @classmethod
    def check_options(cls, **options) -> None:
        """The checks of keyword options that need no robot (types and ranges): ``make()`` runs them (each
        plant's ``__init__`` calls this with its own options first) and ``backends.register`` runs them on
        registered ``kwargs``.  A plant with options of its own overrides it and calls ``super()``; a
        keyword not named here is not checked (the robot-dependent checks, e.g. friction's dof, stay in
        ``__init__``)."""
        o = options
        if o.get("friction") is not None and not isinstance(o["friction"], (FrictionParams, StribeckFriction)):
            raise InvalidParameter("friction", o["friction"], "None or a core.plant_models.FrictionParams or "
                                   "StribeckFriction")
        if o.get("sensor") is not None and not isinstance(o["sensor"], SensorParams):
            raise InvalidParameter("sensor", o["sensor"], "None or a core.plant_models.SensorParams")
        if "qd_max" in o and not as_float("qd_max", o["qd_max"]) > 0.0:
            raise InvalidParameter("qd_max", o["qd_max"], "qd_max > 0 rad/s (the joint-speed divergence envelope)")
        if "gravity" in o:
            state_vector("gravity", o["gravity"], 3, finite=True)
        if o.get("tool_frame") is not None and not (isinstance(o["tool_frame"], str) and o["tool_frame"]):
            raise InvalidParameter("tool_frame", o["tool_frame"], "None or a frame name (a non-empty str)")

    def __init__(self, robot: str | os.PathLike | None = None, dt: float = 1e-3, contact: Contact | None = None, *,
                 friction: FrictionParams | None = None, sensor: SensorParams | None = None,
                 qd_max: float = 100.0, gravity=(0.0, 0.0, -9.81), tool_frame: str | None = None) -> None:
        self.dt = as_float("dt", dt)
        if not (0.0 < self.dt <= 0.05):
            raise InvalidParameter("dt", dt, "0 < dt <= 0.05 s")
        Plant.check_options(friction=friction, sensor=sensor, qd_max=qd_max, gravity=gravity, tool_frame=tool_frame)
        self.model = _plant_model(robot, gravity, tool_frame)
        self.gravity_vector = self.model.gravity_vector.copy()
        self.urdf_path = self.model.urdf_path
        self.dof = self.model.dof
        if friction is None:
            friction = FrictionParams.none(self.dof)
        if not isinstance(friction, (FrictionParams, StribeckFriction)) or friction.dof != self.dof:
            raise InvalidParameter("friction", friction, "a core.plant_models.FrictionParams or StribeckFriction "
                                   f"with dof={self.dof}")
        self.friction = friction
        if sensor is None:
            sensor = SensorParams.ideal()
        if not isinstance(sensor, SensorParams):
            raise InvalidParameter("sensor", sensor, "a core.plant_models.SensorParams")
        self.sensor = ForceSensor(sensor, 6)
        self.qd_max = as_float("qd_max", qd_max)
        try:  # compiled tool kinematics for the per-step contact path (revolute serial chains)
            self._kin = SerialChainKernel(self.model.model, self.model.tool_id)
        except InvalidParameter:
            self._kin = None
        # one flat buffer (core.plant_step.PLANT) holds the per-step state of both paths; the
        # attributes below are named views into it
        n = self.dof
        self._noise_on = sensor.noise_std > 0.0
        self._bound = PLANT.bind(n=n, nb=sensor.delay_steps + 1, nz=6 * _NOISE_BLOCK if self._noise_on else 0)
        self._fb = self._bound.alloc()
        self._off = self._bound.off
        self._t_at = int(self._off[_T])  # the clock's index in the buffer (state() reads it with .item)
        self._shape = (n,)
        v = self._bound.views(self._fb)
        self._fv = v
        self._tau_d, self._w_ext, self._f_contact = v.tau_d, v.w_ext, v.f_contact
        self._wrench_meas, self._true_w, self._tau_total, self._fric = v.wrench, v.true_w, v.tau_total, v.fric
        self._J, self._tmp, self._p_tool = v.J, v.tmp, v.p_tool
        self._Jv = self._J[:3]
        v.dt[0], v.qd_max[0] = self.dt, self.qd_max
        self._has_friction = not friction.is_zero
        v.has_friction[0] = float(self._has_friction)
        load_friction(v, friction)  # (2), or the plant-side StribeckFriction (issue 15 item 5)
        v.noise_std[0], v.resolution[0], v.delay[0] = sensor.noise_std, sensor.resolution, sensor.delay_steps
        v.f_range[0] = sensor.force_range  # F/T range: saturation of the force channels
        if self._kin is not None:
            k = self._kin
            v.Rp[:], v.pp[:], v.ax[:], v.Rt[:], v.pt[:] = k.Rp, k.pp, k.ax, k.Rt, k.pt
        self._has_wext = False
        self._noise_left = 0
        self._log = _NO_LOG
        self._log_off = LOG.bind(n=n).off
        #: compiled per-step path (core.plant_step); False selects the readable numpy twin
        self.compiled = self._kin is not None
        self.contact = contact  # validated by the setter; sets the contact fields and sensing

    @property
    def contact(self) -> Contact | None:
        return self._contact

    @contact.setter
    def contact(self, c: Contact | None) -> None:
        """Change the workpiece contact (e.g. a moving or stiffening environment between steps)."""
        if c is not None and not isinstance(c, Contact):
            raise InvalidParameter("contact", c, "None or a backends.base.Contact")
        if c is not None and c.mode == "native" and not self.native_contact_supported:
            raise InvalidParameter("contact", c.mode, f"'analytic' (backend {self.name!r} has no native contact)")
        built = getattr(self, "_contact", _UNSET)
        if built is not _UNSET:  # a change after construction: native contact goes to _engine_set_contact
            c = _contact_change(self, built, c)
        self._contact = c
        v = self._fv
        analytic = c is not None and c.mode == "analytic"
        v.analytic[0] = float(analytic)
        v.contact_on[0] = float(c is not None)
        plane = analytic and is_plane(c.surface)
        v.plane[0] = float(plane)
        if plane:
            v.surf_point[:] = c.surface.point
            v.surf_normal[:] = c.surface._n
        if analytic:
            v.k_e[0], v.b_e[0] = c.k_e, c.b_e
        # the sensor must be sampled every step unless there is no contact and it is ideal
        self._sensing = c is not None or self.sensor.params.noise_std > 0 or self.sensor.params.delay_steps > 0
        v.sensing[0] = float(self._sensing)

    # the plant's clock lives in the buffer (the compiled step advances it)
    _t = property(lambda self: float(self._fb[self._off[_T]]), lambda self, v: self._fb.__setitem__(self._off[_T], v))

    # ------------------------------------------------------------ public API
    def reset(self, q, qd=None) -> None:
        q = self._vec(q, "q")
        qd = np.zeros(self.dof) if qd is None else self._vec(qd, "qd")
        self._t = 0.0
        self._tau_d[:] = 0.0
        self._w_ext[:] = 0.0
        self._has_wext = False
        fv = self._fv
        fv.has_wext[0] = 0.0
        self.sensor.reset()
        fv.sens_k[0] = 0.0
        fv.delay_buf[:] = 0.0
        fv.wrench[:] = 0.0
        self._noise_left = 0
        self._engine_reset(q, qd)
        if self.compiled:
            q, qd = self._engine_q_qd()
            self._fast_contact_and_sense(q, qd)
        else:
            self._update_contact_and_sensor()

    def step(self, tau) -> None:
        if tau.__class__ is not _ND or tau.dtype is not _F8 or tau.shape != self._shape:
            tau = state_vector("tau", tau, self.dof)  # typed error for non-numeric or misshaped input
        if not self.compiled:
            return self._step_reference(tau)
        fb, off = self._fb, self._off
        q, qd = self._engine_q_qd()
        if pre_engine(fb, off, tau, q, qd, self._log, self._log_off):
            self._step_error(1)
        self._engine_advance()
        q, qd = self._engine_q_qd()
        st = post_engine(fb, off, q, qd)
        if st:
            if st != NEED_CONTACT:
                self._step_error(st)
            self._contact_python()
            sense(fb, off)

    def _step_error(self, st: int) -> None:
        """Raise the PlantDivergence of a compiled-step status (core.plant_step.STATUS_TEXT)."""
        raise PlantDivergence(f"joint speed above qd_max={self.qd_max} rad/s" if st == 3 else STATUS_TEXT[st], self._t)

    def _engine_advance(self) -> None:
        """The engine step with the total torque and the sensor-noise bookkeeping of the compiled path (between
        ``pre_engine`` and ``post_engine``; also the per-step callback of ``core.compiled_loop``)."""
        self._engine_step(self._tau_total)
        if self._noise_on and self._sensing:
            if self._noise_left == 0:
                self._refill_noise()
            self._noise_left -= 1

    def _step_reference(self, tau: np.ndarray) -> None:
        """The readable numpy twin of the compiled step (``compiled = False``)."""
        if not all_finite(tau):
            raise PlantDivergence("non-finite torque command", self._t)
        q, qd = self._engine_q_qd()
        tot = self._tau_total
        np.add(tau, self._tau_d, out=tot)
        if self._has_friction:
            tot -= self.friction.torque(qd, self._t, out=self._fric)
        analytic = self._contact is not None and self._contact.mode == "analytic"
        if analytic or self._has_wext:
            if not analytic:  # otherwise self._J is current: computed after the last step
                self._tool_kinematics(q)
            J = self._J
            if analytic:  # tau -= J_v^T f_e, without allocating
                np.matmul(self._f_contact, self._Jv, out=self._tmp)
                tot -= self._tmp
            if self._has_wext:
                np.matmul(self._w_ext, J, out=self._tmp)
                tot += self._tmp
        self._engine_step(tot)
        self._t += self.dt
        q, qd = self._engine_q_qd()
        status = state_status(q, qd, self.qd_max)
        if status == 1:
            raise PlantDivergence("non-finite joint state", self._t)
        if status == 2:
            raise PlantDivergence(f"joint speed above qd_max={self.qd_max} rad/s", self._t)
        if self._sensing:
            self._update_contact_and_sensor()

    def state(self) -> PlantState:
        q, qd = self._engine_q_qd()
        s = _new(PlantState)  # filling __dict__ skips the frozen __init__ (~0.3 us of a ~5 us step)
        d = s.__dict__
        d["t"] = self._fb.item(self._t_at)
        d["q"] = q.copy()
        d["qd"] = qd.copy()
        return s

    @property
    def t(self) -> float:
        return self._t

    def tool_wrench(self) -> np.ndarray:
        """Measured wrench [f; m] (world frame, about the tool point) the tool exerts on the workpiece."""
        return self._wrench_meas.copy()

    def contact_force_true(self) -> np.ndarray:
        """Noise-free contact force (3,) the tool exerts on the workpiece."""
        return self._f_contact.copy()

    def mass_matrix(self, q) -> np.ndarray:
        return self._engine_mass_matrix(self._vec(q, "q"))

    def gravity(self, q) -> np.ndarray:
        return self._engine_gravity(self._vec(q, "q"))

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        return self._engine_inverse_dynamics(self._vec(q, "q"), self._vec(qd, "qd"), self._vec(qdd, "qdd"))

    def set_joint_disturbance(self, tau_d) -> None:
        """Additive joint torque disturbance (actuator side) held until changed."""
        self._tau_d[:] = self._vec(tau_d, "tau_d")

    def set_external_wrench(self, w) -> None:
        """External wrench [f; m] (world frame) applied *to the robot* at the tool point."""
        w = np.asarray(w, dtype=np.float64)
        if w.shape != (6,) or not np.all(np.isfinite(w)):
            raise InvalidShape("w", w, "a finite 6-vector")
        self._w_ext[:] = w
        self._has_wext = bool(np.any(w))
        self._fv.has_wext[0] = float(self._has_wext)

    def snapshot(self) -> dict:
        snap = {"t": self._t, "tau_d": self._tau_d.copy(), "w_ext": self._w_ext.copy(),
                "f_contact": self._f_contact.copy(), "wrench": self._wrench_meas.copy(),
                "engine": self._engine_snapshot()}
        if self.compiled:
            fv = self._fv
            snap["sensor"] = {"rng": self.sensor._rng.bit_generator.state, "buf": fv.delay_buf.copy(),
                              "k": float(fv.sens_k[0]), "noise": fv.noise.copy(), "pos": float(fv.noise_pos[0]),
                              "left": self._noise_left}
        else:
            snap["sensor"] = self.sensor.get_state()
        return snap

    def restore(self, snap: dict) -> None:
        self._t = snap["t"]
        self._tau_d[:] = snap["tau_d"]
        self._w_ext[:] = snap["w_ext"]
        self._has_wext = bool(np.any(self._w_ext))
        self._fv.has_wext[0] = float(self._has_wext)
        self._f_contact[:] = snap["f_contact"]
        self._wrench_meas[:] = snap["wrench"]
        s = snap["sensor"]
        if self.compiled:
            fv = self._fv
            self.sensor._rng.bit_generator.state = s["rng"]
            fv.delay_buf[:] = s["buf"]
            fv.sens_k[0] = s["k"]
            fv.noise[:] = s["noise"]
            fv.noise_pos[0] = s["pos"]
            self._noise_left = s["left"]
        else:
            self.sensor.set_state(s)
        self._engine_restore(snap["engine"])
        self._tool_kinematics(self._engine_q_qd()[0])

    def versions(self) -> dict:
        return {}

    def close(self) -> None:  # noqa: B027 - optional hook, default no-op
        """Release engine resources (idempotent)."""

    def __enter__(self) -> Plant:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------- internals
    def _vec(self, v, name: str) -> np.ndarray:
        return state_vector(name, v, self.dof, finite=True)

    def _update_contact_and_sensor(self) -> None:
        """Readable twin of :func:`core.plant_step.post_engine`'s contact and sensor part."""
        c = self._contact
        if c is None:
            self._f_contact[:] = 0.0
        elif c.mode == "analytic":
            q, qd = self._engine_q_qd()
            self._tool_kinematics(q)
            v = self._J[:3] @ qd
            self._f_contact[:] = c.surface.contact_wrench(self._p_tool, v, c.k_e, c.b_e)
        else:
            self._f_contact[:] = self._engine_contact_force()
        tw = self._true_w
        tw[:3] = self._f_contact
        self._wrench_meas[:] = self.sensor.sample(tw)

    def _fast_contact_and_sense(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Contact and sensor at the current state through the compiled path (reset)."""
        fb, off = self._fb, self._off
        if self._noise_on:
            if self._noise_left == 0:
                self._refill_noise()
            self._noise_left -= 1
        if self._contact is None:
            self._f_contact[:] = 0.0
        elif contact_update(fb, off, q, qd):
            self._contact_python()
        sense(fb, off)

    def _contact_python(self) -> None:
        """Contact force of a non-plane analytic surface (kinematics already current) or of the engine."""
        c = self._contact
        if c.mode == "analytic":
            self._f_contact[:] = c.surface.contact_wrench(self._p_tool, self._fv.v_tool, c.k_e, c.b_e)
        else:
            self._f_contact[:] = self._engine_contact_force()

    def _refill_noise(self) -> None:
        """Next block of sensor noise, drawn from the sensor's seeded generator in the twin's order."""
        self._fv.noise[:] = self.sensor.draw(_NOISE_BLOCK)
        self._fv.noise_pos[0] = 0.0
        self._noise_left = _NOISE_BLOCK

    def _tool_kinematics(self, q: np.ndarray) -> None:
        """Tool position and Jacobian at q into ``self._p_tool`` / ``self._J`` (shared model)."""
        if self._kin is not None:
            tool_kinematics(self._fb, self._off, np.ascontiguousarray(q, dtype=np.float64))
        else:
            self._p_tool[:] = self.model.fk(q)[0]
            self._J[:] = self.model.jacobian(q)

    # ------------------------------------------------------- runner fast path
    def _views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, measured wrench) as internal buffers, valid until the next step (the runner reads them)."""
        q, qd = self._engine_q_qd()
        return q, qd, self._wrench_meas

    def _attach_log(self, data: np.ndarray | None, log_every: int = 1) -> bool:
        """Let the compiled step write the runner's base log columns into ``data`` (None detaches).

        Columns per row (:data:`core.plant_step.LOG`): t, q, qd, tau, measured force (3), true force (3), written
        before the engine step of every ``log_every``-th step.  Returns False when the
        compiled path is off (the runner then logs itself).
        """
        fv = self._fv
        if data is None or not self.compiled:
            self._log = _NO_LOG
            fv.log_on[0] = 0.0
            return False
        width = int(self._log_off[-1])
        if data.ndim != 2 or data.dtype != np.float64 or data.shape[1] < width:
            raise InvalidShape("data", data.shape, f"a float64 (rows, >= {width}) array")
        self._log = data
        fv.log_on[0], fv.log_every[0], fv.log_k[0] = 1.0, float(log_every), 0.0
        fv.log_row[0], fv.log_rows[0] = 0.0, float(data.shape[0])
        return True

    def _log_rows(self) -> int:
        return int(self._fv.log_row[0])

    # ----------------------------------------------------------- engine hooks
    @abstractmethod
    def _engine_reset(self, q: np.ndarray, qd: np.ndarray) -> None: ...

    @abstractmethod
    def _engine_step(self, tau_total: np.ndarray) -> None:
        """Advance one step ``dt`` with the total joint torque (friction, contact, disturbances included)."""

    @abstractmethod
    def _engine_q_qd(self) -> tuple[np.ndarray, np.ndarray]:
        """Current (q, qd) (may be internal buffers; callers copy)."""

    @abstractmethod
    def _engine_mass_matrix(self, q: np.ndarray) -> np.ndarray: ...

    @abstractmethod
    def _engine_gravity(self, q: np.ndarray) -> np.ndarray: ...

    @abstractmethod
    def _engine_inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray: ...

    @abstractmethod
    def _engine_snapshot(self) -> object: ...

    @abstractmethod
    def _engine_restore(self, snap: object) -> None: ...

    def _engine_contact_force(self) -> np.ndarray:
        raise NotImplementedError(f"backend {self.name!r} has no native contact")
