"""Set-up of the grinding runs (Figs. 15-18): tasks per path variant, the sweep's readings through ctx, one run.

Path variants (``grinding_path`` axis of paper_repro/space.toml, plus the curved face):

* ``straight`` (primary, the literal reading): Fig. 15's "the robot executed spatial linear
  motion" on the inclined spoke face: ``GrindingTask.spoke(lateral=0)``, seven collinear
  surface points, so the cubic spline is a straight line;
* ``spline_bulge``: the earlier primary, a spline through seven surface points with a
  10 mm lateral bulge (the "cubic-spline interpolation of surface points ... along the
  curved surface" of the set-up text);
* ``curved``: a curved spoke face (ours, for "nearly constant normal grinding force even on
  inclined and curved spoke surfaces"): the same 15 deg inclination plus a convex curvature
  of radius ``R_CURVED`` = 0.5 m along the path (10 mm sag over the 0.2 m path), as a
  ``core.force.contact.SplineSurface`` height field; the path runs through seven points ON
  that surface (the compiled step follows the local normal through ``task.frame_table``).

The reading (:class:`GrindingReading`, ``ctx.reading`` of the :class:`RunContext`; None: the
literal reading; a bad value is ``InvalidParameter``, an unknown field a ``TypeError``):
``disturbance`` (``normal`` | ``tangential`` | ``tool_moment`` | ``joint_torque``), ``path``
(``straight`` | ``spline_bulge``), ``process`` (a ``core.process.ProcessDisturbance`` or None),
``nftsmc`` (overrides of ``NFTSMCParams.paper_fig8``: the ``conv13`` and ``nftsmc_fig8``
readings), ``variants`` (bool, default True: also run the other path's AVIC run, whose rows are
variants; the sweep, which keeps primary rows only, sets it False).  The calibration, the robot
and the sensor-noise seed come from the context (``ctx.cal``, ``ctx.robot``, ``ctx.seeds.sensor``).

Disturbance directions (``grinding_disturbance``; magnitudes ours, the paper prints only the
times): ``normal`` a 20 N pull at the tool along the outward normal; ``tangential`` a 20 N push
off the path in the surface plane (along n x path tangent); ``tool_moment`` a 2 N m moment
(20 N on a 0.1 m lever, ours) about that same in-plane axis; ``joint_torque`` the Figs. 8-9
joint torques (10, 10, 5, 2, 2, 1) N m.
"""
from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

import backends
from core.errors import InvalidParameter
from core.force.contact import SplineSurface
from core.hybrid import HybridController
from core.params import DOBParams, NFTSMCParams, PIDParams
from core.plant_models import FrictionParams, SensorParams
from core.process import ProcessDisturbance, Spindle
from core.runner import Disturbance, _disturbance_schedule, run_closed_loop
from core.task import CubicPath, GrindingTask
from paper_repro import removal, seeds, windows
from paper_repro.robot_options import per_joint
from paper_repro.scenarios.common import (
    RunContext,
    as_context,
    force_controller,
    initial_configuration,
    make_plant,
    place,
    robot_model,
    robot_spec,
)

__all__ = ["PATHS", "DISTURBANCES", "task", "reading", "disturbances", "run_one", "R_CURVED", "sweep_ctx",
           "SWEEP_AXES", "GrindingReading", "sweep_reading"]

DT, FD, KE = 1e-3, 25.0, 3500.0
T_LONG = 30.0
T_APPROACH = 1.0
D1, D1_LEN, D2, D2_LEN = 7.0, 2.0, 26.5, 1.5
F_DIST, LEVER = 20.0, 0.1
TAU_DIST = (10.0, 10.0, 5.0, 2.0, 2.0, 1.0)  # the Figs. 8-9 joint-torque disturbance (fig8_9.TAU_DIST)
PATHS = ("straight", "spline_bulge", "curved")
DISTURBANCES = ("normal", "tangential", "tool_moment", "joint_torque")
R_CURVED = 0.5  # m, radius of the curved face along the path (ours)
ANGLE_DEG, LENGTH, CENTRE = 15.0, 0.20, (0.50, 0.11, 0.20)


def _curved_task(centre=CENTRE, **kw):
    a = math.radians(ANGLE_DEG)
    cx, cy, cz = (float(v) for v in centre)

    def h(x):
        u = x - cx
        return cz - math.tan(a) * u - u * u / (2 * R_CURVED)

    xs = cx + np.linspace(-0.16, 0.16, 33)
    ys = cy + np.linspace(-0.05, 0.05, 6)
    surface = SplineSurface(xs, ys, np.array([[h(x)] * ys.size for x in xs]))
    # seven points on the face, equally spaced in x over the inclined path's 0.2 m x-extent
    px = cx + np.linspace(-0.5, 0.5, 7) * LENGTH * math.cos(a)
    pts = np.column_stack([px, np.full(px.size, cy), [h(x) for x in px]])
    return GrindingTask(surface, CubicPath(pts, kw["t_approach"], kw["path_time"]), f_d=kw["f_d"],
                        duration=kw["duration"])


_TASKS: dict = {}


def task(path: str = "straight", ctx=None):
    """The grinding task of ``path`` (cached: tasks are immutable), placed for a ``--robot`` run's arm."""
    if path not in PATHS:
        raise InvalidParameter("grinding_path", path, f"one of {PATHS}")
    spec = robot_spec(ctx)
    key = path if spec is None else (path, spec.plant_urdf, spec.tool_frame, spec.scale)
    if key not in _TASKS:
        kw = dict(duration=T_LONG, t_approach=T_APPROACH, path_time=T_LONG - 1.5, f_d=FD)
        if path == "curved":  # the same face, its centre placed like the straight one's
            _TASKS[key] = _curved_task(CENTRE if spec is None else place(ctx, CENTRE), **kw)
        else:
            _TASKS[key] = GrindingTask.spoke(angle_deg=ANGLE_DEG, length=LENGTH, centre=place(ctx, CENTRE),
                                             lateral=0.0 if path == "straight" else 0.01, **kw)
    return _TASKS[key]


@dataclass(frozen=True)
class GrindingReading:
    """The grinding scenario's reading (defaults: the literal reading; see the module doc)."""

    disturbance: str = "normal"
    path: str = "straight"
    process: ProcessDisturbance | None = None
    nftsmc: Mapping = field(default_factory=dict)
    variants: bool = True
    recovery: float = windows.RECOVERY_LITERAL  # s after each event (paper_repro.windows; axis recovery_window)

    def __post_init__(self) -> None:
        if self.recovery not in windows.RECOVERY_OPTIONS:
            raise InvalidParameter("recovery", self.recovery, f"one of {windows.RECOVERY_OPTIONS} s")
        if not isinstance(self.variants, bool):
            raise InvalidParameter("variants", self.variants, "True or False (run the other-path variant runs)")
        if self.disturbance not in DISTURBANCES:
            raise InvalidParameter("grinding_disturbance", self.disturbance, f"one of {DISTURBANCES}")
        if self.path not in PATHS[:2]:
            raise InvalidParameter("grinding_path", self.path, f"one of {PATHS[:2]} (the primary path)")
        if self.process is not None and not isinstance(self.process, ProcessDisturbance):
            raise InvalidParameter("process", self.process, "None or a core.process.ProcessDisturbance")
        if not isinstance(self.nftsmc, Mapping):
            raise InvalidParameter("nftsmc", self.nftsmc, "a mapping of NFTSMCParams.paper_fig8 overrides")
        object.__setattr__(self, "nftsmc", dict(self.nftsmc))


def reading(ctx) -> GrindingReading:
    """The grinding reading of ``ctx`` (a :class:`RunContext`; its ``reading`` None: the literal reading)."""
    return as_context(ctx).reading_of(GrindingReading)


def simulation_context(ctx) -> RunContext:
    """The context the grinding runs read: ``ctx`` with its reading's measurement-only field (``recovery``, the
    axis ``recovery_window``, declared ``measurement_only`` in space.toml: it moves only the windows the claims
    are measured over) at the literal value, so that readings differing only in it share their runs
    (:func:`paper_repro.shared_runs.once`, seeded)."""
    ctx = as_context(ctx)
    return ctx.replace(reading=replace(reading(ctx), recovery=windows.RECOVERY_LITERAL))


def disturbances(tk, direction: str, robot=None):
    """The two disturbance windows of the paper (7 s for 2 s, 26.5 s for 1.5 s) in ``direction``."""
    n = np.asarray(tk.normal, dtype=float)
    lat = np.cross(n, tk.tangent)
    lat /= np.linalg.norm(lat)
    kw = {}
    if direction == "normal":
        kw["wrench"] = np.concatenate([-F_DIST * n, np.zeros(3)])
    elif direction == "tangential":
        kw["wrench"] = np.concatenate([F_DIST * lat, np.zeros(3)])
    elif direction == "tool_moment":
        kw["wrench"] = np.concatenate([np.zeros(3), F_DIST * LEVER * lat])
    elif direction == "joint_torque":
        kw["tau"] = per_joint(robot, TAU_DIST)  # by joint role on another arm (TAU_DIST itself on 6 joints)
    else:
        raise InvalidParameter("grinding_disturbance", direction, f"one of {DISTURBANCES}")
    return [Disturbance(D1, D1_LEN, **kw), Disturbance(D2, D2_LEN, **kw)]


def run_one(backend, kind, ctx: RunContext, *, path=None, joint="nftsmc", T=T_LONG, disturbed=True, latency=False,
            friction=None):
    """One grinding run: (closed-loop DataFrame at 1 kHz, controller step times [ms] or None).

    ``kind``: force law (basic / aic / avic); ``joint``: ``nftsmc`` (DOB-NFTSMC, the paper's)
    or ``pid`` (DOB-PID with the Fig. 8 gains, the 42 % claim's baseline); ``path``: a
    :data:`PATHS` entry (default: the reading's primary path); ``friction``: the plant's friction
    (default ``FrictionParams.ur5_like()``, the model (2); the friction scenario passes its mismatch).
    """
    ctx = as_context(ctx)
    rd = reading(ctx)
    tk = task(rd.path if path is None else path, ctx)
    model = robot_model(ctx)
    q0 = initial_configuration(tk, model, ctx)
    if joint == "nftsmc":
        jp = NFTSMCParams.paper_fig8(**rd.nftsmc)
    elif joint == "pid":
        jp = PIDParams.paper_fig8()
    else:
        raise InvalidParameter("joint", joint, "'nftsmc' or 'pid'")
    ctrl = HybridController(model, tk, force_controller(kind, DT, "inverse", ctx.cal,
                                                         seeds.seed(ctx, "network") if kind == "avic" else 0),
                            per_joint(ctx.robot, jp), per_joint(ctx.robot, DOBParams()), dt=DT)
    surface, on_step = removal.process_surface(tk, rd.process, DT)  # process disturbances (opt-in)
    plant = make_plant(backend, ctx, dt=DT, contact=backends.Contact(surface, KE, 0.0),
                       sensor=SensorParams(noise_std=0.05, resolution=0.05, delay_steps=1,
                                           seed=seeds.seed(ctx, "sensor")),  # the declared seed set
                       friction=per_joint(ctx.robot, FrictionParams.ur5_like()) if friction is None else friction)
    try:
        dist = disturbances(tk, rd.disturbance, ctx.robot) if (disturbed and T > D1) else []
        df = run_closed_loop(plant, ctrl, T, q0, disturbances=dist, on_step=on_step)
        df["dist"] = _logged_disturbance(dist, len(df), model.dof)
        lat = None
        if latency:
            st = plant.state()
            out = np.zeros(model.dof)
            wr = plant.tool_wrench()
            lat = np.empty(2000)
            ctrl(T, st.q, st.qd, wr, out)  # one untimed call: the first loads the law's kernel (not a step's cost)
            for i in range(lat.size):
                t0 = time.perf_counter()
                ctrl(T + (i + 1) * DT, st.q, st.qd, wr, out)
                lat[i] = (time.perf_counter() - t0) * 1e3
    finally:
        plant.close()
    return df, lat


def _logged_disturbance(dist, steps: int, dof: int) -> np.ndarray:
    """|tau_d| + |w_ext| per step, from the runner's own disturbance schedule (what it applied): the
    logged disturbance whose edges paper_repro.windows reads."""
    if not dist:
        return np.zeros(steps)

    tau_d, w_ext, _ = _disturbance_schedule(dist, steps, DT, dof)
    return np.linalg.norm(tau_d, axis=1) + np.linalg.norm(w_ext, axis=1)


#: space.toml axes this scenario reads (axis -> literal option) and the process axes' units
SWEEP_AXES = {"grinding_disturbance": "normal", "grinding_path": "straight", "process_spindle": "none",
              "process_waviness": "none", "process_stiffness": "none", "conv13": "literal",
              "nftsmc_fig8": "m5_n5_h0.5", "recovery_window": windows.option(windows.RECOVERY_LITERAL)}
PROCESS_WAVELENGTH = 2e-3  # m, the wavelength the process_waviness / process_stiffness axes declare
SPINDLE_RPM = 10_000.0  # the paper's maximum spindle speed: the process_spindle axis runs at it (1st harmonic)


def _level(axis: str, option: str, unit: str, scale: float) -> float:
    if option == "none":
        return 0.0
    try:
        if not option.endswith(unit):
            raise ValueError(option)
        v = float(option[: -len(unit)]) * scale
    except ValueError:
        raise InvalidParameter(axis, option, f"'none' or a number followed by {unit!r}") from None
    return v


def sweep_ctx(options: dict, cal) -> RunContext:
    """ctx of this scenario under a reconstruction-space reading (axis -> option; absent axes: literal).

    ``process_spindle`` ``<F>N``: :class:`core.process.Spindle` at 10,000 rpm, first harmonic
    (166.7 Hz), force amplitude F; ``process_waviness`` ``<A>um``: waviness amplitude A at a 2 mm
    wavelength; ``process_stiffness`` ``<d>pct``: k_e (1 + d/100 sin(2 pi s / 2 mm)); ``conv13``,
    ``nftsmc_fig8``: the NFTSMC overrides of the Figs. 8-9 scenario (``paper_repro.sweep.apply``).
    """
    r = {k: options.get(k, v) for k, v in SWEEP_AXES.items()}
    f_v = _level("process_spindle", r["process_spindle"], "N", 1.0)
    a_w = _level("process_waviness", r["process_waviness"], "um", 1e-6)
    d_k = _level("process_stiffness", r["process_stiffness"], "pct", 1e-2)
    proc = Spindle(rpm=SPINDLE_RPM, force=f_v).disturbance(
        waviness_amplitude=a_w, waviness_wavelength=PROCESS_WAVELENGTH, stiffness_variation=d_k,
        stiffness_wavelength=PROCESS_WAVELENGTH)
    nf = {}
    if r["conv13"] == "reciprocal":
        nf["convention"] = "reciprocal"
    elif r["conv13"] != "literal":
        raise InvalidParameter("conv13", r["conv13"], "'literal' or 'reciprocal'")
    if r["nftsmc_fig8"] == "m1_n1_h0.1":
        nf.update(m=1.0, n=1.0, h=0.1)
    elif r["nftsmc_fig8"] != "m5_n5_h0.5":
        raise InvalidParameter("nftsmc_fig8", r["nftsmc_fig8"], "'m5_n5_h0.5' or 'm1_n1_h0.1'")
    return RunContext(cal=cal, reading=GrindingReading(  # validates the direction and the path
        disturbance=r["grinding_disturbance"], path=r["grinding_path"], process=proc if proc.active else None,
        nftsmc=nf, variants=False, recovery=windows.recovery_of(r["recovery_window"])))


def sweep_reading(rd, cal, backend, part, *, full_run=False) -> tuple:
    """(part, RunContext) of this scenario under the sweep reading ``rd`` (``@SUITE.add(reading=...)``);
    ``full_run`` (``run --reading``): the other-path variant runs too (the sweep skips them)."""
    ctx = sweep_ctx(rd.as_dict(), cal)
    if full_run:
        ctx = ctx.replace(reading=replace(ctx.reading, variants=True))
    return part, ctx
