"""Fig. 10a-d: AIC vs AVIC force tracking, on the 1-DOF plant and as a 6-DOF press.

1-DOF (``backends/reference/force1d.py``, ideal servo, 0.2 ms, the paper's setting):
k_e = 3500 N/m, x_e = 0.055 m, f_d = 15 N, lambda = (0.74, 4.26, 7.79); event at
1.5 s, run 3 s.  Variants: gain convention of (57) ``inverse`` (literal, Gamma = P^-1)
or ``direct`` (Gamma = P), and the "sudden" change as an ideal ``step`` (literal) or a
0.2 s ``ramp``.  Primary variant: inverse + step (what the paper literally says).

6-DOF press (every 6-DOF plant): the same controllers inside the hybrid controller
(core.hybrid, admittance mode, DOB-NFTSMC literal gains) pressing a horizontal plane
with the tool starting on the surface, 1 kHz (the 6-DOF plants' rate; 0.2 ms would be
5x slower), ideal sensor, friction ur5_like; inverse convention; events as 0.2 s ramps
(k_e and x_e changed by moving/stiffening the plant's contact each step; f_d ramp as
1 ms steps).  Calibrated impedance/estimates from data/calibration.json.
Readings of the sweep (:class:`Fig10Reading`, ``ctx.reading``; its defaults are the above):
``press_dt`` the control and plant step (``control_rate_6dof``: 1e-3 or 2e-4 s; the f_d ramp then
moves once per step), ``dob_beta`` the observer gain from bounds (``dob_gain``, as in Figs. 8-9: sigma =
lambda_max(M(q0)), zeta_M = 0 for the static press reference).

Native-contact variant (``variant=native``, MuJoCo, PyBullet, DART): case (a) again with
the engine's own soft contact, k_e mapped as in docs/BACKENDS.md, instead of the shared
analytic spring.  The analytic runs agree across plants by construction; this variant
shows how far the engines' own contact models move the reported numbers.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

import backends
from backends.reference.force1d import EnvironmentEvent, ForcePlant1D, Ramp, SensorModel, ServoModel, run_force_1d
from core.errors import InvalidParameter
from core.force.contact import InclinedPlane
from core.force.params import ContactParams
from core.hybrid import GrindingTask, HybridController
from core.params import DOBParams, NFTSMCParams
from core.plant_models import FrictionParams, SensorParams
from core.runner import run_closed_loop
from paper_repro import figures_paper as fp
from paper_repro import seeds, shared_runs
from paper_repro.robot_options import per_joint
from paper_repro.scenarios import _fig10_theory
from paper_repro.scenarios.common import (
    Result,
    RunContext,
    as_context,
    force_controller,
    initial_configuration,
    make_plant,
    place,
    robot_model,
)
from paper_repro.scenarios.fig8_9 import dob_params
from paper_repro.scenarios.suite import SUITE, Outputs, RobotParts, SweepJob, Trace
from paper_repro.sweep.apply import dob_beta, force_setup, nftsmc_overrides

FIGURES = ("fig10",)
# every claim id measured below (checked against claims.csv at import)
CLAIMS = tuple(
    [f"fig10{c}.{k}.{q}" for c in "abcd" for k in ("aic", "avic") for q in ("max", "settling", "ss_error")]
    + [f"fig10a.{k}.overshoot" for k in ("aic", "avic")]
    + [f"fig10{c}.{k}.min" for c in "bc" for k in ("aic", "avic")] + ["fig10d.aic.min"]
    + [f"fig10a.reduction.{q}" for q in ("ss_error", "overshoot", "settling")]
    + ["fig10c.aic.ss_error_increase", "fig10.avic.faster_recovery", "fig10.avic.smaller_overshoot"]
    + list(_fig10_theory.CLAIMS))  # issue 15: (52) and Fig. 10c "remains unchanged"
CASES = ("a", "b", "c", "d")
T, T_EV, RAMP = 3.0, 1.5, 0.2
KE, KE2, XE, XE2, FD, FD2 = 3500.0, 5500.0, 0.055, 0.065, 15.0, 30.0
#: the declared non-literal options of space.toml the main run takes, per part (the press ramps its events
#: over RAMP; the literal reading is the ideal step), registered as ``@SUITE.add(main_run_options=...)``.
#: REPORT.md's headline states them (verdict.main_run_options) and
#: paper_repro/tests/test_sweep_literal_is_main_run.py runs the main run against that reading.
MAIN_RUN_OPTIONS = {"press": {"event_shape": f"ramp_{RAMP:g}"}}
PRESS_CENTRE = (0.50, 0.11, 0.20)  # the press point of the project arm (placed for a --robot run)
VARIANTS_1D = {("inverse", "step"): "primary", ("inverse", "ramp"): "inverse/ramp",
               ("direct", "step"): "direct/step", ("direct", "ramp"): "direct/ramp"}


@dataclass(frozen=True)
class Fig10Reading:
    """The Fig. 10 reading (defaults: the literal run above).  1-DOF: ``shapes`` (event shapes run),
    ``ramp`` (the ramp's duration), ``variant`` (the rows' variant; None: by convention and shape).
    Press: ``press_dt``, ``press_ramp``, ``press_convention``, ``dob_beta``, ``nftsmc`` (overrides of
    ``NFTSMCParams.paper_fig8``)."""

    shapes: tuple[str, ...] = ("step", "ramp")
    ramp: float = RAMP
    variant: str | None = None
    press_dt: float = 1e-3
    press_ramp: float = RAMP
    press_convention: str = "inverse"
    dob_beta: float | None = None
    nftsmc: Mapping = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "shapes", tuple(self.shapes))
        if not self.shapes or any(x not in ("step", "ramp") for x in self.shapes):
            raise InvalidParameter("shapes", self.shapes, "a non-empty tuple of 'step' / 'ramp'")
        for name in ("ramp", "press_ramp", "press_dt"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0) or (name == "press_dt" and v <= 0):
                raise InvalidParameter(name, v, "a finite time in s, >= 0 (press_dt > 0)")
        if self.press_convention not in ("inverse", "direct"):
            raise InvalidParameter("press_convention", self.press_convention, "'inverse' or 'direct'")
        object.__setattr__(self, "nftsmc", dict(self.nftsmc))


def _ramp_of(shape: str) -> float:
    return 0.0 if shape == "step" else float(shape.split("_", 1)[1])


def sweep_reading(reading, cal, backend, part, *, full_run=False) -> tuple:
    """(part, RunContext) of this scenario on ``backend`` under the sweep reading ``reading``
    (``@SUITE.add(reading=...)``).

    1-DOF: one run per case and controller with the reading's convention and event shape
    (``shapes=("ramp",)`` with the reading's duration, or ``("step",)``); the rows carry
    variant ``primary`` (each reading is its own primary run).  Press: the same
    controller factory and event ramp."""
    r = reading.as_dict()
    setup = force_setup(reading, cal)
    ramp = _ramp_of(r["event_shape"])
    if backend == "force1d":
        plant = {"clamp": r["contact_clamp"] == "clamped"}
        if r["fig10_sensor"] == "quantised":
            plant["sensor"] = SensorModel(resolution=0.05, delay_steps=1)
        if r["fig10_servo"] == "servo_50hz":
            plant["servo"] = ServoModel("servo")
        rd = Fig10Reading(shapes=("ramp",) if ramp > 0 else ("step",), ramp=ramp, variant="primary")
        return setup.conv, RunContext(cal=cal, force_controller=setup, plant_options=plant, reading=rd)
    if setup.stiffness_entry:
        raise ValueError("xd_entry=stiffness cannot run on the 6-DOF press (declared in space.toml)")
    rd = Fig10Reading(variant="primary", press_ramp=ramp, press_convention=setup.conv,
                      nftsmc=nftsmc_overrides(reading), dob_beta=dob_beta(reading),
                      press_dt={"1kHz": 1e-3, "5kHz": 2e-4}[r["control_rate_6dof"]])  # axes-6dof
    return "press", RunContext(cal=cal, force_controller=setup, reading=rd)


def jobs(backends6):
    return [("force1d", "inverse"), ("force1d", "direct")] + [(b, "press") for b in backends6]


def _final_fd(case):
    return FD2 if case == "d" else FD


def _run_1d(case, kind, conv, shape, ctx: RunContext):
    rd = ctx.reading_of(Fig10Reading)
    ramp = float(rd.ramp) if shape == "ramp" else 0.0
    events, fd = (), Ramp(FD)
    if case == "b":
        events = (EnvironmentEvent(T_EV, ramp, k_e=KE2),)
    elif case == "c":
        events = (EnvironmentEvent(T_EV, ramp, x_e=XE2),)
    elif case == "d":
        fd = Ramp(FD, ((T_EV, ramp, FD2),))
    plant = ForcePlant1D(contact=ContactParams(k_e=KE, b_e=0.0, x_e=XE), events=events,
                         **ctx.plant_options)
    dt = 2e-4
    df = run_force_1d(_controller(ctx, kind, dt, conv), plant, fd, T, dt)
    return df["t"].to_numpy(), df["f_e"].to_numpy(), df


def _controller(ctx: RunContext, kind, dt, conv):
    """The force controller of this run: ``ctx.force_controller(kind, dt, conv, rnn_seed=...)`` if the
    caller (e.g. the reconstruction sweep) gives one, else the calibrated defaults of ``ctx.cal``; the
    network seed comes from the declared seed set (``paper_repro.seeds.seed(ctx, "network")``)."""
    rnn_seed = seeds.seed(ctx, "network") if kind == "avic" else 0  # the declared seed set (paper_repro.seeds)
    if ctx.force_controller is not None:
        return ctx.force_controller(kind, dt, conv, rnn_seed=rnn_seed)
    return force_controller(kind, dt, conv, ctx.cal, rnn_seed=rnn_seed)


def press_task(ctx, f_d=FD):
    """The press: a horizontal plane through PRESS_CENTRE (placed for a --robot run), tool starting on it."""
    centre = place(ctx, PRESS_CENTRE)
    return GrindingTask.press(InclinedPlane(centre, 0.0, "y"), centre, f_d=f_d, duration=T, standoff=0.0)


def _press_run(backend, case, kind, ctx: RunContext, native=False):
    ctx = as_context(ctx)
    rd = ctx.reading_of(Fig10Reading)
    dt = float(rd.press_dt)
    centre = place(ctx, PRESS_CENTRE)
    surf = InclinedPlane(centre, 0.0, "y")
    n = surf.normal()
    ramp = float(rd.press_ramp)
    if case == "d":
        k = max(1, int(round(ramp / dt)))
        sched = [(0.0, FD)] + [(T_EV + (i + 1) * dt, FD + (FD2 - FD) * (i + 1) / k) for i in range(k)]
    else:
        sched = FD
    task = press_task(ctx, sched)
    model = robot_model(ctx)
    q0 = initial_configuration(task, model, ctx)
    fc = _controller(ctx, kind, dt, rd.press_convention)
    beta = rd.dob_beta
    z6 = np.zeros(model.dof)
    dob = per_joint(ctx, DOBParams()) if beta is None else dob_params(model, lambda t: (q0, z6, z6), 0.0, beta, ctx)
    ctrl = HybridController(model, task, fc, per_joint(ctx, NFTSMCParams.paper_fig8(**rd.nftsmc)), dob, dt=dt)
    contact = backends.Contact(surf, KE, 0.0, mode="native" if native else "analytic")
    plant = make_plant(backend, ctx, dt=dt, contact=contact, sensor=SensorParams.ideal(),
                       friction=per_joint(ctx, FrictionParams.ur5_like()))

    def on_step(k, t, pl):
        if case not in ("b", "c") or t < T_EV or t > T_EV + ramp + dt:
            return
        w = min(1.0, (t - T_EV) / ramp) if ramp > 0 else 1.0
        if case == "b":
            pl.contact = backends.Contact(surf, KE + (KE2 - KE) * w, 0.0)
        else:
            pl.contact = backends.Contact(InclinedPlane(centre + (XE2 - XE) * w * n, 0.0, "y"), KE, 0.0)

    # cases a and d change nothing of the plant: no per-step hook (the same run, without a callback per step)
    df = run_closed_loop(plant, ctrl, T, q0, on_step=on_step if case in ("b", "c") else None)
    ftrue = df[["fx_true", "fy_true", "fz_true"]].to_numpy() @ n
    plant.close()
    return df["t"].to_numpy(), ftrue, df


def _measure_case(r, backend, variant, case, tr, t, scen):
    fdf = _final_fd(case)
    for ctl in ("aic", "avic"):
        col = f"f_{ctl}"
        cid = f"fig10{case}.{ctl}"
        kw = dict(scenario=scen, controller=ctl, variant=variant)
        if case == "a":
            r.measure(f"{cid}.max", backend, tr, col, "peak", label="max f [N]", **kw)
            r.measure(f"{cid}.overshoot", backend, tr, col, "overshoot_pct", label="overshoot [%]", target=FD,
                      initial=0.0, **kw)
            r.measure(f"{cid}.settling", backend, tr, col, "settling_time", label="settling [s]", target=FD,
                      t_event=0.0, band=0.02, **kw)
        else:
            r.measure(f"{cid}.max", backend, tr, col, "peak", label="max f after event [N]", t0=T_EV, **kw)
            if not (case == "d" and ctl == "avic"):
                t0, label, scale = T_EV, "min f after event [N]", 1.0
                if case == "d":  # the minimum after the force first reaches the new f_d
                    f = r.traces[tr][col].to_numpy()
                    idx = np.nonzero((t >= T_EV) & (f >= fdf))[0]
                    if idx.size:
                        t0 = float(t[idx[0]])
                    else:  # never reached: no "minimum after the event" exists (was: pre-event 15 N)
                        label, scale = "min f after reaching f_d [N]: not reached", math.nan
                r.measure(f"{cid}.min", backend, tr, col, "minimum", label=label, t0=t0, scale=scale, **kw)
            r.measure(f"{cid}.settling", backend, tr, col, "settling_time", label="settling after event [s]",
                      target=fdf, t_event=T_EV, band=0.02, **kw)
        r.measure(f"{cid}.ss_error", backend, tr, col, "steady_state_error", label="ss error [N]", target=fdf,
                  window=0.2, **kw)
    kw = dict(scenario=scen, variant=variant)
    if case == "a":
        r.measure("fig10a.reduction.ss_error", backend, tr, ("f_avic", "f_aic"), "steady_state_error",
                  combine="improve_pct", target=FD, window=0.2, **kw)
        r.measure("fig10a.reduction.overshoot", backend, tr, ("f_avic", "f_aic"), "overshoot_pct",
                  combine="improve_pct", target=FD, initial=0.0, **kw)
        r.measure("fig10a.reduction.settling", backend, tr, ("f_avic", "f_aic"), "settling_time",
                  combine="improve_pct", target=FD, t_event=0.0, band=0.02, **kw)
    if case == "c":
        r.measure("fig10c.aic.ss_error_increase", backend, tr, ("f_aic", "f_aic_case_a"), "steady_state_error",
                  combine="diff", target=FD, window=0.2, **kw)


def _robot_home(spec, model):
    """The press's start pose on another arm (``--robot``): the call ``_press_run`` makes."""
    ctx = RunContext(robot=spec)
    return initial_configuration(press_task(ctx), model, ctx)


@SUITE.add(figures={"fig10": fp.fig10}, jobs=jobs, claims=CLAIMS, cost={"inverse": 6.0, "direct": 6.0, "press": 7.0},
           sweep={"fig10/force1d": SweepJob("force1d", None, cost=0.3),
                  "fig10/reference": SweepJob("reference", None, cost=10.0)}, reading=sweep_reading,
           robot=RobotParts(home=_robot_home, parts=("press",), full_pose=True, placement="contact"),
           windows={"run": (0.0, T), "after_event": (T_EV, T)}, events={"event": T_EV},
           # tag: the plant, or convention_shape on the 1-DOF plant
           outputs=Outputs(traces=("fig10{case}_{tag}", "fig10all_{tag}", "fig10_sserr_{tag}",
                                   Trace("fig10a_native_{backend}", on="engines")), figures=("fig10",)),
           seeds=("network",), main_run_options=MAIN_RUN_OPTIONS)
def run(backend, part, ctx: RunContext) -> Result:
    r = Result()
    ctx = as_context(ctx)
    rd = ctx.reading_of(Fig10Reading)
    if backend == "force1d":
        conv = part
        shapes = rd.shapes
        runs = {}
        for shape in shapes:
            for case in CASES:
                if case == "a" and shape == "ramp" and ("a", "step") in runs:
                    runs[("a", "ramp")] = runs[("a", "step")]
                    continue
                d = {}
                for kind in ("aic", "avic"):
                    d[kind] = _sub_run(ctx, kind, ("force1d", case, conv, shape),
                                       lambda: _run_1d(case, kind, conv, shape, ctx))  # noqa: B023 - called at once
                runs[(case, shape)] = d
        for shape in shapes:
            variant = rd.variant or VARIANTS_1D[(conv, shape)]
            _emit(r, "force1d", variant, f"{conv}_{shape}", {c: runs[(c, shape)] for c in CASES}, "fig10_1d")
        return r
    d = {}
    for case in CASES:
        d[case] = {kind: _sub_run(ctx, kind, (backend, case),
                                  lambda: _press_run(backend, case, kind, ctx))  # noqa: B023 - called at once
                   for kind in ("aic", "avic")}
    _emit(r, backend, "primary", backend, d, "fig10_6dof")
    if backend != "reference":  # the engines' own soft contact: where the plants really differ
        _native_case_a(r, backend, ctx)
    r.info["choices"] = {"fig10": __doc__.split("\n\n", 1)[1].replace("\n", " ")}
    return r


def _sub_run(ctx, kind, key, fn):
    """One (case, controller) run.  AIC reads no seed stream (AVIC draws its network's initial weights), so
    the seeds of one seed ensemble share it: computed once (paper_repro.shared_runs; bitwise the same)."""
    return shared_runs.once(ctx, ("fig10", kind, *key), fn) if kind == "aic" else fn()


def _native_case_a(r, backend, ctx):
    """Fig. 10a press with the engine's native contact (k_e mapped per docs/BACKENDS.md)."""
    runs = {kind: _press_run(backend, "a", kind, ctx, native=True) for kind in ("aic", "avic")}
    t = runs["aic"][0]
    cols = {"t": t, "f_aic": runs["aic"][1], "f_avic": runs["avic"][1], "f_d": runs["aic"][2]["f_d"].to_numpy()}
    tr = r.add_trace(f"fig10a_native_{backend}", pd.DataFrame(cols))
    _measure_case(r, backend, "native", "a", tr, t, "fig10_6dof")


def _emit(r, backend, variant, tag, runs, scen):
    fa = runs["a"]["aic"][1]
    segs = {}
    for case in CASES:
        t = runs[case]["aic"][0]
        cols = {"t": t}
        for kind in ("aic", "avic"):
            df = runs[case][kind][2]
            cols[f"f_{kind}"] = runs[case][kind][1]
            for s in ("K_d", "B_d"):
                if s in df and kind == "avic":
                    cols[f"{s}_{kind}"] = df[s].to_numpy()
        cols["f_d"] = runs[case]["aic"][2]["f_d"].to_numpy()
        if case == "c":
            cols["f_aic_case_a"] = fa
        tr = r.add_trace(f"fig10{case}_{tag}", pd.DataFrame(cols))
        _measure_case(r, backend, variant, case, tr, t, scen)
        # normalised post-event segments for the "all four sub-plots" ordinal claims
        t0 = 0.0 if case == "a" else T_EV
        m = (t >= t0 - 1e-12) & (t < t0 + T_EV - 1e-12)
        for kind in ("aic", "avic"):
            segs[f"{case}_{kind}"] = runs[case][kind][1][m] / _final_fd(case)
        segs_t = t[m] - t0
    n = min(len(v) for v in segs.values())
    all_df = pd.DataFrame({"t": segs_t[:n], **{k: v[:n] for k, v in segs.items()}})
    tr = r.add_trace(f"fig10all_{tag}", all_df)
    order = [f"{c}_{k}" for c in CASES for k in ("aic", "avic")]
    r.measure("fig10.avic.faster_recovery", backend, tr, order, "settling_time", combine="pair_margin",
              scenario=scen, variant=variant, target=1.0, t_event=0.0, band=0.02)
    r.measure("fig10.avic.smaller_overshoot", backend, tr, order, "peak", combine="pair_margin", scenario=scen,
              variant=variant)
    _fig10_theory.emit(r, backend, variant, tag, runs, scen)  # issue 15 claims on the same runs
