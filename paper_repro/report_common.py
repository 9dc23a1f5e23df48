"""Helpers shared by REPORT.md's renderers (:mod:`paper_repro.report`, :mod:`paper_repro.report_pages`):
number formatting, the verdict headline counts, the figure list.  A module of its own so that neither
renderer imports the other in a cycle; ``paper_repro.report`` re-exports every name."""
from __future__ import annotations

import math

import backends as _b

__all__ = ["_num", "_CAL_ROLES", "_VERDICTS", "FIGURE_FILES", "NO_COUNTERPART", "distinct_rows", "headline_counts",
           "_flag"]


def _num(s, nd=4):
    try:
        v = float(s)
    except (TypeError, ValueError):
        return s or ""
    if math.isinf(v) or math.isnan(v):
        return str(v)
    return f"{v:.{nd}g}"


_CAL_ROLES = ("calibrate", "calibrate-derived")
_VERDICTS = ("reproduced", "deviates", "not-simulable")


FIGURE_FILES = (
    ("fig3", "Fig. 3, switching-function curves"),
    ("fig5", "Fig. 5, activation-function characteristic curve of (61) from the network parameters in use"),
    ("fig5_impedance_sweep", "impedance step responses over k and b (the text's stiffness/damping statement "
     "beside Fig. 5; not the paper's Fig. 5)"),
    ("fig7", "Fig. 7, sliding-surface convergence"),
    ("fig8", "Fig. 8, joint tracking errors of every controller"),
    ("fig9", "Fig. 9, joint torques of every controller"),
    ("fig10", "Fig. 10a-d, force tracking of AIC and AVIC"),
    ("fig15", "Fig. 15, grinding contact force"),
    ("fig16_17", "Figs. 16-17, joint angles and tracking errors during grinding"),
    ("grinding_joint_error", "joint tracking error during grinding: the text cites it as Fig. 18, while the "
     "paper's Fig. 17 caption is 'Position tracking error performance diagram' and Fig. 18's is "
     "'Comparative diagram of wheel spoke grinding experiments'"),
)
NO_COUNTERPART = (
    ("Fig. 1", "hybrid force/position control block diagram (a diagram: nothing to simulate)"),
    ("Fig. 2", "position tracking control flowchart (a diagram)"),
    ("Fig. 4", "spring-damper contact model (a diagram; the model is eq. (38), used by every plant)"),
    ("Fig. 6", "recurrent network structure (a diagram; the network is core.force's RNN)"),
    ("Figs. 11-14", "photographs of the platform, the tool and sensor, the wheel spoke and the teaching "
     "software (nothing to simulate)"),
)


def distinct_rows(rows) -> list[dict]:
    """Primary validation rows, with calibration rows and the suite's own sanity checks (``source``
    starting with ``ours``) left out, and a claim whose 6-DOF rows are
    identical on every plant (same measured value and verdict, as the analytic-contact runs are
    by construction) counted once, as backend ``"all 6-DOF"``."""
    six = set(_b.registered())
    prim = [r for r in rows if r["variant"] in ("primary", "") and r["role"] not in _CAL_ROLES
            and not r.get("source", "").lower().startswith("ours")]  # the suite's own sanity checks
    out, by_claim = [], {}
    for r in prim:
        if r["backend"] in six:
            by_claim.setdefault(r["claim_id"], []).append(r)
        else:
            out.append(r)
    for rs in by_claim.values():
        if len(rs) > 1 and len({(r["measured"], r["verdict"]) for r in rs}) == 1:
            out.append({**rs[0], "backend": "all 6-DOF"})
        else:
            out.extend(rs)
    return out


def headline_counts(rows) -> dict:
    """Verdict counts over :func:`distinct_rows` (no calibration rows; identical plants once)."""
    counts = {v: 0 for v in _VERDICTS}
    for r in distinct_rows(rows):
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    return counts


def _flag(consistent) -> str:
    return "n/a" if consistent is None else ("yes" if consistent else "NO")
