"""Two issue-15 claims measured on the Fig. 10 runs (called from ``fig10._emit``; not a scenario itself).

* ``eq52.zero_ss_error``: (52) says the adaptive law leaves zero steady-state force error; measured
  as the largest AIC steady-state error over cases a-d.
* ``fig10c.avic.ss_unchanged``: AVIC's steady-state error "remains unchanged" under the position
  change of case c, compared with case a (as the AIC row's "increase of 0.08 N" is).

Steady-state error = mean |f_e - f_d| over the last 0.2 s of each 3 s run, the window of every
``fig10*.ss_error`` row (core.metrics.steady_state_error on the error signal f_e - f_d, target 0).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["CLAIMS", "emit"]

CLAIMS = ("eq52.zero_ss_error", "fig10c.avic.ss_unchanged")
CASES = ("a", "b", "c", "d")
SS_WINDOW = 0.2  # s, the fig10*.ss_error window


def emit(r, backend, variant, tag, runs, scen) -> None:
    """Write the force-error trace of the four cases and measure both claims on it.

    ``runs[case][kind] = (t, f_e, trace)`` as in ``fig10._emit``; every case must share one time axis."""
    t = runs["a"]["aic"][0]
    cols = {"t": t}
    for case in CASES:
        for kind in ("aic", "avic"):
            tc, f, df = runs[case][kind]
            if len(tc) != len(t) or not np.array_equal(tc, t):
                raise ValueError(f"fig10 case {case} {kind}: time axis differs from case a's")
            cols[f"df_{kind}_{case}"] = np.asarray(f, dtype=np.float64) - df["f_d"].to_numpy()
    tr = r.add_trace(f"fig10_sserr_{tag}", pd.DataFrame(cols))
    r.measure("eq52.zero_ss_error", backend, tr, tuple(f"df_aic_{c}" for c in CASES), "steady_state_error",
              combine="max", scenario=scen, controller="aic", variant=variant,
              label="max over a-d of AIC ss error [N]", target=0.0, window=SS_WINDOW)
    r.measure("fig10c.avic.ss_unchanged", backend, tr, ("df_avic_c", "df_avic_a"), "steady_state_error",
              combine="abs_diff", scenario=scen, controller="avic", variant=variant,
              label="|ss AVIC c - ss AVIC a| [N]", target=0.0, window=SS_WINDOW)
