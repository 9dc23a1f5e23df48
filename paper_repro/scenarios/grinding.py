"""Figs. 15-18: the grinding experiment as a virtual experiment on every 6-DOF plant.

Primary path (issue 15): Fig. 15's "spatial linear motion": a straight tool path on a planar
spoke face inclined 15 deg about y (core.task.GrindingTask.spoke with no lateral bulge), 0.2 m
long, traversed from 1 s to 29.5 s after a 2 mm standoff approach; f_d = 25 N, 1 kHz; sensor
model: 0.05 N resolution, 0.05 N white noise (the paper's "+-0.05 N" resolution), one-cycle
(1 ms UDP) delay; friction ur5_like; k_e = 3500 N/m, b_e = 0 (ours).  Hybrid controller:
admittance mode, DOB-NFTSMC literal gains, force loop basic / AIC / AVIC with the calibrated
(m, b, k, initial estimates); a fourth run swaps the DOB-NFTSMC for the Fig. 8 DOB-PID
(Kp = 6, Kd = 5) under the AVIC force loop: the position baseline of the abstract's 42 %.
Variants (paper_repro/scenarios/grinding_setup.py): the spline with a 10 mm lateral bulge
(AVIC; the grinding_path axis), and a curved spoke face (15 deg plus a 0.5 m radius along
the path; AVIC).  An undisturbed AVIC run is the reference of the path-recovery claims.

Timeline: the paper's disturbances at 7 s (for 2 s) and 26.5 s (for 1.5 s); every run covers
the whole 30 s path (issue 10), so every removal map covers it; long traces are stored at
500 Hz (every second control step), the first-contact trace (first 4 s) at 1 kHz.
Disturbance (literal reading): a 20 N pull along the surface normal (away from the work) at
the tool; the grinding_disturbance axis selects the others.  Quiet window for the first-contact
means and fluctuations: [2.5, 4.0) s.  The claims' domain ("outside the approach and
disturbance windows": tracking, force error, smoothness, PID improvement, curved face) is the
whole run minus the named windows of paper_repro.windows (measured contact onset and logged disturbance
edges, each plus a recovery of 0.5, 1 (literal) or 2 s; the other lengths are variant rows).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from backends._profiles import split
from paper_repro import figures_paper as fp
from paper_repro import removal, removal_report, shared_runs, windows
from paper_repro.scenarios import grinding_metrics as gm
from paper_repro.scenarios import grinding_setup as gs
from paper_repro.scenarios.common import Result, RunContext, initial_configuration, robot_model
from paper_repro.scenarios.grinding_setup import D1, D1_LEN, D2, D2_LEN, DT, FD, KE, T_APPROACH, T_LONG
from paper_repro.scenarios.suite import SUITE, Outputs, RobotParts, SweepJob, Trace

__all__ = ["run", "jobs", "D1", "D1_LEN", "D2", "D2_LEN", "T_LONG", "QUIET", "DOMAIN_EXCLUDE"]

FIGURES = ("fig15", "fig16", "fig17", "fig18")
CLAIMS = ("fig15.basic.mean_force", "fig15.basic.fluctuation", "fig15.aic.peak", "fig15.avic.peak",
          "fig15.avic.fluctuation", "experiment.fluctuation_pm03", "fig15.avic.recovery_1", "fig15.avic.recovery_2",
          "fig17.joints34.largest", "abstract.tracking_error", "conclusion.tracking_error", "abstract.force_error",
          "conclusion.ss_force_error", "conclusion.adjust_62pct", "conclusion.latency",
          "experiment.uniform_force_distribution", "fig15.avic.smoother_than_aic", "experiment.no_vibration",
          "experiment.curved_constant_force", "experiment.pid_improvement")
T_SHORT = 4.0  # the first-contact trace (1 kHz)
LONG_STRIDE = 2  # long traces at 500 Hz
QUIET = (2.5, T_SHORT - DT)
# The nominal windows of the "outside the approach and disturbance windows" claims (issue 15), drawn in the
# figures: every transient event is excluded from its start until RECOVERY seconds after it ends.  The
# claims themselves are measured from the trace (issue 19: paper_repro.windows -- the measured contact
# onset, which is 18 ms into the run, not the end of the 1 s approach, and the logged disturbance edges).
RECOVERY = 1.0
DOMAIN_EXCLUDE = ((0.0, T_APPROACH + RECOVERY), (D1, D1 + D1_LEN + RECOVERY), (D2, D2 + D2_LEN + RECOVERY))
RUNS = (("basic", "basic", None, "nftsmc"), ("aic", "aic", None, "nftsmc"), ("avic", "avic", None, "nftsmc"),
        ("pid", "avic", None, "pid"), ("bulge", "avic", "spline_bulge", "nftsmc"),
        ("curved", "avic", "curved", "nftsmc"), ("avic_undisturbed", "avic", None, "nftsmc"))


def jobs(backends6):
    return [(b, "grinding") for b in backends6]


def _task(path="straight"):
    return gs.task(path)


def _run(backend, kind, T, ctx: RunContext, **kw):
    """One grinding run (compatibility wrapper of grinding_setup.run_one): (DataFrame, latencies or None)."""
    return gs.run_one(backend, kind, ctx, T=T, latency=(kind == "avic"), **kw)


def _robot_home(spec, model):
    """The start pose on another arm (``--robot``): the straight path's start, as the run solves it; the
    other paths' starts (the variant, the curved face) are solved too, so an unreachable one fails here."""
    ctx = RunContext(robot=spec)
    for path in gs.PATHS:
        if path != "straight":
            initial_configuration(gs.task(path, ctx), model, ctx)
    return initial_configuration(gs.task("straight", ctx), model, ctx)


def _emax(df):
    e = np.degrees(df[[c for c in df.columns if c[:1] == "e" and c[1:].isdigit()]].to_numpy())  # e1..en
    return e, np.max(np.abs(e), axis=1), np.sqrt(np.mean(e * e, axis=1))


@SUITE.add(figures={"fig15": fp.fig15, "fig16_17": fp.fig16_17, "grinding_joint_error": fp.grinding_joint_error,
                     "removal": removal_report.draw}, selected_by=FIGURES, jobs=jobs, claims=CLAIMS, cost=25.0,
           sweep={"grinding/reference": SweepJob("reference", "grinding", cost=30.0, measured_by=(windows.AXIS,))},
           reading=gs.sweep_reading,
           robot=RobotParts(home=_robot_home, full_pose=True, placement="contact"),
           windows={"quiet": QUIET, "disturbance_1": (D1, D1 + D1_LEN), "disturbance_2": (D2, D2 + D2_LEN),
                    "exclude_approach": DOMAIN_EXCLUDE[0], "exclude_disturbance_1": DOMAIN_EXCLUDE[1],
                    "exclude_disturbance_2": DOMAIN_EXCLUDE[2]},
           events={"approach_end": T_APPROACH, "end": T_LONG},
           outputs=Outputs(traces=("grinding_first_contact_{backend}", "grinding_avic_{backend}",
                                   Trace("grinding_controllers_{backend}", every=2), "grinding_variants_{backend}",
                                   "latency_{backend}",
                                   "removal_basic_{backend}", "removal_aic_{backend}", "removal_avic_{backend}"),
                           figures=("fig15", "fig16_17", "grinding_joint_error", "removal"),
                           tables=("removal.csv",), sections=("removal",)),
           seeds=("network", "sensor"))
def run(backend, part, ctx: RunContext) -> Result:
    rd = gs.reading(ctx)
    model = robot_model(ctx)
    variant_path = "spline_bulge" if rd.path == "straight" else "straight"
    runs, lat = {}, None
    sim = gs.simulation_context(ctx)  # what the runs read: the reading without its measurement-only field
    # native contact (profiles native / defaults) supports planes only: the curved-face run is not run there
    native = split(backend)[1] in ("native", "defaults")
    for name, kind, path, joint in RUNS:
        if path == "spline_bulge" and not rd.variants:
            continue
        if path == "curved" and native:
            continue
        p = variant_path if path == "spline_bulge" else path

        def one(kind=kind, p=p, joint=joint, name=name):
            return gs.run_one(backend, kind, sim, path=p, joint=joint, latency=(name == "avic"),
                              disturbed=(name != "avic_undisturbed"))

        # readings that differ only in the recovery window share this run (a sweep group: shared_runs, seeded)
        df, lt = shared_runs.once(sim, ("grinding", backend, name, kind, p, joint), one, seeded=True)
        runs[name] = df
        lat = lt if lt is not None else lat
    r = Result()
    n_short = int(round(T_SHORT / DT))
    first = {"t": runs["basic"]["t"].to_numpy()[:n_short]}
    for k in ("basic", "aic", "avic"):
        for c in ("f_n", "K_d", "B_d"):
            first[f"{c}_{k}"] = runs[k][c].to_numpy()[:n_short]
    tr1 = r.add_trace(f"grinding_first_contact_{backend}", pd.DataFrame(first))
    sl = slice(None, None, LONG_STRIDE)
    dfa = runs["avic"]
    full = {c: dfa[c].to_numpy()[sl] for c in ("t", "f_n", "f_d", "K_d", "B_d", "dist")}
    e, emax, _ = _emax(dfa)
    for j in range(model.dof):
        full[f"q{j + 1}"] = dfa[f"q{j + 1}"].to_numpy()[sl]
        full[f"e{j + 1}_deg"] = e[sl, j]
    full["emax_deg"] = emax[sl]
    for c, v in gm.derived(dfa, gs.task(rd.path, ctx), model, KE, runs["avic_undisturbed"]).items():
        full[c] = v[sl]
    tr2 = r.add_trace(f"grinding_avic_{backend}", pd.DataFrame(full))
    ctl = {"t": full["t"]}
    for k in ("basic", "aic", "avic", "pid"):
        ctl[f"f_n_{k}"] = runs[k]["f_n"].to_numpy()[sl]
        ctl[f"emax_{k}"], ctl[f"erms_{k}"] = (x[sl] for x in _emax(runs[k])[1:])
    tr_ctl = r.add_trace(f"grinding_controllers_{backend}", pd.DataFrame(ctl))
    var = {"t": full["t"], "f_n_avic": full["f_n"]}
    for k in [k for k in ("bulge", "curved") if k in runs]:
        var[f"f_n_{k}"] = runs[k]["f_n"].to_numpy()[sl]
        var[f"emax_{k}"] = _emax(runs[k])[1][sl]
    tr_var = r.add_trace(f"grinding_variants_{backend}", pd.DataFrame(var))
    tr3 = r.add_trace(f"latency_{backend}", pd.DataFrame({"t": np.arange(lat.size) * DT, "step_ms": lat}))
    sc, q0, q1 = "grinding", QUIET[0], QUIET[1]
    r.measure("fig15.basic.mean_force", backend, tr1, "f_n_basic", "mean", scenario=sc, controller="basic",
              label="mean f_n [N]", t0=q0, t1=q1)
    r.measure("fig15.basic.fluctuation", backend, tr1, "f_n_basic", "half_p2p", scenario=sc, controller="basic",
              label="fluctuation [N]", t0=q0, t1=q1)
    r.measure("fig15.aic.peak", backend, tr1, "f_n_aic", "peak", scenario=sc, controller="aic",
              label="first-contact peak [N]", t0=0.0, t1=q0)
    r.measure("fig15.avic.peak", backend, tr1, "f_n_avic", "peak", scenario=sc, controller="avic",
              label="first-contact peak [N]", t0=0.0, t1=q0)
    for cid in ("fig15.avic.fluctuation", "experiment.fluctuation_pm03"):
        r.measure(cid, backend, tr1, "f_n_avic", "half_p2p", scenario=sc, controller="avic",
                  label="fluctuation [N]", t0=q0, t1=q1)
    for k in ("basic", "aic"):
        r.measure(None, backend, tr1, f"f_n_{k}", "peak", scenario=sc, controller=k, label="first-contact peak [N]",
                  t0=0.0, t1=q0)
        r.measure(None, backend, tr1, f"f_n_{k}", "mean_abs_dev", scenario=sc, controller=k,
                  label="mean |f_n - f_d| [N]", target=FD, t0=q0, t1=q1)
    r.measure(None, backend, tr1, "f_n_aic", "half_p2p", scenario=sc, controller="aic", label="fluctuation [N]",
              t0=q0, t1=q1)
    dwin = dict(t0=D1, t1=D1 + D1_LEN + 0.5)
    r.measure("fig17.joints34.largest", backend, tr2, tuple(f"e{j}_deg" for j in range(1, model.dof + 1)),
              "max_abs_error",
              combine="top2_margin", scenario=sc, controller="avic", **dwin)
    # The words: "outside the approach and disturbance windows" -> the whole run minus the named windows of
    # paper_repro.windows, from the trace: the measured contact onset and the logged disturbance edges, each
    # with the reading's recovery (literal 1 s); every other declared recovery length is a variant row.
    def domain(rec):
        return dict(t0=0.0, t1=T_LONG, exclude=windows.exclude(full["t"], full["f_n"], full["dist"], rec))

    dom = domain(rd.recovery)
    for rec in windows.RECOVERY_OPTIONS:
        vr = "primary" if rec == rd.recovery else f"recovery_{windows.option(rec)}"
        dm = dom if rec == rd.recovery else domain(rec)
        r.measure("abstract.tracking_error", backend, tr2, "emax_deg", "peak_abs_domain", scenario=sc,
                  controller="avic", label="max |e| outside approach/disturbances [deg]", variant=vr, **dm)
        r.measure("conclusion.tracking_error", backend, tr2, "emax_deg", "peak_abs_domain", scenario=sc,
                  controller="avic", scale=np.pi / 180.0, variant=vr, **dm)
        for cid in ("abstract.force_error", "conclusion.ss_force_error"):
            r.measure(cid, backend, tr2, "f_n", "mean_abs_dev_domain", scenario=sc, controller="avic",
                      label="mean |f_n - f_d| outside approach/disturbances [N]", target=FD, variant=vr, **dm)
    r.info["windows"] = {"contact_onset": windows.contact_onset(full["t"], full["f_n"]),
                         "disturbances": windows.edges(full["t"], full["dist"]), "recovery": rd.recovery,
                         "exclude": dom["exclude"], "words": windows.WORDS}
    r.measure(None, backend, tr2, "emax_deg", "peak", scenario=sc, controller="avic",
              label="max |e| quiet window [2.5, 4) s [deg] (the earlier, narrower recipe)", t0=q0, t1=q1)
    r.measure("conclusion.adjust_62pct", backend, tr1, ("f_n_avic", "f_n_aic"), "settling_time",
              combine="improve_pct", scenario=sc, target=FD, t_event=0.0, band=1.0 / FD, t1=q1)
    r.measure("conclusion.latency", backend, tr3, "step_ms", "mean", scenario=sc, controller="avic",
              label="controller step [ms]")
    gm.measure_issue15(r, backend, tr_ctl=tr_ctl, tr_avic=tr2, tr_var=tr_var, dom=dom,
                       windows=[tuple(w) for w in dom["exclude"][1:]],
                       d_ends=windows.recoveries(full["t"], full["dist"]), variants=rd.variants,
                       variant=variant_path, curved="curved" in runs)
    r.info["choices"] = {"grinding": __doc__.split("\n\n", 1)[1].replace("\n", " ")}
    removal.add_outputs(r, backend, {k: runs[k] for k in ("basic", "aic", "avic")}, gs.task(rd.path, ctx), model,
                        quiet_start=QUIET[0], windows=((D1, D1_LEN), (D2, D2_LEN)))
    return r
