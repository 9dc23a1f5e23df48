"""Figs. 8-9: DOB-NFTSMC vs DOB-PID (Kp = 6, Kd = 5) vs DOB-SMC (h = 6) on every 6-DOF plant.

Our trajectory (the paper gives none): ``q_d(t) = q_home + A sin(2 pi f t)``, A = 0.1 rad on
every joint, f = 0.2 Hz, q_home = (0, -1.2, 1.5, -1.87, -1.57, 0); the arm starts at rest
0.05 rad (2.9 deg) off q_d(0) on every joint ("identical initial conditions"); a joint
torque disturbance (10, 10, 5, 2, 2, 1) N m acts on [4, 5) s; friction ur5_like; 1 kHz;
6 s.  DOB gain Y = 20 I, NFTSMC m = n = 5, h = kappa = 0.5, phi = 0.01, SMC c = 5 (all
a-priori defaults, not calibrated).  Controllers: NFTSMC with fal (25) (primary) and with
sgn (the "sign" variant of Fig. 9), PID, SMC; NFTSMC gain convention literal (primary)
and reciprocal (variant).  Convergence time: time after which max_j |e_j| < 0.4 deg (the abstract's bound),
within [0, 4) s.

Readings of the reconstruction sweep (:class:`Fig8Reading`, ``ctx.reading``; see
``paper_repro/space.toml``; its defaults are the literal reading above, so a run without one is unchanged):

* ``metric`` (what "40 % faster" measures; the three Fig. 8 convergence claims):
  ``initial_convergence`` (default: the time above, from t = 0 within [0, 4) s), ``recovery``
  (the time from the disturbance onset at 4 s after which max_j |e_j| stays below 0.4 deg until
  the end of the run, measured on the trace ``fig8_9_<plant>_recovery``, the run from 4 s on with
  t counted from the onset; 0 if the bound is never left), ``rms`` (the RMS over time of the
  joint-RMS error, whole run, like the two RMS claims);
* ``trajectory``: ``sinusoid`` (default, above), ``regulation`` (q_d = q_home,
  constant), ``grinding_path`` (the spoke tool path of ``GrindingTask.spoke`` at the experiment's
  timing, started at t = 0: the tool 2 mm above the path, its axis along the face normal, through
  warm-started DLS IK every 10 ms and a cubic spline in time per joint, tabulated at 1 kHz);
  the 0.05 rad initial offset applies to every trajectory;
* ``dob_beta``: the observer gain ``DOBParams.from_bounds(sigma, zeta_M, beta)``
  (Mohammadi et al.), sigma = max lambda_max(M(q_d)) and zeta_M = max ||Mdot(q_d, qd_d)||_2 along
  the run's reference sampled every 10 ms; absent or ``None``: Y = 20 I.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from core.errors import InvalidParameter
from core.params import DOBParams, NFTSMCParams, PIDParams, SMCParams
from core.plant_models import FrictionParams
from core.position.controller import DOBTrackingController
from core.position.fast import TabulatedReference
from core.runner import Disturbance, run_closed_loop
from core.task import GrindingTask
from paper_repro import figures_paper as fp
from paper_repro.robot_options import per_joint
from paper_repro.scenarios.common import Result, RunContext, as_context, joint_home, make_plant, robot_model
from paper_repro.scenarios.suite import SUITE, Outputs, RobotParts, SweepJob, Trace
from paper_repro.sweep.apply import dob_beta, nftsmc_overrides

FIGURES = ("fig8", "fig9")
CLAIMS = ("fig8.nftsmc.fastest", "fig8.nftsmc_vs_smc.faster_pct", "abstract.convergence_vs_smc",
          "abstract.pid_improvement", "conclusion.smc_improvement", "fig9.smc.chattering", "fig9.nftsmc_sgn.chattering")
Q_HOME = np.array([0.0, -1.2, 1.5, -1.87, -1.57, 0.0])
A, F, OFFSET, T, DT = 0.1, 0.2, 0.05, 6.0, 1e-3
T_DIST, D_DIST = 4.0, 1.0
TAU_DIST = (10.0, 10.0, 5.0, 2.0, 2.0, 1.0)
THR_DEG = 0.4
CTRLS = ("nftsmc", "nftsmc_sgn", "nftsmc_rec", "pid", "smc")
METRICS = ("initial_convergence", "recovery", "rms")
TRAJECTORIES = ("sinusoid", "regulation", "grinding_path")
BOUNDS_STEP = 0.01  # s: grid of the DOB bounds and of the grinding-path IK samples
SMC_LITERAL = {"c": 5.0, "h": 6.0}


@dataclass(frozen=True)
class Fig8Reading:
    """The Figs. 8-9 reading (defaults: the literal reading; see the module doc)."""

    nftsmc: Mapping = field(default_factory=dict)  # NFTSMCParams.paper_fig8 overrides
    smc: Mapping = field(default_factory=lambda: dict(SMC_LITERAL))  # SMCParams (c, h)
    metric: str = "initial_convergence"
    trajectory: str = "sinusoid"
    dob_beta: float | None = None

    def __post_init__(self) -> None:
        if self.metric not in METRICS:
            raise InvalidParameter("fig8_metric", self.metric, "one of " + ", ".join(METRICS))
        if self.trajectory not in TRAJECTORIES:
            raise InvalidParameter("fig8_trajectory", self.trajectory, "one of " + ", ".join(TRAJECTORIES))
        object.__setattr__(self, "nftsmc", dict(self.nftsmc))
        object.__setattr__(self, "smc", dict(self.smc))


def sweep_reading(reading, cal, backend, part, *, full_run=False) -> tuple:
    """(part, RunContext) under the sweep reading ``reading``: NFTSMC overrides, the SMC baseline's (c, h),
    the Fig. 8 metric and trajectory, and the DOB gain's beta (``@SUITE.add(reading=...)``)."""
    smc = {"switching_gain": {"c": 5.0, "h": 6.0}, "slope": {"c": 6.0, "h": 0.5}}[reading["smc_baseline"]]
    return part, RunContext(cal=cal, reading=Fig8Reading(
        nftsmc=nftsmc_overrides(reading), smc=smc, metric=reading["fig8_metric"],
        trajectory=reading["fig8_trajectory"], dob_beta=dob_beta(reading)))


def jobs(backends6):
    return [(b, "fig8_9") for b in backends6]


def reference(t, home=Q_HOME):
    w = 2 * np.pi * F
    n = len(home)  # 6 on the project arm; the robot's joints under --robot
    return home + A * np.sin(w * t), np.full(n, A * w * np.cos(w * t)), np.full(n, -A * w * w * np.sin(w * t))


def regulation(t):
    z = np.zeros(6)
    return Q_HOME.copy(), z, z.copy()


def grinding_reference(model, T_end=T, dt=DT):
    """Joint reference of the spoke tool path (see the module docstring), a TabulatedReference."""
    task = GrindingTask.spoke(t_approach=0.0)
    ts = np.arange(0.0, T_end + BOUNDS_STEP / 2, BOUNDS_STEP)
    q = task.initial_configuration(model)
    qs = []
    for t in ts:
        p = task.path(t)[0] - task.standoff * task.normal
        q, ok = model.ik_dls(p, q, R_target=task.orientation, max_iter=200)
        if not ok:
            raise InvalidParameter("fig8_trajectory", "grinding_path", f"a path the arm reaches (IK failed at t={t:g})")
        qs.append(q)
    sp = CubicSpline(ts, np.array(qs), axis=0)
    tt = np.arange(int(round(T_end / dt)) + 1) * dt
    return TabulatedReference(0.0, dt, sp(tt), sp(tt, 1), sp(tt, 2))


def reference_of(rd: Fig8Reading, model, home=Q_HOME):
    """The joint reference ``t -> (q_d, qd_d, qdd_d)`` of the reading's trajectory (default sinusoid) about
    ``home`` (another arm's IK home under --robot, else Q_HOME)."""
    name = rd.trajectory
    if name == "sinusoid":
        return reference if home is Q_HOME else (lambda t: reference(t, home))
    if name == "regulation":
        return regulation if home is Q_HOME else (lambda t: (home.copy(), np.zeros(len(home)), np.zeros(len(home))))
    if name == "grinding_path":
        return grinding_reference(model)
    raise InvalidParameter("fig8_trajectory", name, "one of " + ", ".join(TRAJECTORIES))


def dob_params(model, ref, T_end, beta, robot=None):
    """``DOBParams()`` (Y = 20 I) if ``beta`` is None, else ``DOBParams.from_bounds`` with the bounds of
    M(q) and Mdot along ``ref`` over [0, T_end] (sampled every BOUNDS_STEP)."""
    if beta is None:
        return per_joint(robot, DOBParams())  # Y = 20 I on the robot's joints (paper_repro.robot_options)
    sigma = zeta = 0.0
    for t in np.arange(0.0, T_end + BOUNDS_STEP / 2, BOUNDS_STEP):
        q, qd, _ = ref(t)
        sigma = max(sigma, float(np.linalg.eigvalsh(model.mass(q))[-1]))
        zeta = max(zeta, float(np.linalg.norm(model.mass_dot(q, qd), 2)))
    return DOBParams.from_bounds(sigma, zeta, float(beta), dof=model.dof)


def _controller(name, model, rd: Fig8Reading | None = None, ref=None, dob=None, home=Q_HOME, robot=None):
    rd = Fig8Reading() if rd is None else rd
    nf = dict(rd.nftsmc)  # a reading's NFTSMC overrides (the reconstruction sweep)
    if name == "nftsmc":
        law, p = "nftsmc", NFTSMCParams.paper_fig8(**nf)
    elif name == "nftsmc_sgn":
        law, p = "nftsmc", NFTSMCParams.paper_fig8(**{**nf, "switching": "sgn"})
    elif name == "nftsmc_rec":
        law, p = "nftsmc", NFTSMCParams.paper_fig8(**{**nf, "convention": "reciprocal"})
    elif name == "pid":
        law, p = "pid", PIDParams.paper_fig8()
    else:
        law, p = "smc", SMCParams(**rd.smc)
    p = per_joint(robot, p)  # the paper's 6-joint gains on the robot's joints (identity on 6 joints)
    if ref is None:  # the sinusoid about home (another arm's IK home under --robot, else Q_HOME)
        ref = reference if home is Q_HOME else (lambda t: reference(t, home))
    return DOBTrackingController(model, law, p, per_joint(robot, DOBParams()) if dob is None else dob, ref)


def _robot_home(spec, model):
    """The home on another arm (``--robot``): the IK pose of Q_HOME's tool pose, inside the limits by the
    trajectory's amplitude plus its start offset (the call ``run`` makes)."""
    return joint_home(RunContext(robot=spec), Q_HOME, A + OFFSET, model)


@SUITE.add(figures={"fig8": fp.fig8, "fig9": fp.fig9}, jobs=jobs, claims=CLAIMS, cost=8.0,
           sweep={"fig8_9/reference": SweepJob("reference", "fig8_9", cost=3.0)}, reading=sweep_reading,
           robot=RobotParts(home=_robot_home, placement="tracking"),
           windows={"convergence": (0.0, T_DIST), "disturbance": (T_DIST, T_DIST + D_DIST),
                    "peak_error": (T_DIST, T_DIST + D_DIST + 1.0), "run": (0.0, T)},
           events={"disturbance": T_DIST},
           outputs=Outputs(traces=("fig8_9_{backend}", Trace("fig8_9_{backend}_recovery", optional=True)),
                           figures=("fig8", "fig9")))
def run(backend, part, ctx: RunContext) -> Result:
    r = Result()
    ctx = as_context(ctx)
    rd = ctx.reading_of(Fig8Reading)
    metric = rd.metric
    model = robot_model(ctx)
    home = joint_home(ctx, Q_HOME, A + OFFSET, model)  # Q_HOME itself on the project arm
    ref = reference_of(rd, model, home)
    dob = dob_params(model, ref, T, rd.dob_beta, ctx.robot)
    nj = model.dof
    q0 = ref(0.0)[0] + OFFSET
    cols = {}
    for name in CTRLS:
        with make_plant(backend, ctx, dt=DT, friction=per_joint(ctx.robot, FrictionParams.ur5_like())) as plant:
            df = run_closed_loop(plant, _controller(name, model, rd, ref, dob, home, ctx.robot), T, q0,
                                 disturbances=[Disturbance(T_DIST, D_DIST, tau=per_joint(ctx.robot, TAU_DIST))])
        t = df["t"].to_numpy()
        qd = np.array([ref(x)[0] for x in t])
        e = np.degrees(df[[f"q{i + 1}" for i in range(nj)]].to_numpy() - qd)
        cols["t"] = t
        for j in range(nj):
            cols[f"tau{j + 1}_{name}"] = df[f"tau{j + 1}"].to_numpy()
        cols[f"emax_{name}"] = np.max(np.abs(e), axis=1)
        cols[f"erms_{name}"] = np.sqrt(np.mean(e * e, axis=1))
    frame = pd.DataFrame(cols)
    tr = r.add_trace(f"fig8_9_{backend}", frame)
    sc = "fig8_9"
    ctr, sig, conv = tr, "emax", dict(metric="time_to_reach_window", threshold=THR_DEG, t0=0.0, t1=T_DIST - DT)
    if metric == "recovery":  # the run from the disturbance onset on, t counted from the onset
        seg = frame[frame["t"] >= T_DIST - 1e-9].reset_index(drop=True)
        ctr = r.add_trace(f"fig8_9_{backend}_recovery", seg.assign(t=seg["t"] - T_DIST))
        conv = dict(metric="time_to_reach_window", threshold=THR_DEG, t0=0.0)
    elif metric == "rms":
        sig, conv = "erms", dict(metric="rms_error")
    for prim, variant in (("nftsmc", "primary"), ("nftsmc_rec", "reciprocal")):
        r.measure("fig8.nftsmc.fastest", backend, ctr, (f"{sig}_{prim}", f"{sig}_pid", f"{sig}_smc"),
                  combine="margin", scenario=sc, variant=variant, **conv)
        for cid in ("fig8.nftsmc_vs_smc.faster_pct", "abstract.convergence_vs_smc"):
            r.measure(cid, backend, ctr, (f"{sig}_{prim}", f"{sig}_smc"), combine="improve_pct", scenario=sc,
                      variant=variant, **conv)
        r.measure("abstract.pid_improvement", backend, tr, (f"erms_{prim}", "erms_pid"), "rms_error",
                  combine="improve_pct", scenario=sc, variant=variant)
        r.measure("conclusion.smc_improvement", backend, tr, (f"erms_{prim}", "erms_smc"), "rms_error",
                  combine="improve_pct", scenario=sc, variant=variant)
        r.measure("fig9.smc.chattering", backend, tr,
                  tuple(f"tau{j}_smc" for j in range(1, nj + 1)) + tuple(f"tau{j}_{prim}" for j in range(1, nj + 1)),
                  "chattering_index", combine="ratio_halves", scenario=sc, variant=variant, t0=0.5)
    r.measure("fig9.nftsmc_sgn.chattering", backend, tr,
              tuple(f"tau{j}_nftsmc_sgn" for j in range(1, nj + 1)) + tuple(f"tau{j}_nftsmc" for j in range(1, nj + 1)),
              "chattering_index", combine="ratio_halves", scenario=sc, t0=0.5)
    for name in CTRLS:
        kw = dict(scenario=sc, controller=name)
        r.measure(None, backend, tr, f"emax_{name}", "time_to_reach_window", label="t_conv(0.4 deg) [s]",
                  threshold=THR_DEG, t0=0.0, t1=T_DIST - DT, **kw)
        r.measure(None, backend, tr, f"erms_{name}", "rms_error", label="RMS e [deg]", **kw)
        r.measure(None, backend, tr, f"emax_{name}", "peak", label="max |e| in disturbance [deg]", t0=T_DIST,
                  t1=T_DIST + D_DIST + 1.0, **kw)
        r.measure(None, backend, tr, tuple(f"tau{j}_{name}" for j in range(1, nj + 1)), "chattering_index",
                  combine="max", label="chattering (max over joints) [N m]", t0=0.5, **kw)
    r.info["choices"] = {"fig8_9": __doc__.split("\n\n", 1)[1].replace("\n", " ")}
    return r
