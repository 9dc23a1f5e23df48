"""1-DOF normal-direction force plant (the paper's Simulink force model) and its runner.

Normal coordinate x grows INTO the workpiece; contact when ``x_m > x_e``; the contact
force (38) is the force the tool exerts on the workpiece, positive when pressing.

Per step k (t = k dt)::

    env   = environment(t)                         k_e, b_e, x_e (events: step or ramp)
    f_e   = contact(x_m, xd_m, env)                (38), clamped >= 0 by default
    f_m   = sensor(f_e)                            noise, quantisation, optional delay
    x_c   = controller.step(f_m, x_m, xd_m, f_d(t))
    x_m, xd_m <- servo(x_c)                        ideal or 2nd-order position loop

Servo models (:class:`ServoModel`):

* ``"ideal"``: ``x_m[k+1] = x_c[k]``, ``xd_m[k+1] = (x_c[k] - x_m[k]) / dt``;
* ``"servo"``: ``xdd = w^2 (x_c - x) - 2 zeta w xd - f_e / m_load`` (the load term only
  if ``load_mass`` is given; default: the position loop is stiff and rejects the
  contact load), discretised exactly (ZOH of x_c and f_e over the step).

Bitwise deterministic given the sensor seed (noise is drawn once per run from
``numpy.random.default_rng(seed)``).  Non-finite plant state raises
:class:`core.errors.SimulationDiverged`.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from backends.reference.force1d_kernel import SERVO, law_of, ramp_array, run_loop
from core._validate import as_float, check_force_setpoint, check_int, check_range
from core.errors import InvalidParameter, SimulationDiverged
from core.force.contact import contact_force_scalar
from core.force.params import ContactParams

__all__ = [
    "Ramp",
    "EnvironmentEvent",
    "SensorModel",
    "ServoModel",
    "ForcePlant1D",
    "run_force_1d",
    "COLUMNS",
    "STATS",
]

#: steps simulated by run_force_1d in this process (read by the benchmarks)
STATS = {"steps": 0}

COLUMNS = ("t", "f_e", "f_d", "x_m", "x_c", "x_d", "K_d", "B_d", "k_e_hat", "x_e_hat", "b_e_hat",
           "f_meas", "xd_m", "e", "e_f", "M_d", "k_e", "b_e", "x_e", "in_contact")
_SIG = ("x_d", "K_d", "B_d", "k_e_hat", "x_e_hat", "b_e_hat", "e", "e_f", "M_d", "in_contact")


def _ramp_value(v0: float, changes: tuple, t: float) -> float:
    v = v0
    for t0, dur, v1 in changes:
        if t < t0:
            break
        if dur > 0.0 and t < t0 + dur:
            return v + (v1 - v) * (t - t0) / dur
        v = v1
    return v


@dataclass(frozen=True)
class Ramp:
    """Piecewise-linear schedule: starts at ``v0``; each change ``(t0, duration, v1)`` ramps
    linearly to ``v1`` over ``[t0, t0 + duration]`` (duration 0 is a step at t0).  Callable."""

    v0: float
    changes: tuple = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "v0", as_float("v0", self.v0))
        out, last = [], -math.inf
        for ch in self.changes:
            if len(ch) != 3:
                raise InvalidParameter("changes", self.changes, "tuples (t0, duration, v1)")
            t0, dur, v1 = as_float("t0", ch[0]), as_float("duration", ch[1]), as_float("v1", ch[2])
            check_range("duration", dur, lo=0.0, lo_open=False)
            if t0 < last:
                raise InvalidParameter("t0", t0, f"changes sorted and non-overlapping (t0 >= {last})")
            last = t0 + dur
            out.append((t0, dur, v1))
        object.__setattr__(self, "changes", tuple(out))

    def __call__(self, t: float) -> float:
        return _ramp_value(self.v0, self.changes, t)


@dataclass(frozen=True)
class EnvironmentEvent:
    """At ``t0`` the environment parameters given (not None) ramp linearly to their new values
    over ``duration`` seconds (0 = ideal step)."""

    t0: float
    duration: float = 0.0
    k_e: float | None = None
    b_e: float | None = None
    x_e: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "t0", as_float("t0", self.t0))
        d = as_float("duration", self.duration)
        check_range("duration", d, lo=0.0, lo_open=False)
        object.__setattr__(self, "duration", d)
        for name, lo in (("k_e", 0.0), ("b_e", None), ("x_e", None)):
            v = getattr(self, name)
            if v is not None:
                v = as_float(name, v)
                if lo is not None:
                    check_range(name, v, lo=lo)
                elif name == "b_e":
                    check_range(name, v, lo=0.0, lo_open=False)
                object.__setattr__(self, name, v)


@dataclass(frozen=True)
class SensorModel:
    """Force sensor: ``f_m = Q(f_e + noise)`` delayed by ``delay_steps`` samples.

    noise_std [N] >= 0 (default 0); resolution [N] >= 0, quantisation to the nearest
    multiple (default 0 = none; the platform's sensor is 0.05 N); delay_steps >= 0
    (default 0; 1 = one-cycle delay); seed of the noise.
    """

    noise_std: float = 0.0
    resolution: float = 0.0
    delay_steps: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("noise_std", "resolution"):
            v = as_float(name, getattr(self, name))
            check_range(name, v, lo=0.0, lo_open=False)
            object.__setattr__(self, name, v)
        check_int("delay_steps", self.delay_steps, lo=0, hi=1000)
        check_int("seed", self.seed, lo=0)


@dataclass(frozen=True)
class ServoModel:
    """Position servo between x_c and x_m: ``"ideal"`` or ``"servo"`` (2nd order).

    bandwidth_hz > 0 (default 50 Hz: a typical industrial joint position loop, well
    above the ~10 Hz closed force loop), damping > 0 (default 0.7), load_mass [kg] > 0
    or None (default: stiff loop, no contact load on the servo).
    """

    kind: str = "ideal"
    bandwidth_hz: float = 50.0
    damping: float = 0.7
    load_mass: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("ideal", "servo"):
            raise InvalidParameter("kind", self.kind, "'ideal' or 'servo'")
        for name in ("bandwidth_hz", "damping"):
            v = as_float(name, getattr(self, name))
            check_range(name, v, lo=0.0)
            object.__setattr__(self, name, v)
        if self.load_mass is not None:
            v = as_float("load_mass", self.load_mass)
            check_range("load_mass", v, lo=0.0)
            object.__setattr__(self, "load_mass", v)


@dataclass
class ForcePlant1D:
    """The 1-DOF normal-direction plant: servo + contact (38) + environment events + sensor."""

    contact: ContactParams = field(default_factory=ContactParams)
    events: tuple = ()
    servo: ServoModel = field(default_factory=ServoModel)
    sensor: SensorModel = field(default_factory=SensorModel)
    x0: float | None = None
    v0: float = 0.0
    clamp: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.contact, ContactParams):
            raise InvalidParameter("contact", self.contact, "a ContactParams")
        evs = tuple(self.events)
        for ev in evs:
            if not isinstance(ev, EnvironmentEvent):
                raise InvalidParameter("events", self.events, "a tuple of EnvironmentEvent")
        self.events = tuple(sorted(evs, key=lambda ev: ev.t0))
        for name in ("k_e", "b_e", "x_e"):
            ch, last = [], -math.inf
            for ev in self.events:
                v = getattr(ev, name)
                if v is not None:
                    if ev.t0 < last:
                        raise InvalidParameter("events", self.events, f"non-overlapping changes of {name}")
                    ch.append((ev.t0, ev.duration, v))
                    last = ev.t0 + ev.duration
            setattr(self, "_" + name, tuple(ch))
        self.x0 = self.contact.x_e if self.x0 is None else as_float("x0", self.x0)
        self.v0 = as_float("v0", self.v0)

    def environment(self, t: float) -> tuple[float, float, float]:
        """(k_e, b_e, x_e) at time t."""
        c = self.contact
        return (_ramp_value(c.k_e, self._k_e, t), _ramp_value(c.b_e, self._b_e, t),
                _ramp_value(c.x_e, self._x_e, t))

    def _servo_matrices(self, dt: float):
        from scipy.linalg import expm

        s = self.servo
        w = 2.0 * math.pi * s.bandwidth_hz
        a = np.array([[0.0, 1.0], [-w * w, -2.0 * s.damping * w]])
        b = np.array([[0.0, 0.0], [w * w, -1.0 / s.load_mass if s.load_mass else 0.0]])
        aug = np.zeros((4, 4))
        aug[:2, :2] = a * dt
        aug[:2, 2:] = b * dt
        ea = expm(aug)
        return ea[:2, :2].copy(), ea[:2, 2:].copy()


def run_force_1d(controller: Any, plant: ForcePlant1D, f_d_schedule: float | Callable[[float], float],
                 T: float, dt: float, *, compiled: bool = True) -> pd.DataFrame:
    """Closed loop of a ForceController on the 1-DOF plant for ``T`` seconds at step ``dt``.

    Returns a DataFrame with column ``t`` first, then f_e (true contact force), f_d,
    x_m, x_c, x_d, K_d, B_d, k_e_hat, x_e_hat, b_e_hat, f_meas, xd_m, e, e_f, M_d,
    k_e, b_e, x_e, in_contact; one row per control step (t = 0, dt, ..., < T).
    Raises :class:`SimulationDiverged` on non-finite plant or controller state, and
    :class:`InvalidParameter` for a controller built for another ``dt``.

    Kernel-backed controllers (:mod:`core.force.controllers`) run the whole loop in one
    compiled call (:mod:`backends.reference.force1d_kernel`); ``compiled=False`` or any
    other controller object runs the readable loop below (the twin, bitwise equal).
    """
    T, dt, fd_fun, n = _checked(controller, plant, f_d_schedule, T, dt)
    sens = plant.sensor
    noise = (np.random.default_rng(sens.seed).normal(0.0, sens.noise_std, n) if sens.noise_std > 0
             else np.zeros(n))
    STATS["steps"] += n
    law = law_of(controller) if compiled else None
    if law is not None:
        return _run_compiled(law, controller, plant, f_d_schedule, fd_fun, n, dt, noise)
    return _run_python(controller, plant, fd_fun, n, dt, noise)


def _checked(controller, plant, f_d_schedule, T, dt):
    """run_force_1d's input checks: (T, dt, f_d function, steps)."""
    T = as_float("T", T)
    dt = as_float("dt", dt)
    check_range("T", T, lo=0.0)
    check_range("dt", dt, lo=0.0)
    if not isinstance(plant, ForcePlant1D):
        raise InvalidParameter("plant", plant, "a backends.reference.force1d.ForcePlant1D")
    if not (callable(getattr(controller, "step", None)) and callable(getattr(controller, "reset", None))):
        raise InvalidParameter("controller", controller, "a ForceController: reset(x_m, xd_m), step(f, x, xd, f_d)")
    cdt = getattr(controller, "dt", None)
    if isinstance(cdt, (int, float)) and not isinstance(cdt, bool) and abs(float(cdt) - dt) > 1e-12 * dt:
        raise InvalidParameter("controller.dt", cdt, f"the loop's step dt = {dt} (build the controller with it)")
    if callable(f_d_schedule):
        fd_fun = f_d_schedule
    else:
        fd_const = check_force_setpoint("f_d", f_d_schedule)

        def fd_fun(t: float) -> float:
            return fd_const
    return T, dt, fd_fun, int(round(T / dt))


def _schedule(v0: float, changes: tuple, n: int, dt: float) -> np.ndarray:
    out = np.empty(n)
    ch = np.asarray(changes, dtype=np.float64).reshape(-1, 3)
    ramp_array(float(v0), ch, n, dt, out)
    return out


def _compiled_inputs(plant, f_d_schedule, fd_fun, n, dt):
    """(env, fd, servo) arrays of the compiled loop (shared with ``backends.reference.ensemble``)."""
    c = plant.contact
    env = np.stack([_schedule(c.k_e, plant._k_e, n, dt), _schedule(c.b_e, plant._b_e, n, dt),
                    _schedule(c.x_e, plant._x_e, n, dt)])
    if isinstance(f_d_schedule, Ramp):
        fd = _schedule(f_d_schedule.v0, f_d_schedule.changes, n, dt)
    elif callable(f_d_schedule):
        fd = np.array([float(fd_fun(k * dt)) for k in range(n)], dtype=np.float64)
    else:
        fd = np.full(n, float(fd_fun(0.0)))
    sb = SERVO.bind()
    servo = sb.alloc()
    if plant.servo.kind != "ideal":
        sv = sb.views(servo)
        sv.kind[0] = 1.0
        sv.phi[:], sv.gam[:] = plant._servo_matrices(dt)
    return env, fd, servo


def _run_compiled(law, controller, plant, f_d_schedule, fd_fun, n, dt, noise) -> pd.DataFrame:
    code, cbuf, sidx = law
    env, fd, servo = _compiled_inputs(plant, f_d_schedule, fd_fun, n, dt)
    out = np.empty((n, len(COLUMNS)))
    x, v = float(plant.x0), float(plant.v0)
    controller.reset(x, v)
    sens = plant.sensor
    st, k, x, v = run_loop(code, controller.buffer, sidx, out, env, fd, noise, float(sens.resolution),
                           int(sens.delay_steps), np.zeros(n), servo, x, v, bool(plant.clamp), dt)
    if st == 1:
        raise SimulationDiverged(f"{getattr(controller, 'kind', 'force')} force controller: non-finite command",
                                 t=k * dt)
    if st == 2:
        raise SimulationDiverged("1-DOF force plant state", t=k * dt + dt, detail=f"x_m={x!r}, xd_m={v!r}")
    return pd.DataFrame(out, columns=list(COLUMNS))


def _run_python(controller, plant, fd_fun, n, dt, noise) -> pd.DataFrame:
    """The readable loop (twin of the compiled one)."""
    sens = plant.sensor
    res = sens.resolution
    delay = int(sens.delay_steps)
    hist = [0.0] * delay  # f_meas[k] = f_sensor[k - delay], zero before the start
    ideal = plant.servo.kind == "ideal"
    if not ideal:
        phi, gam = plant._servo_matrices(dt)
        p00, p01, p10, p11 = (float(v) for v in phi.ravel())
        g00, g01, g10, g11 = (float(v) for v in gam.ravel())
    out = np.empty((n, len(COLUMNS)))
    x, v = float(plant.x0), float(plant.v0)
    clamp = bool(plant.clamp)
    controller.reset(x, v)
    for k in range(n):
        t = k * dt
        ke, be, xe = plant.environment(t)
        f = contact_force_scalar(x, v, ke, be, xe, clamp)
        fs = f + noise[k]
        if res > 0.0:
            fs = res * math.floor(fs / res + 0.5)
        if delay:
            hist.append(fs)
            fm = hist.pop(0)
        else:
            fm = fs
        fd = float(fd_fun(t))
        xc = controller.step(fm, x, v, fd)
        sig = controller.signals
        out[k] = (t, f, fd, x, xc, sig["x_d"], sig["K_d"], sig["B_d"], sig["k_e_hat"], sig["x_e_hat"],
                  sig["b_e_hat"], fm, v, sig["e"], sig["e_f"], sig["M_d"], ke, be, xe, sig["in_contact"])  # COLUMNS
        if ideal:
            v = (xc - x) / dt
            x = xc
        else:
            x, v = (p00 * x + p01 * v + g00 * xc + g01 * f, p10 * x + p11 * v + g10 * xc + g11 * f)
        if not (math.isfinite(x) and math.isfinite(v)) or abs(x) > 1e3:
            raise SimulationDiverged("1-DOF force plant state", t=t + dt, detail=f"x_m={x!r}, xd_m={v!r}")
    return pd.DataFrame(out, columns=list(COLUMNS))
