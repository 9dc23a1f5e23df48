"""Named measurement windows from the paper's words and the trace (issue 19 item 5).

The grinding claims stated "outside" the transients (tracking error, force error, smoothness, the
PID improvement, the curved face) are measured over the run minus these named windows:

* ``approach`` -- from the start to ``recovery`` after the **measured contact onset** (the first
  sample where the measured normal force exceeds :data:`ONSET_FORCE`); words: the tool approaches the
  spoke and then "maintains a nearly constant normal grinding force";
* ``disturbance`` -- each injected disturbance, from its start to ``recovery`` after its removal,
  its edges read from the **logged disturbance** (the trace's ``dist`` column: the magnitude of the
  wrench/torque the runner applied, ``core.runner``'s own schedule); words: "the system momentarily
  deviates along the normal direction, yet quickly returns to the desired trajectory" and
  "rapidly converged back to the desired path after disturbance removal".

The words fix no recovery length.  :data:`RECOVERY_OPTIONS` are the lengths they allow ("rapidly",
"quickly" -- well under the 2 s of the first disturbance); they are the options of the declared axis
``recovery_window`` of ``paper_repro/space.toml`` (literal 1 s, the rule the suite declared in
issue 15), and the main run measures every option as a variant row (``recovery_<x>s``), so a claim
that passes only under a generous window is visible (REPORT.md headline), and ``sweep`` writes the
verdict under every option of the axis beside each row it can reach (``robust.csv`` column
``window_verdicts``).

The path-recovery claims (``fig15.avic.recovery_1/2``: "rapidly converged back to the desired path
after disturbance removal") measure a recovery *time* from each disturbance's removal (its logged
falling edge) to the next event (the next logged onset, or the end of the run): :func:`recoveries`.
No recovery allowance enters that time -- it is what they measure; their bound ("rapidly") is the
pre-registered tolerance of claims.csv, so the axis cannot move them (their ``window_verdicts`` show it).
"""
from __future__ import annotations

import numpy as np

from core.errors import InvalidParameter

__all__ = ["ONSET_FORCE", "RECOVERY_OPTIONS", "RECOVERY_LITERAL", "AXIS", "WORDS", "contact_onset", "edges",
           "exclude", "recoveries", "recovery_of", "option"]

ONSET_FORCE = 0.5  # N: ten times the sensor's 0.05 N resolution (above its noise, far below f_d = 25 N)
RECOVERY_OPTIONS = (0.5, 1.0, 2.0)
RECOVERY_LITERAL = 1.0
AXIS = "recovery_window"  # the declared axis of space.toml whose options are RECOVERY_OPTIONS
WORDS = {"approach": "the tool approaches the spoke, then 'maintains a nearly constant normal grinding force'",
         "disturbance": "'momentarily deviates along the normal direction, yet quickly returns to the desired "
                        "trajectory'; 'rapidly converged back to the desired path after disturbance removal'"}


def option(recovery: float) -> str:
    """The space.toml option name of a recovery length (``1.0`` -> ``"1s"``)."""
    return f"{recovery:g}s"


def recovery_of(name: str) -> float:
    """The recovery length of a ``recovery_window`` option (``"0.5s"`` -> 0.5)."""
    for r in RECOVERY_OPTIONS:
        if option(r) == name:
            return r
    raise InvalidParameter("recovery_window", name, "one of " + ", ".join(option(r) for r in RECOVERY_OPTIONS))


def contact_onset(t, f_n, threshold: float = ONSET_FORCE) -> float:
    """First time the measured normal force exceeds ``threshold``."""
    t, f = np.asarray(t, dtype=np.float64), np.asarray(f_n, dtype=np.float64)
    idx = np.flatnonzero(f > threshold)
    if idx.size == 0:
        raise ValueError(f"no contact: the measured normal force never exceeds {threshold} N")
    return float(t[idx[0]])


def edges(t, d) -> list[tuple[float, float]]:
    """[(start, end)] of the intervals where the logged disturbance ``d`` is non-zero (end: the first
    sample after it, i.e. the removal)."""
    t = np.asarray(t, dtype=np.float64)
    on = np.asarray(d, dtype=np.float64) != 0.0
    out, k, n = [], 0, on.size
    while k < n:
        if on[k]:
            j = k
            while j < n and on[j]:
                j += 1
            out.append((float(t[k]), float(t[j]) if j < n else float(t[-1])))
            k = j
        else:
            k += 1
    return out


def recoveries(t, d) -> list[tuple[float, float]]:
    """[(removal, until)] per logged disturbance: its falling edge, and the last sample before the next
    disturbance's onset (the last sample of the run after the last one)."""
    t = np.asarray(t, dtype=np.float64)
    ed = edges(t, d)
    out = []
    for k, (_, b) in enumerate(ed):
        if k + 1 < len(ed):
            nxt = int(np.searchsorted(t, ed[k + 1][0], side="left"))
            out.append((b, float(t[max(nxt - 1, 0)])))
        else:
            out.append((b, float(t[-1])))
    return out


def exclude(t, f_n, d, recovery: float) -> list[list[float]]:
    """The excluded windows [[a, b)] -- approach then each disturbance -- from the trace."""
    out = [[0.0, contact_onset(t, f_n) + recovery]]
    out += [[a, b + recovery] for a, b in edges(t, d)]
    return out
