"""Figs. 15-18: the grinding experiment as a virtual experiment on every 6-DOF plant.

core.hybrid.GrindingTask.spoke(): a planar spoke face inclined 15 deg about y, tool path
by cubic spline through 7 surface points (with a 10 mm lateral bulge), approach from a
2 mm standoff, f_d = 25 N, 1 kHz; sensor model: 0.05 N resolution, 0.05 N white noise
(the paper's "+-0.05 N" resolution), one-cycle (1 ms UDP) delay; friction ur5_like;
k_e = 3500 N/m, b_e = 0 (ours).  Hybrid controller: admittance mode, DOB-NFTSMC literal
gains, force loop basic / AIC / AVIC with the calibrated (m, b, k, initial estimates).

Timeline: the paper's disturbances at 7 s (for 2 s) and 26.5 s (for 1.5 s); AVIC runs
30 s along the whole path (its long trace is stored at 500 Hz, every second control
step); basic impedance and AIC run 4 s (first contact + quiet window, stored at 1 kHz).
Disturbance: a 20 N pull along the surface normal (away from the work) at the tool.
Quiet window for means and fluctuations: [2.5, 4.0) s.  The "outside the approach and disturbance
windows" claims (tracking and force error) use the whole run minus DOMAIN_EXCLUDE.
"""
from __future__ import annotations

import time

import numpy as np
import pandas as pd

from paper_repro import removal
from paper_repro.scenarios.common import Result, force_controller, initial_configuration, make_plant, place, robot_model
from paper_repro.scenarios.suite import SUITE

FIGURES = ("fig15", "fig16", "fig17", "fig18")
CLAIMS = ("fig15.basic.mean_force", "fig15.basic.fluctuation", "fig15.aic.peak", "fig15.avic.peak",
          "fig15.avic.fluctuation", "experiment.fluctuation_pm03", "fig15.avic.recovery_1", "fig15.avic.recovery_2",
          "fig17.joints34.largest", "abstract.tracking_error", "conclusion.tracking_error", "abstract.force_error",
          "conclusion.ss_force_error", "conclusion.adjust_62pct", "conclusion.latency",
          "experiment.uniform_force_distribution")
DT, FD, KE = 1e-3, 25.0, 3500.0
SPOKE_CENTRE = (0.50, 0.11, 0.20)  # the spoke face's centre for the project arm (placed for a --robot run)
T_SHORT, T_LONG = 4.0, 30.0
D1, D1_LEN, D2, D2_LEN = 7.0, 2.0, 26.5, 1.5
LONG_STRIDE = 2  # store the 30 s AVIC trace at 500 Hz
QUIET = (2.5, 4.0 - DT)
F_DIST = 20.0
# The domain of the "outside the approach and disturbance windows" claims (issue 15): every transient
# event (contact onset at the end of the 1 s approach, each disturbance) is excluded from its start
# until RECOVERY seconds after it ends; one rule for all three, declared before measuring.
T_APPROACH, RECOVERY = 1.0, 1.0
DOMAIN_EXCLUDE = ((0.0, T_APPROACH + RECOVERY), (D1, D1 + D1_LEN + RECOVERY), (D2, D2 + D2_LEN + RECOVERY))


def jobs(backends6):
    return [(b, "grinding") for b in backends6]


def _task(ctx=None):
    from core.hybrid import GrindingTask

    return GrindingTask.spoke(duration=T_LONG, t_approach=T_APPROACH, path_time=T_LONG - 1.5, f_d=FD,
                              centre=place(ctx, SPOKE_CENTRE))  # placed for a --robot run


def _run(backend, kind, T, ctx):
    import backends
    from core.hybrid import HybridController
    from core.params import DOBParams, NFTSMCParams
    from core.plant_models import FrictionParams, SensorParams
    from core.runner import Disturbance, run_closed_loop

    task = _task(ctx)
    model = robot_model(ctx)
    q0 = initial_configuration(task, model, ctx)
    ctrl = HybridController(model, task, force_controller(kind, DT, "inverse", ctx.get("cal")),
                            NFTSMCParams.paper_fig8(), DOBParams(), dt=DT)
    surface, on_step = removal.process_surface(task, ctx.get("process"), DT)  # process disturbances (opt-in)
    plant = make_plant(backend, ctx, dt=DT, contact=backends.Contact(surface, KE, 0.0),
                          sensor=SensorParams(noise_std=0.05, resolution=0.05, delay_steps=1, seed=7),
                          friction=FrictionParams.ur5_like())
    w = np.zeros(6)
    w[:3] = -F_DIST * task.normal
    dist = [Disturbance(D1, D1_LEN, wrench=w), Disturbance(D2, D2_LEN, wrench=w)] if T > D1 else []
    df = run_closed_loop(plant, ctrl, T, q0, disturbances=dist, on_step=on_step)
    lat = None
    if kind == "avic":
        st = plant.state()
        out = np.zeros(6)
        wr = plant.tool_wrench()
        times = np.empty(2000)
        for i in range(times.size):
            t0 = time.perf_counter()
            ctrl(T + (i + 1) * DT, st.q, st.qd, wr, out)
            times[i] = (time.perf_counter() - t0) * 1e3
        lat = times
    plant.close()
    return df, lat


@SUITE.add(figures=FIGURES, jobs=jobs, claims=CLAIMS, cost=20.0)
def run(backend, part, ctx) -> Result:
    r = Result()
    runs = {k: _run(backend, k, T_LONG if k == "avic" else T_SHORT, ctx) for k in ("basic", "aic", "avic")}
    n_short = len(runs["basic"][0])
    first = {"t": runs["basic"][0]["t"].to_numpy()}
    for k, (df, _) in runs.items():
        first[f"f_n_{k}"] = df["f_n"].to_numpy()[:n_short]
        first[f"K_d_{k}"] = df["K_d"].to_numpy()[:n_short]
        first[f"B_d_{k}"] = df["B_d"].to_numpy()[:n_short]
    tr1 = r.add_trace(f"grinding_first_contact_{backend}", pd.DataFrame(first))
    dfa = runs["avic"][0].iloc[::LONG_STRIDE].reset_index(drop=True)
    full = {"t": dfa["t"].to_numpy(), "f_n": dfa["f_n"].to_numpy(), "f_d": dfa["f_d"].to_numpy(),
            "K_d": dfa["K_d"].to_numpy(), "B_d": dfa["B_d"].to_numpy()}
    e = np.degrees(dfa[[f"e{j}" for j in range(1, 7)]].to_numpy())
    for j in range(6):
        full[f"q{j + 1}"] = dfa[f"q{j + 1}"].to_numpy()
        full[f"e{j + 1}_deg"] = e[:, j]
    full["emax_deg"] = np.max(np.abs(e), axis=1)
    tr2 = r.add_trace(f"grinding_avic_{backend}", pd.DataFrame(full))
    lat = runs["avic"][1]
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
    for cid, t_end, t_next in (("fig15.avic.recovery_1", D1 + D1_LEN, D2 - DT),
                               ("fig15.avic.recovery_2", D2 + D2_LEN, T_LONG)):
        r.measure(cid, backend, tr2, "f_n", "settling_time", scenario=sc, controller="avic",
                  label=cid.split(".")[-1] + " [s]", target=FD, t_event=t_end, band=1.0 / FD, t1=t_next)
    dwin = dict(t0=D1, t1=D1 + D1_LEN + 0.5)
    r.measure("fig17.joints34.largest", backend, tr2, tuple(f"e{j}_deg" for j in range(1, 7)), "max_abs_error",
              combine="top2_margin", scenario=sc, controller="avic", **dwin)
    # The words: "outside the approach and disturbance windows" -> the whole run minus the declared
    # DOMAIN_EXCLUDE windows (approach + contact onset, each disturbance, each with RECOVERY after it).
    dom = dict(t0=0.0, t1=T_LONG, exclude=DOMAIN_EXCLUDE)
    r.measure("abstract.tracking_error", backend, tr2, "emax_deg", "peak_abs_domain", scenario=sc,
              controller="avic", label="max |e| outside approach/disturbances [deg]", **dom)
    r.measure("conclusion.tracking_error", backend, tr2, "emax_deg", "peak_abs_domain", scenario=sc,
              controller="avic", scale=np.pi / 180.0, **dom)
    for cid in ("abstract.force_error", "conclusion.ss_force_error"):
        r.measure(cid, backend, tr2, "f_n", "mean_abs_dev_domain", scenario=sc, controller="avic",
                  label="mean |f_n - f_d| outside approach/disturbances [N]", target=FD, **dom)
    r.measure(None, backend, tr2, "emax_deg", "peak", scenario=sc, controller="avic",
              label="max |e| quiet window [2.5, 4) s [deg] (the earlier, narrower recipe)", t0=q0, t1=q1)
    r.measure("conclusion.adjust_62pct", backend, tr1, ("f_n_avic", "f_n_aic"), "settling_time",
              combine="improve_pct", scenario=sc, target=FD, t_event=0.0, band=1.0 / FD, t1=q1)
    r.measure("conclusion.latency", backend, tr3, "step_ms", "mean", scenario=sc, controller="avic",
              label="controller step [ms]")
    r.info["choices"] = {"grinding": __doc__.split("\n\n", 1)[1].replace("\n", " ")}
    removal.add_outputs(r, backend, {k: df for k, (df, _) in runs.items()}, _task(ctx), robot_model(ctx),
                        quiet_start=QUIET[0], windows=((D1, D1_LEN), (D2, D2_LEN)))
    return r
