"""Fixed-step closed-loop runner: drives any plant with any joint controller.

The runner is engine-neutral: it only needs an object with the ``Plant``
interface of ``backends.base`` (``reset``, ``step``, ``state``,
``tool_wrench``, ``set_joint_disturbance``, ``set_external_wrench``, ``dt``,
``dof``), so it lives in ``core`` without importing any simulator.

The controller follows the ``JointController`` protocol of
docs/ARCHITECTURE.md: ``reset(t, q, qd)`` and ``__call__(t, q, qd, wrench, out)``.
If it has ``signal_names`` (tuple of str) and ``signals(out)`` (writes that many
floats), those are logged too.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from core._validate import as_float, check_controller_dt, check_int, real_array
from core.errors import InvalidParameter, SimulationDiverged
from core.plant_step import LOG

__all__ = ["Disturbance", "run_closed_loop", "STATS"]

#: steps simulated by run_closed_loop in this process (read by the benchmarks, e.g. ``paper_repro.bench``)
STATS = {"steps": 0}


@dataclass(frozen=True)
class Disturbance:
    """A joint-torque and/or tool-wrench disturbance active on [t_start, t_start + duration).

    The paper injects disturbances at 7 s for 2 s and at 26.5 s for 1.5 s.
    ``ramp`` (s) smooths on- and off-set with a linear ramp (0 = a step).
    """

    t_start: float
    duration: float
    tau: tuple | np.ndarray | None = None
    wrench: tuple | np.ndarray | None = None
    ramp: float = 0.0
    _tau: np.ndarray = field(init=False, repr=False, compare=False)
    _w: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "t_start", as_float("t_start", self.t_start))
        d = as_float("duration", self.duration)
        if d <= 0:
            raise InvalidParameter("duration", d, "duration > 0")
        object.__setattr__(self, "duration", d)
        r = as_float("ramp", self.ramp)
        if r < 0 or 2 * r > d:
            raise InvalidParameter("ramp", r, f"0 <= ramp <= duration/2 = {d / 2}")
        object.__setattr__(self, "ramp", r)
        tau = None if self.tau is None else real_array("tau", self.tau, "a finite 1-D joint-torque vector")
        w = None if self.wrench is None else real_array("wrench", self.wrench, "a finite 6-vector [f; m]")
        if tau is None and w is None:
            raise InvalidParameter("tau/wrench", None, "at least one of tau, wrench")
        if w is not None and (w.shape != (6,) or not np.all(np.isfinite(w))):
            raise InvalidParameter("wrench", self.wrench, "a finite 6-vector [f; m]")
        if tau is not None and (tau.ndim != 1 or not np.all(np.isfinite(tau))):
            raise InvalidParameter("tau", self.tau, "a finite 1-D joint-torque vector")
        object.__setattr__(self, "_tau", tau)
        object.__setattr__(self, "_w", w)

    def weight(self, t: float) -> float:
        """0 outside the window, 1 inside, linear on the ramps."""
        a = t - self.t_start
        if a < 0 or a >= self.duration:
            return 0.0
        if self.ramp == 0:
            return 1.0
        return min(1.0, a / self.ramp, (self.duration - a) / self.ramp)


_PLANT_API = ("reset", "step", "state", "tool_wrench", "contact_force_true", "set_joint_disturbance",
              "set_external_wrench")


def _available_memory() -> int:
    """Bytes of physical memory available now (MemAvailable), else total physical memory."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 1 << 62


def _check_inputs(plant, controller, T: float, log_every: int):
    for name in _PLANT_API:
        if not callable(getattr(plant, name, None)):
            raise InvalidParameter("plant", plant, f"a Plant object (backends.make(...)) with a {name}() method")
    dt = getattr(plant, "dt", None)
    dof = getattr(plant, "dof", None)
    if not isinstance(dt, float) or not dt > 0 or not isinstance(dof, int):
        raise InvalidParameter("plant", plant, "a Plant object with float dt > 0 and int dof")
    if not callable(controller) or not callable(getattr(controller, "reset", None)):
        raise InvalidParameter("controller", controller,
                               "a JointController: reset(t, q, qd) and __call__(t, q, qd, wrench, out)")
    check_controller_dt(controller, dt)
    steps = int(round(T / dt))
    if steps < 1:
        raise InvalidParameter("T", T, f"T >= the plant's step dt = {dt} (at least one control step)")
    names = tuple(getattr(controller, "signal_names", ()))
    n_rows = (steps + log_every - 1) // log_every
    cols = LOG.bind(n=dof).size + len(names)
    need = n_rows * cols * 8 * 2  # the log and the DataFrame built from it
    avail = _available_memory()
    if need > avail:
        raise InvalidParameter("T", T, f"a log that fits in memory: {n_rows} rows x {cols} columns need "
                               f"{need / 2**30:.3g} GiB, {avail / 2**30:.3g} GiB available; shorten T or raise "
                               "log_every")
    return dt, dof, steps, names, n_rows, cols


def _disturbance_schedule(disturbances, steps: int, dt: float, dof: int):
    """Per-step (tau_d, w_ext) of the disturbances and the steps at which they change (the
    runner calls the plant's setters only there).

    The same floating-point operations, in the same order, as summing ``weight(t) * tau``
    over the disturbances at every step (a zero weight adds nothing).
    """
    t = np.zeros(steps)  # the plant's clock: t_k = t_{k-1} + dt, accumulated (not k * dt)
    np.add.accumulate(np.full(steps - 1, dt), out=t[1:])
    tau_d = np.zeros((steps, dof))
    w_ext = np.zeros((steps, 6))
    for d in disturbances:
        a = t - d.t_start
        inside = (a >= 0) & (a < d.duration)
        if d.ramp == 0:
            wgt = np.where(inside, 1.0, 0.0)
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                wgt = np.where(inside, np.minimum(np.minimum(1.0, a / d.ramp), (d.duration - a) / d.ramp), 0.0)
        on = wgt != 0.0
        if d._tau is not None:
            tau_d[on] += wgt[on, None] * d._tau
        if d._w is not None:
            w_ext[on] += wgt[on, None] * d._w
    change = np.ones(steps, dtype=bool)
    change[1:] = np.any(tau_d[1:] != tau_d[:-1], axis=1) | np.any(w_ext[1:] != w_ext[:-1], axis=1)
    return tau_d, w_ext, change


def run_closed_loop(plant, controller, T: float, q0, qd0=None, *, disturbances=(), log_every: int = 1,
                    on_step=None, compiled: bool | None = None) -> pd.DataFrame:
    """Simulate ``T`` seconds and return a DataFrame (column ``t`` first).

    One row per logged control step ``k`` (``t_k = k dt``, ``k < T/dt``): the state
    measured at ``t_k``, the torque computed from it (held during the step) and
    the controller's signals of that step.

    Columns: ``t, q1..qn, qd1..qdn, tau1..taun, fx, fy, fz`` (measured force the
    tool exerts on the workpiece), ``fx_true, fy_true, fz_true``, then the
    controller's ``signal_names``.  ``on_step(k, t, plant)`` is called before each
    control step (scenario events such as a moving environment).  A diverging
    plant raises :class:`core.errors.SimulationDiverged`.

    Checked up front (:class:`core.errors.InvalidParameter`): ``T`` (at least one step,
    a log that fits in memory), ``log_every``, the plant and controller objects, a
    controller ``dt`` different from the plant's, the disturbances.  The log is
    preallocated and the DataFrame built once at the end; plants of ``backends.base``
    write the state columns from their compiled step and the runner reads their
    internal buffers (``state()`` stays a copy for users).

    ``compiled``: None (default) runs the whole loop as one compiled call
    (:mod:`core.compiled_loop`) when the plant and controller allow it (a plant of
    ``backends.base`` on its compiled path and a fused ``HybridController``), bitwise equal
    to the per-step loop; False forces the per-step loop (the readable twin); True
    requires the compiled loop (``InvalidParameter`` when the inputs do not allow it).
    """
    T = as_float("T", T)
    if not T > 0:
        raise InvalidParameter("T", T, "T > 0")
    log_every = check_int("log_every", log_every, 1)
    if on_step is not None and not callable(on_step):
        raise InvalidParameter("on_step", on_step, "None or a callable on_step(k, t, plant)")
    if compiled not in (None, True, False):
        raise InvalidParameter("compiled", compiled, "None (automatic), True or False")
    dt, dof, steps, names, n_rows, cols = _check_inputs(plant, controller, T, log_every)
    n = dof
    for d in disturbances:
        if not isinstance(d, Disturbance):
            raise InvalidParameter("disturbances", d, "a sequence of core.runner.Disturbance")
        if d._tau is not None and d._tau.shape != (dof,):
            raise InvalidParameter("disturbances.tau", d.tau, f"shape ({dof},)")
    data = np.empty((n_rows, cols))
    sig = names and callable(getattr(controller, "signals", None))
    if names and not sig:
        raise InvalidParameter("controller", controller, "a signals(out) method (it declares signal_names)")
    plant.reset(q0, qd0)
    st = plant.state()
    controller.reset(st.t, st.q, st.qd)
    tau = np.zeros(dof)
    dist = _disturbance_schedule(disturbances, steps, dt, dof) if disturbances else None
    views = getattr(plant, "_views", None)
    attach = getattr(plant, "_attach_log", None)
    fast = callable(views) and callable(attach) and attach(data, log_every)
    whole = fast and compiled is not False and _whole_loop_ok(plant, controller, names)
    if compiled and not whole:
        if fast:
            attach(None)
        raise InvalidParameter("compiled", compiled, "False or None for this plant/controller (the compiled loop "
                               "needs a backends.base plant on its compiled path and a fused HybridController)")
    STATS["steps"] += steps
    try:
        if whole:
            _loop_whole(plant, controller, steps, log_every, data, n, dist, on_step, tau)
            rows = plant._log_rows()
            if rows != n_rows:
                raise SimulationDiverged(f"log rows {rows} != {n_rows}", plant.t)
        elif fast:
            _loop_fast(plant, controller, steps, log_every, data, names, n, dist, on_step, tau)
            rows = plant._log_rows()
            if rows != n_rows:
                raise SimulationDiverged(f"log rows {rows} != {n_rows}", plant.t)
        else:
            _loop_python(plant, controller, steps, log_every, data, names, n, dist, on_step, tau)
    finally:
        if fast:
            attach(None)
    columns = (["t"] + [f"q{i + 1}" for i in range(n)] + [f"qd{i + 1}" for i in range(n)]
               + [f"tau{i + 1}" for i in range(n)] + ["fx", "fy", "fz", "fx_true", "fy_true", "fz_true"]
               + list(names))
    return pd.DataFrame(data, columns=columns)


def _whole_loop_ok(plant, controller, names) -> bool:
    """The plant and controller allow :func:`core.compiled_loop.closed_loop` (by type name: importing
    core.hybrid here would import the force laws for every plain run)."""
    ct = type(controller)
    if ct.__module__ != "core.hybrid" or ct.__name__ != "HybridController":
        return False
    if not (getattr(controller, "fused", False) and controller.mode == "admittance"):
        return False
    return (callable(getattr(plant, "_engine_advance", None)) and len(names) == controller._SIG_XI + controller.dof
            and plant.compiled)


def _loop_whole(plant, controller, steps, log_every, data, n, dist, on_step, tau):
    """The whole run in one compiled call (twin: :func:`_loop_fast`)."""
    from core.compiled_loop import ERR_CALLBACK, ERR_CONTROLLER, ERR_TORQUE, closed_loop, make_callback
    from core.hybrid import _STATUS

    q, qd, wrench = plant._views()
    if dist is not None:
        tau_d, w_ext, change = dist
    else:
        tau_d, w_ext, change = np.zeros((1, n)), np.zeros((1, 6)), np.zeros(steps, dtype=bool)
    cb, holder = make_callback(plant, on_step, q, qd)
    c = controller
    out = np.zeros(2, dtype=np.int64)
    err = closed_loop(steps, plant.t, plant.dt, log_every, q, qd, wrench, tau, plant._fb, plant._off, plant._log,
                      plant._log_off, LOG.bind(n=n).size, c._SIG_E, c._SIG_XI, tau_d, w_ext, change,
                      on_step is not None, cb, c._MD, c._B, c._TK, c._HS, c._OFF, c.force_controller.buffer, c._W,
                      c._C, c._last_q, out)
    if dist is not None:  # the plant's Python-side flag of the wrench set last (its setter's twin)
        plant._has_wext = bool(plant._fv.has_wext[0])
    if not err:
        return
    if err == ERR_CALLBACK:
        raise holder["exc"]
    if err == ERR_CONTROLLER:  # the plant's clock is the step's t (as in HybridController.__call__)
        raise SimulationDiverged(_STATUS.get(int(out[1]), "hybrid step failed"), plant.t)
    plant._step_error(1 if err == ERR_TORQUE else int(out[1]))
    raise AssertionError(f"unreachable: plant step error {err} not raised")  # pragma: no cover


def _loop_fast(plant, controller, steps, log_every, data, names, n, dist, on_step, tau):
    """Plants of backends.base: the compiled step writes t, q, qd, tau, forces of each logged row."""
    q, qd, wrench = plant._views()
    sig_rows = data[:, LOG.bind(n=n).size:]
    dt = plant.dt
    step = plant.step
    signals = controller.signals if names else None
    if dist is not None:
        tau_d, w_ext, change = dist
    t = plant.t
    for k in range(steps):
        if k:
            t += dt  # the plant's own clock update, so t == plant.t bitwise
        if on_step is not None:
            on_step(k, t, plant)
        if dist is not None and change[k]:
            plant.set_joint_disturbance(tau_d[k])
            plant.set_external_wrench(w_ext[k])
        controller(t, q, qd, wrench, tau)
        if signals is not None and k % log_every == 0:
            signals(sig_rows[k // log_every])
        step(tau)


def _loop_python(plant, controller, steps, log_every, data, names, n, dist, on_step, tau):
    """Any object with the Plant interface: state copies and a Python log row per step."""
    sig_buf = np.zeros(len(names))
    lay = LOG.bind(n=n)
    row = 0
    if dist is not None:
        tau_d, w_ext, change = dist
    for k in range(steps):
        st = plant.state()
        t = st.t
        if on_step is not None:
            on_step(k, t, plant)
        if dist is not None and change[k]:
            plant.set_joint_disturbance(tau_d[k])
            plant.set_external_wrench(w_ext[k])
        controller(t, st.q, st.qd, plant.tool_wrench(), tau)
        if not np.all(np.isfinite(tau)):
            raise SimulationDiverged("controller produced a non-finite torque", t)
        if k % log_every == 0:
            r = data[row]
            r[lay.slice("t")] = t
            r[lay.slice("q")] = st.q
            r[lay.slice("qd")] = st.qd
            r[lay.slice("tau")] = tau
            r[lay.slice("f_meas")] = plant.tool_wrench()[:3]
            r[lay.slice("f_true")] = plant.contact_force_true()
            if names:
                controller.signals(sig_buf)
                r[lay.size:] = sig_buf
            row += 1
        plant.step(tau)
