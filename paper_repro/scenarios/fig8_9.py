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
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from paper_repro.scenarios.common import Result, joint_home, make_plant, robot_model
from paper_repro.scenarios.suite import SUITE

FIGURES = ("fig8", "fig9")
CLAIMS = ("fig8.nftsmc.fastest", "fig8.nftsmc_vs_smc.faster_pct", "abstract.convergence_vs_smc",
          "abstract.pid_improvement", "conclusion.smc_improvement", "fig9.smc.chattering", "fig9.nftsmc_sgn.chattering")
Q_HOME = np.array([0.0, -1.2, 1.5, -1.87, -1.57, 0.0])
A, F, OFFSET, T, DT = 0.1, 0.2, 0.05, 6.0, 1e-3
T_DIST, D_DIST = 4.0, 1.0
TAU_DIST = (10.0, 10.0, 5.0, 2.0, 2.0, 1.0)
THR_DEG = 0.4
CTRLS = ("nftsmc", "nftsmc_sgn", "nftsmc_rec", "pid", "smc")


def jobs(backends6):
    return [(b, "fig8_9") for b in backends6]


def reference(t, home=Q_HOME):
    w = 2 * np.pi * F
    return home + A * np.sin(w * t), np.full(6, A * w * np.cos(w * t)), np.full(6, -A * w * w * np.sin(w * t))


def _controller(name, model, ctx=None):
    from core.params import DOBParams, NFTSMCParams, PIDParams, SMCParams
    from core.position.controller import DOBTrackingController

    nf = dict((ctx or {}).get("nftsmc", {}))  # a reading's NFTSMC overrides (the reconstruction sweep)
    if name == "nftsmc":
        law, p = "nftsmc", NFTSMCParams.paper_fig8(**nf)
    elif name == "nftsmc_sgn":
        law, p = "nftsmc", NFTSMCParams.paper_fig8(**{**nf, "switching": "sgn"})
    elif name == "nftsmc_rec":
        law, p = "nftsmc", NFTSMCParams.paper_fig8(**{**nf, "convention": "reciprocal"})
    elif name == "pid":
        law, p = "pid", PIDParams.paper_fig8()
    else:
        law, p = "smc", SMCParams(**(ctx or {}).get("smc", {"c": 5.0, "h": 6.0}))
    home = (ctx or {}).get("q_home", Q_HOME)  # another arm's IK home (--robot), else Q_HOME
    return DOBTrackingController(model, law, p, DOBParams(), lambda t: reference(t, home))


@SUITE.add(figures=FIGURES, jobs=jobs, claims=CLAIMS, cost=8.0)
def run(backend, part, ctx) -> Result:
    from core.plant_models import FrictionParams
    from core.runner import Disturbance, run_closed_loop

    r = Result()
    model = robot_model(ctx)
    home = joint_home(ctx, Q_HOME, A + OFFSET, model)  # Q_HOME itself on the project arm
    ctx = {**(ctx or {}), "q_home": home}
    q0 = reference(0.0, home)[0] + OFFSET
    cols = {}
    for name in CTRLS:
        with make_plant(backend, ctx, dt=DT, friction=FrictionParams.ur5_like()) as plant:  # closed on error too
            df = run_closed_loop(plant, _controller(name, model, ctx), T, q0,
                                 disturbances=[Disturbance(T_DIST, D_DIST, tau=TAU_DIST)])
        t = df["t"].to_numpy()
        qd = np.array([reference(x, home)[0] for x in t])
        e = np.degrees(df[[f"q{i + 1}" for i in range(6)]].to_numpy() - qd)
        cols["t"] = t
        for j in range(6):
            cols[f"tau{j + 1}_{name}"] = df[f"tau{j + 1}"].to_numpy()
        cols[f"emax_{name}"] = np.max(np.abs(e), axis=1)
        cols[f"erms_{name}"] = np.sqrt(np.mean(e * e, axis=1))
    tr = r.add_trace(f"fig8_9_{backend}", pd.DataFrame(cols))
    sc = "fig8_9"
    for prim, variant in (("nftsmc", "primary"), ("nftsmc_rec", "reciprocal")):
        conv = dict(metric="time_to_reach_window", threshold=THR_DEG, t0=0.0, t1=T_DIST - DT)
        r.measure("fig8.nftsmc.fastest", backend, tr, (f"emax_{prim}", "emax_pid", "emax_smc"), combine="margin",
                  scenario=sc, variant=variant, **conv)
        for cid in ("fig8.nftsmc_vs_smc.faster_pct", "abstract.convergence_vs_smc"):
            r.measure(cid, backend, tr, (f"emax_{prim}", "emax_smc"), combine="improve_pct", scenario=sc,
                      variant=variant, **conv)
        r.measure("abstract.pid_improvement", backend, tr, (f"erms_{prim}", "erms_pid"), "rms_error",
                  combine="improve_pct", scenario=sc, variant=variant)
        r.measure("conclusion.smc_improvement", backend, tr, (f"erms_{prim}", "erms_smc"), "rms_error",
                  combine="improve_pct", scenario=sc, variant=variant)
        r.measure("fig9.smc.chattering", backend, tr,
                  tuple(f"tau{j}_smc" for j in range(1, 7)) + tuple(f"tau{j}_{prim}" for j in range(1, 7)),
                  "chattering_index", combine="ratio_halves", scenario=sc, variant=variant, t0=0.5)
    r.measure("fig9.nftsmc_sgn.chattering", backend, tr,
              tuple(f"tau{j}_nftsmc_sgn" for j in range(1, 7)) + tuple(f"tau{j}_nftsmc" for j in range(1, 7)),
              "chattering_index", combine="ratio_halves", scenario=sc, t0=0.5)
    for name in CTRLS:
        kw = dict(scenario=sc, controller=name)
        r.measure(None, backend, tr, f"emax_{name}", "time_to_reach_window", label="t_conv(0.4 deg) [s]",
                  threshold=THR_DEG, t0=0.0, t1=T_DIST - DT, **kw)
        r.measure(None, backend, tr, f"erms_{name}", "rms_error", label="RMS e [deg]", **kw)
        r.measure(None, backend, tr, f"emax_{name}", "peak", label="max |e| in disturbance [deg]", t0=T_DIST,
                  t1=T_DIST + D_DIST + 1.0, **kw)
        r.measure(None, backend, tr, tuple(f"tau{j}_{name}" for j in range(1, 7)), "chattering_index",
                  combine="max", label="chattering (max over joints) [N m]", t0=0.5, **kw)
    r.info["choices"] = {"fig8_9": __doc__.split("\n\n", 1)[1].replace("\n", " ")}
    return r
