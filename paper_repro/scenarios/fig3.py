"""Fig. 3: the switching functions sgn, sat, atan, tanh, theta, fal on s in [-1, 1].

Widths (ours, docs/EQUATIONS.md section 9): Delta = eps = delta = 0.05 for sat/atan/tanh/theta;
fal with kappa = 0.5, phi = 0.05.  Column ``t`` holds the abscissa s (traces need t first).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from core import switching
from paper_repro import figures_paper as fp
from paper_repro.scenarios.common import Result
from paper_repro.scenarios.suite import SUITE, Outputs, SweepJob

FIGURES = ("fig3",)
CLAIMS = ("fig3.switching.approach_one", "fig3.fal.continuous", "fig3.sgn.discontinuous")
W = 0.05
KAPPA, PHI = 0.5, 0.05


def jobs(backends6):
    return [("model", "fig3")]


@SUITE.add(figures={"fig3": fp.fig3}, jobs=jobs, claims=CLAIMS, cost=0.3,
           sweep={"fig3/model": SweepJob("model", "fig3")},
           outputs=Outputs(traces=("fig3_switching",), figures=("fig3",)))
def run(backend, part, ctx) -> Result:
    r = Result()
    s = np.round(np.linspace(-1.0, 1.0, 20001), 12)
    df = pd.DataFrame({"t": s, "sgn": switching.sgn(s), "sat": switching.sat(s, W), "atan": switching.atan(s, W),
                       "tanh": switching.tanh(s, W), "theta": switching.theta(s, W),
                       "fal": switching.fal(s, KAPPA, PHI)})
    tr = r.add_trace("fig3_switching", df)
    r.measure("fig3.switching.approach_one", "model", tr, ("sat", "atan", "tanh", "theta", "fal"), "value_at",
              combine="min", scenario="fig3", at=1.0)
    r.measure("fig3.fal.continuous", "model", tr, "fal", "max_jump", scenario="fig3")
    r.measure("fig3.sgn.discontinuous", "model", tr, "sgn", "max_jump", scenario="fig3")
    r.info["choices"] = {"fig3": f"sat/atan/tanh/theta width {W}; fal kappa={KAPPA}, phi={PHI}; s grid step 1e-4"}
    return r
