"""Unmodelled friction (issue 15 item 5): the Figs. 8-9 tracking and the grinding path on a plant
whose friction is not the model (2).

Every other scenario's plant has friction (2) with ``FrictionParams.ur5_like()``, the model the
paper writes down; the controllers model no friction explicitly (the DOB (5) lumps it into xi).
Here the plant has ``StribeckFriction.mismatch_ur5()`` instead: a Stribeck curve (Coulomb level
0.8x, break-away 1.5x the model's f_c + f_o, Stribeck velocity 0.1 rad/s, viscous 1.5x at t = 0)
with a linear thermal drift (viscous -2 %/s, Coulomb/break-away -0.5 %/s over the first 30 s,
then held); see core.plant_models and docs/RECONSTRUCTION.md G9b.  Each run is repeated on the
nominal plant (2), same everything else, for the side-by-side numbers.  Runs: the Figs. 8-9
scenario (its trajectory, start offset, [4, 5) s joint disturbance, DOB-NFTSMC with the literal
and the reciprocal gain convention, 6 s at 1 kHz) and the grinding scenario's 30 s AVIC run
(its task, sensor, contact, disturbances and controller).  Claim bound: the paper's only stated
accuracy, "position tracking error reduced to <0.4 deg" (abstract), over the domain of
abstract.tracking_error (the whole run minus approach, each disturbance and 1 s recovery);
on the 6 s Figs. 8-9 run the same rule leaves [2, 4) s (2 s approach, [4, 6) s disturbance +
recovery).  The unmodelled torque max_j |F_plant - F_(2)| along each mismatched run is stored.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

import backends
from core.model import RobotModel
from core.plant_models import FrictionParams, StribeckFriction, friction_torque, stribeck_torque
from core.runner import Disturbance, run_closed_loop
from paper_repro import shared_runs, windows
from paper_repro.scenarios import fig8_9 as f89
from paper_repro.scenarios import grinding as gr
from paper_repro.scenarios import grinding_setup as gs
from paper_repro.scenarios.common import Result, RunContext, as_context
from paper_repro.scenarios.suite import SUITE, Outputs, Trace

FIGURES = ("friction",)
CLAIMS = ("friction.unmodelled.tracking",)
THR_DEG = 0.4  # the abstract's bound
FRICTIONS = ("nominal", "mismatch")
#: the Figs. 8-9 domain by the grinding rule: 2 s approach, the disturbance + 1 s recovery excluded
F89_EXCLUDE = ((0.0, 2.0), (f89.T_DIST, f89.T_DIST + f89.D_DIST + gr.RECOVERY))
F89_CTRLS = (("nftsmc", "fig8_9_literal"), ("nftsmc_rec", "fig8_9_reciprocal"))


def jobs(backends6):
    return [(b, "friction") for b in backends6]


def plant_friction(kind: str):
    """The plant friction of a run: ``nominal`` (2) as in every other scenario, or the ``mismatch``."""
    return FrictionParams.ur5_like() if kind == "nominal" else StribeckFriction.mismatch_ur5()


def unmodelled_torque(t, qd) -> np.ndarray:
    """max_j |F_mismatch(qd_j, t) - F_(2)(qd_j)| per sample (the torque the model (2) misses)."""
    nom, mm = FrictionParams.ur5_like(), StribeckFriction.mismatch_ur5()
    return np.array([float(np.max(np.abs(stribeck_torque(v, x, mm) - friction_torque(v, nom))))
                     for x, v in zip(t, qd)])


def _qd(df) -> np.ndarray:
    return df[[f"qd{j + 1}" for j in range(6)]].to_numpy()


def run_fig8_9(backend, ctrl: str, friction: str, ctx=None) -> pd.DataFrame:
    """The Figs. 8-9 closed loop of controller ``ctrl`` on ``backend`` with the plant friction ``friction``."""
    model = RobotModel()
    q0 = f89.reference(0.0)[0] + f89.OFFSET
    with backends.make(backend, dt=f89.DT, friction=plant_friction(friction)) as plant:
        return run_closed_loop(plant, f89._controller(ctrl, model), f89.T, q0,
                               disturbances=[Disturbance(f89.T_DIST, f89.D_DIST, tau=f89.TAU_DIST)])


def run_grinding(backend, friction: str, ctx=None) -> pd.DataFrame:
    """The grinding scenario's 30 s AVIC run on ``backend`` (its literal reading: primary path, the
    normal pull) with the plant friction ``friction``: ``grinding_setup.run_one`` itself."""
    c = as_context(ctx)
    return gs.run_one(backend, "avic", RunContext(cal=c.cal, seeds=c.seeds), friction=plant_friction(friction))[0]


def _emax_deg(e_rad) -> np.ndarray:
    return np.max(np.abs(np.degrees(e_rad)), axis=1)


def fig8_9_emax(df) -> np.ndarray:
    """max_j |q_j - q_d,j| (deg) of a Figs. 8-9 run, as the fig8_9 scenario computes it."""
    qd_ref = np.array([f89.reference(x)[0] for x in df["t"].to_numpy()])
    return _emax_deg(df[[f"q{j + 1}" for j in range(6)]].to_numpy() - qd_ref)


@SUITE.add(figures=FIGURES, jobs=jobs, claims=CLAIMS, cost=12.0,
           outputs=Outputs(traces=("friction_fig8_9_{backend}", Trace("friction_grinding_{backend}", every=10))),
           seeds=("network", "sensor"))
def run(backend, part, ctx: RunContext) -> Result:
    r = Result()
    cols: dict = {}
    for ctrl, _ in F89_CTRLS:
        for fr in FRICTIONS:
            # no seed stream (no network, ideal sensor): the seeds of one ensemble share it (paper_repro.shared_runs)
            df = shared_runs.once(as_context(ctx), ("friction", "fig8_9", backend, ctrl, fr),
                                  lambda: run_fig8_9(backend, ctrl, fr, ctx))  # noqa: B023 - called at once
            t = df["t"].to_numpy()
            cols["t"] = t
            cols[f"emax_{ctrl}_{fr}"] = fig8_9_emax(df)
            if fr == "mismatch":
                cols[f"dtau_{ctrl}"] = unmodelled_torque(t, _qd(df))
    tr1 = r.add_trace(f"friction_fig8_9_{backend}", pd.DataFrame(cols))
    g = {}
    for fr in FRICTIONS:
        df = run_grinding(backend, fr, ctx).iloc[::gr.LONG_STRIDE].reset_index(drop=True)
        g["t"] = df["t"].to_numpy()
        g[f"emax_{fr}"] = _emax_deg(df[[f"e{j}" for j in range(1, 7)]].to_numpy())
        g[f"f_n_{fr}"], g[f"dist_{fr}"] = df["f_n"].to_numpy(), df["dist"].to_numpy()  # paper_repro.windows
        if fr == "mismatch":
            g["dtau"] = unmodelled_torque(g["t"], _qd(df))
    tr2 = r.add_trace(f"friction_grinding_{backend}", pd.DataFrame(g))
    sc, cid = "friction", "friction.unmodelled.tracking"
    for rec in windows.RECOVERY_OPTIONS:  # the grinding claims' windows, from this run's trace (paper_repro.windows)
        vr = "primary" if rec == windows.RECOVERY_LITERAL else f"recovery_{windows.option(rec)}"
        dm = {fr: dict(t0=0.0, t1=gr.T_LONG, exclude=windows.exclude(g["t"], g[f"f_n_{fr}"], g[f"dist_{fr}"], rec))
              for fr in ("mismatch", "nominal")}
        r.measure(cid, backend, tr2, "emax_mismatch", "peak_abs_domain", scenario=sc, controller="avic",
                  label="max |e| outside approach/disturbances, mismatched friction [deg]", variant=vr,
                  **dm["mismatch"])
        r.measure(None, backend, tr2, "emax_nominal", "peak_abs_domain", scenario=sc, controller="avic",
                  label="max |e| outside approach/disturbances, nominal friction (2) [deg]", variant=vr,
                  **dm["nominal"])
    r.measure(None, backend, tr2, "dtau", "peak", scenario=sc, controller="avic",
              label="max unmodelled friction torque |F_plant - F_(2)| [N m]")
    f89dom = dict(t0=0.0, t1=f89.T, exclude=F89_EXCLUDE)
    for ctrl, variant in F89_CTRLS:
        r.measure(cid, backend, tr1, f"emax_{ctrl}_mismatch", "peak_abs_domain", scenario=sc, controller=ctrl,
                  variant=variant, **f89dom)
        r.measure(None, backend, tr1, f"emax_{ctrl}_nominal", "peak_abs_domain", scenario=sc, controller=ctrl,
                  label=f"Figs. 8-9 max |e| on [2, 4) s, nominal friction (2) [deg] ({variant})", **f89dom)
        r.measure(None, backend, tr1, f"dtau_{ctrl}", "peak", scenario=sc, controller=ctrl,
                  label=f"Figs. 8-9 max unmodelled friction torque [N m] ({variant})")
    r.info["choices"] = {"friction": __doc__.split("\n\n", 1)[1].replace("\n", " ")}
    return r
