"""Verdict of one measured value against its claim's declared tolerance.

Point bands (``rel``, ``abs``) are widened by the numerical-noise floor and an ordinal
difference (``gt:0`` / ``lt:0``) must exceed it (:func:`paper_repro.tolerance.floor`); every
other bound is compared exactly as worded.  The verdict over seeds is
:func:`paper_repro.seeds.ensemble_verdict`.
"""
from __future__ import annotations

import math

from paper_repro.registry import Claim, parse_tolerance
from paper_repro.tolerance import floor

__all__ = ["judge", "tolerance_text"]


def judge(claim: Claim, measured: float) -> str:
    """``reproduced`` / ``deviates`` / ``not-simulable`` (never widens anything)."""
    if not claim.simulable:
        return "not-simulable"
    op, a = parse_tolerance(claim.tolerance)
    p = claim.paper_value
    m = measured
    if m is None or (isinstance(m, float) and math.isnan(m)):
        return "deviates"
    zero = a[0] == 0.0 if a else False  # an ordinal sign: the difference must exceed the noise floor
    ok = {
        "rel": lambda: abs(m - p) <= a[0] * abs(p) + floor(p),
        "abs": lambda: abs(m - p) <= a[0] + floor(p),
        "factor": lambda: m > 0 and p > 0 and 1.0 / a[0] <= m / p <= a[0],
        "lt": lambda: m < (-floor(0.0) if zero else a[0]),
        "le": lambda: m <= a[0],
        "gt": lambda: m > (floor(0.0) if zero else a[0]),
        "ge": lambda: m >= a[0],
        "range": lambda: a[0] <= m <= a[1],
        "none": lambda: False,
    }[op]()
    return "reproduced" if ok else "deviates"


def tolerance_text(claim: Claim) -> str:
    op, a = parse_tolerance(claim.tolerance)
    return {"rel": lambda: f"±{100 * a[0]:g} %", "abs": lambda: f"±{a[0]:g}", "factor": lambda: f"×/÷{a[0]:g}",
            "lt": lambda: f"< {a[0]:g}", "le": lambda: f"≤ {a[0]:g}", "gt": lambda: f"> {a[0]:g}",
            "ge": lambda: f"≥ {a[0]:g}", "range": lambda: f"in [{a[0]:g}, {a[1]:g}]", "none": lambda: "-"}[op]()
