"""The text beside Fig. 5 / eq. (60): force error versus impedance stiffness and damping (1-DOF plant).

Not the paper's Fig. 5 (its caption: "Activation function characteristic curve", drawn by the
``fig5_activation`` scenario): these step responses test the sentence "the magnitude of the force
error is inversely proportional to the stiffness coefficient and the damping coefficient", a
statement of the text (claims ``fig5.force_error_vs_*``, ids kept so that the committed results stay
valid; their rows say they are the text's).  Was the ``fig5`` scenario (issue 15).

Basic impedance control (fixed x_d, fixed m, b, k) on the 1-DOF plant (k_e = 3500,
x_e = 0.055, f_d = 15 N, 0.2 ms, ideal servo).  Stiffness sweep: x_d is 2 mm short of
the ideal reference x_e + f_d/k_e (so (45) predicts a non-zero steady error), k in
{50, 400} N/m, b = 60.  Damping sweep: ideal x_d, k = 100, b in {30, 240}: the peak
|f_e - f_d| during first contact.
"""
from __future__ import annotations

import pandas as pd

from backends.reference.force1d import ForcePlant1D, run_force_1d
from core.force.controllers import BasicImpedanceController
from core.force.params import ContactParams, ImpedanceParams
from paper_repro import figures_paper as fp
from paper_repro.scenarios.common import Result
from paper_repro.scenarios.suite import SUITE, Outputs, SweepJob

FIGURES = ("fig5_impedance_sweep",)
CLAIMS = ("fig5.force_error_vs_stiffness", "fig5.force_error_vs_damping")
KE, XE, FD, DT, T = 3500.0, 0.055, 15.0, 2e-4, 2.0


def jobs(backends6):
    return [("force1d", "impedance_sweep")]


def _run(b, k, xd):
    ctrl = BasicImpedanceController(DT, ImpedanceParams(m=1.0, b=b, k=k), x_d=xd)
    return run_force_1d(ctrl, ForcePlant1D(contact=ContactParams(k_e=KE, b_e=0.0, x_e=XE)), FD, T, DT)


@SUITE.add(figures={"fig5_impedance_sweep": fp.fig5_impedance_sweep}, jobs=jobs, claims=CLAIMS, cost=0.6,
           sweep={"fig5/force1d": SweepJob("force1d", "impedance_sweep")},
           outputs=Outputs(traces=("fig5_impedance_sweep_force1d",), figures=("fig5_impedance_sweep",)))
def run(backend, part, ctx) -> Result:
    r = Result()
    ideal = XE + FD / KE
    cols = {}
    t = None
    for k in (50.0, 400.0):
        df = _run(60.0, k, ideal - 0.002)
        t = df["t"]
        cols[f"f_k{int(k)}"] = df["f_e"]
    for b in (30.0, 240.0):
        df = _run(b, 100.0, ideal)
        cols[f"df_b{int(b)}"] = (df["f_e"] - FD).abs()
        cols[f"f_b{int(b)}"] = df["f_e"]
    out = pd.DataFrame({"t": t, **cols})
    tr = r.add_trace("fig5_impedance_sweep_force1d", out)
    r.measure("fig5.force_error_vs_stiffness", "force1d", tr, ("f_k50", "f_k400"), "steady_state_error",
              combine="diff", scenario="fig5_impedance_sweep", target=FD)
    r.measure("fig5.force_error_vs_damping", "force1d", tr, ("df_b30", "df_b240"), "peak", combine="diff", t0=0.1,
              scenario="fig5_impedance_sweep")
    r.info["choices"] = {"fig5_impedance_sweep": "basic impedance on the 1-DOF plant; stiffness sweep with x_d 2 mm "
                                                 "short of x_e + f_d/k_e (k = 50 vs 400, b = 60); damping sweep with "
                                                 "ideal x_d (b = 30 vs 240, k = 100)"}
    return r
