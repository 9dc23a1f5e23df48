"""Fig. 5 as the paper means it: the activation-function characteristic curve of (61) (issue 15 item 6).

The paper's Fig. 5 caption is "Activation function characteristic curve": the first-layer units
of the network, drawn here from the network parameters in use (the AVIC controller every scenario
builds, ``paper_repro.scenarios.common.force_controller``; centres and widths of
``core.force.params.RNNParams``, Table 1 being lost) under the literal ``gauss_centre`` reading
of (61), ``h_i = exp(-(dF - c_i)^2 / (2 b_i^2))`` with c_i the centre (docs/EQUATIONS.md (61)).
Each unit is evaluated by the network's own compiled forward pass
(:func:`core.force.rnn_kernels.rnn_forward`) on dF in [-30, 30] N, 0.01 N apart: twice the
Fig. 10 set-point, covering the force errors of the Fig. 10 and grinding runs.  Column ``t``
holds the abscissa dF (traces need t first).

The trend the text states ("the magnitude of the force error is inversely proportional to the
stiffness coefficient and the damping coefficient ... expressed using a function, which is then
used as the activation function"): each unit's output falls as |dF| grows, measured as the
Spearman rank correlation of h_i with |dF| (claim ``fig5.activation.inverse_trend``, worst unit).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from core.force.rnn_init import init_theta
from core.force.rnn_kernels import rnn_config, rnn_forward
from paper_repro import figure_fig5
from paper_repro.scenarios.common import Result, RunContext, as_context, force_controller
from paper_repro.scenarios.suite import SUITE, Outputs

FIGURES = ("fig5",)
CLAIMS = ("fig5.activation.inverse_trend",)
DF_MAX, DF_STEP = 30.0, 0.01


def jobs(backends6):
    return [("model", "fig5")]


def activation_curves(p, dt: float) -> pd.DataFrame:
    """``t`` = dF grid and one column ``h_i`` per first-layer unit, from the network's forward pass
    (``dt`` only sets the learning rates in the configuration, which the forward pass does not use)."""
    cfg = rnn_config(p, dt=dt)
    theta = init_theta(p)
    x_grid = np.round(np.arange(-DF_MAX, DF_MAX + DF_STEP / 2, DF_STEP), 10)
    H = np.empty((x_grid.size, p.n1))
    x = np.zeros(p.n_in)
    z = np.zeros(p.n2)
    h, y, o = np.zeros(p.n1), np.zeros(p.n2), np.zeros(p.n2)
    for k, v in enumerate(x_grid):
        x[:] = 0.0
        x[0] = v  # n_in = 2 adds dF - dF_prev: held at 0, the curve over dF alone
        rnn_forward(cfg, theta, x, z, h, y, o)
        H[k] = h
    return pd.DataFrame({"t": x_grid, **{f"h_{i}": H[:, i] for i in range(p.n1)}})


@SUITE.add(figures={"fig5": figure_fig5.draw}, jobs=jobs, claims=CLAIMS, cost=0.5,
           outputs=Outputs(traces=("fig5_activation",), figures=("fig5",)))
def run(backend, part, ctx: RunContext) -> Result:
    ctx = as_context(ctx)
    r = Result()
    dt = 2e-4  # the Fig. 10 step; the curves do not depend on it
    p = force_controller("avic", dt, "inverse", ctx.cal, rnn_seed=ctx.seeds.rnn).rnn
    df = activation_curves(p, dt)
    tr = r.add_trace("fig5_activation", df)
    units = tuple(c for c in df.columns if c != "t")
    r.measure("fig5.activation.inverse_trend", "model", tr, units, "rank_corr_abs", combine="max", scenario="fig5",
              label="max over units of rank corr(h_i, |dF|)")
    for u in units:
        r.measure(None, "model", tr, u, "rank_corr_abs", scenario="fig5", controller=u,
                  label="rank corr(h_i, |dF|)")
    r.info["activation"] = {"centres": np.asarray(p.centers).ravel().tolist(),
                            "widths": np.asarray(p.widths).ravel().tolist(), "n_in": p.n_in}
    r.info["choices"] = {"fig5": "activation curves of (61), gauss_centre reading, from the AVIC network's "
                                 f"parameters in use (centres {np.asarray(p.centers).ravel().tolist()} N, widths "
                                 f"{np.asarray(p.widths).ravel().tolist()} N), dF in [-30, 30] N"}
    return r
