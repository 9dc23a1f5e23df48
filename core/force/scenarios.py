"""Fig. 10 force-tracking scenarios as data, plus the metrics the paper reports.

Common settings (paper, Fig. 10 text): f_d = 15 N, lambda = (0.74, 4.26, 7.79),
Ts = 0.2 ms, k_e = 3500 N/m, x_e = 0.055 m.  Cases:

* ``"a"`` constant environment;
* ``"b"`` k_e 3500 -> 5500 N/m;
* ``"c"`` x_e 0.055 -> 0.065 m;
* ``"d"`` f_d 15 -> 30 N.

Reconstruction choices (docs/RECONSTRUCTION.md (section F)): the paper gives neither the
event time nor the shape of the "sudden" change.  The event is at ``t_event = 1.5 s``
(the paper's case-a transients settle within 0.63 s, so the loop is stationary by
then) and the change is a linear ramp of ``ramp = 0.2 s`` by default: equations.md
section 9 shows ideal steps cannot produce the reported extremes (a k_e step gives
23.6 N instantly, an x_e step loses contact), and 0.2 s is short compared with the
reported 0.3-0.7 s recoveries.  ``ramp=0`` gives ideal steps.  The run lasts 3 s.
The tool starts touching the undeformed surface (x_m = x_e, zero force, at rest).
True environment damping b_e = 0 (not given by the paper).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from core._validate import as_float, check_range
from core.errors import InvalidParameter
from core.force.controllers import make_force_controller
from core.force.params import ContactParams, EstimatorParams

__all__ = ["Fig10Scenario", "fig10_scenario", "fig10_metrics", "PAPER_FIG10", "CASES"]

CASES = ("a", "b", "c", "d")

# Numbers printed in the paper's Fig. 10 text (AIC = adaptive impedance, AVIC = proposed).
PAPER_FIG10: dict[str, dict[str, dict[str, float]]] = {
    "a": {"aic": {"max": 20.76, "overshoot_pct": 38.0, "ss_error": 0.27, "settling": 0.63},
          "avic": {"max": 16.0, "overshoot_pct": 6.6, "ss_error": 0.0002, "settling": 0.37}},
    "b": {"aic": {"max": 17.82, "min": 13.3, "settling": 0.7, "ss_error": 0.28},
          "avic": {"max": 17.5, "min": 14.8, "settling": 0.3, "ss_error": 0.0001}},
    "c": {"aic": {"max": 16.5, "min": 10.1, "settling": 0.7, "ss_error": 0.35},
          "avic": {"max": 15.3, "min": 10.6, "settling": 0.3, "ss_error": 0.0001}},
    "d": {"aic": {"max": 36.0, "min": 28.0, "settling": 0.67, "ss_error": 0.32},
          "avic": {"max": 31.3, "settling": 0.4, "ss_error": 0.0001}},
}


@dataclass(frozen=True)
class Fig10Scenario:
    """One Fig. 10 case: environment, events, f_d schedule, step, horizon."""

    case: str
    contact: ContactParams
    events: tuple
    f_d: Any  # backends.reference.force1d.Ramp
    dt: float = 2e-4
    T: float = 3.0
    t_event: float | None = None
    ramp: float = 0.2
    estimator: EstimatorParams = field(default_factory=EstimatorParams)
    description: str = ""

    def plant(self, servo: Any = None, sensor: Any = None):
        from backends.reference.force1d import ForcePlant1D, SensorModel, ServoModel

        return ForcePlant1D(contact=self.contact, events=self.events,
                            servo=ServoModel() if servo is None else servo,
                            sensor=SensorModel() if sensor is None else sensor)

    def controller(self, kind: str, **kwargs):
        kwargs.setdefault("estimator", self.estimator)
        return make_force_controller(kind, self.dt, **kwargs)

    def run(self, kind: str | None = None, controller: Any = None, servo: Any = None, sensor: Any = None,
            **kwargs) -> pd.DataFrame:
        from backends.reference.force1d import run_force_1d

        ctrl = controller if controller is not None else self.controller(kind, **kwargs)
        return run_force_1d(ctrl, self.plant(servo, sensor), self.f_d, self.T, self.dt)


def fig10_scenario(case: str, ramp: float = 0.2, t_event: float = 1.5, T: float = 3.0,
                   gain_convention: str = "inverse") -> Fig10Scenario:
    """Scenario of Fig. 10 ``case`` in {"a", "b", "c", "d"} (see module docstring)."""
    from backends.reference.force1d import EnvironmentEvent, Ramp

    if case not in CASES:
        raise InvalidParameter("case", case, "one of 'a', 'b', 'c', 'd'")
    ramp = as_float("ramp", ramp)
    check_range("ramp", ramp, lo=0.0, lo_open=False)
    t_event = as_float("t_event", t_event)
    T = as_float("T", T)
    check_range("T", T, lo=0.0)
    if case != "a":
        check_range("t_event", t_event, lo=0.0, hi=T)
    contact = ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055)
    est = EstimatorParams(lambdas=(0.74, 4.26, 7.79), gain_convention=gain_convention)
    events: tuple = ()
    f_d = Ramp(15.0)
    desc = {"a": "constant environment k_e = 3500 N/m, x_e = 0.055 m",
            "b": "k_e 3500 -> 5500 N/m", "c": "x_e 0.055 -> 0.065 m", "d": "f_d 15 -> 30 N"}[case]
    if case == "b":
        events = (EnvironmentEvent(t_event, ramp, k_e=5500.0),)
    elif case == "c":
        events = (EnvironmentEvent(t_event, ramp, x_e=0.065),)
    elif case == "d":
        f_d = Ramp(15.0, ((t_event, ramp, 30.0),))
    return Fig10Scenario(case=case, contact=contact, events=events, f_d=f_d, dt=2e-4, T=T,
                         t_event=None if case == "a" else t_event, ramp=ramp, estimator=est,
                         description=desc + f" (event at {t_event} s, ramp {ramp} s)" if case != "a" else desc)


def _settling(t: np.ndarray, f: np.ndarray, target: float, band: float, t_from: float) -> float:
    out = np.abs(f - target) > band
    if not out.any():
        return 0.0
    last = int(np.nonzero(out)[0][-1])
    if last == len(t) - 1:
        return math.inf
    return float(t[last + 1] - t_from)


def fig10_metrics(df: pd.DataFrame, scen: Fig10Scenario, band: float = 0.02, ss_window: float = 0.2) -> dict:
    """Metrics of the true contact force as the paper reports them.

    Case a: window [0, T]: max, overshoot % = (max - f_d)/f_d, steady-state error
    (mean |f_e - f_d| over the last ``ss_window`` s), settling time (last exit from the
    +-2 % band, from t = 0).  Cases b-d: window [t_event, T], same quantities relative
    to the final f_d, min force (case d: after the f_d ramp ends), settling time measured from t_event, and the
    pre-event steady-state error.
    """
    t = df["t"].to_numpy()
    f = df["f_e"].to_numpy()
    fd = df["f_d"].to_numpy()
    target = float(fd[-1])
    t0 = 0.0 if scen.t_event is None else float(scen.t_event)
    w = t >= t0
    tail = t >= t[-1] - ss_window + 0.5 * scen.dt
    # case d: the minimum after the f_d ramp has finished (before, f_d itself is lower)
    wmin = w & (t >= t0 + (scen.ramp if scen.case == "d" else 0.0))
    m = {"max": float(f[w].max()), "min": float(f[wmin].min()) if scen.case != "a" else math.nan,
         "overshoot_pct": 100.0 * (float(f[w].max()) - target) / target,
         "ss_error": float(np.mean(np.abs(f[tail] - fd[tail]))),
         "settling": _settling(t[w], f[w], target, band * target, t0)}
    if scen.t_event is not None:
        pre = (t < t0) & (t >= t0 - ss_window)
        m["ss_error_pre"] = float(np.mean(np.abs(f[pre] - fd[pre])))
    return m
