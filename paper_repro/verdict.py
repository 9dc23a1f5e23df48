"""Verdict of one measured value against its claim's declared tolerance.

Point bands (``rel``, ``abs``) are widened by the numerical-noise floor and an ordinal
difference (``gt:0`` / ``lt:0``) must exceed it (:func:`paper_repro.tolerance.floor`); every
other bound is compared exactly as worded.  The verdict over seeds is
:func:`paper_repro.seeds.ensemble_verdict`.
"""
from __future__ import annotations

import math

from paper_repro import prereg, scenarios, seeds, windows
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


def main_run_options() -> list[tuple[str, str, dict]]:
    """[(scenario, part, {axis: option})] of the declared non-literal options the main run takes
    (``@SUITE.add(main_run_options=...)``; the sweep's literal reading differs there)."""
    out = []
    for name, spec in scenarios.registry().items():
        for part, opts in sorted(spec.main_run_options.items()):
            out.append((name, part, dict(opts)))
    return out


def headline_lines(rows) -> list[str]:
    """Generated headline lines of REPORT.md (issue 19): fragile rows over seeds, the main run's declared
    non-literal options, the tolerance pre-registration."""
    L = []
    nseed = sorted({int(r["n_seeds"]) for r in rows if str(r.get("n_seeds", "")) not in ("", "nan")})
    frag = [r for r in rows if r["verdict"].endswith("fragile")]
    if nseed:
        L.append(f"Seeds: stochastic jobs ran under {max(nseed)} seed(s) of the declared seed set "
                 f"(paper_repro/seeds.py, base {seeds.BASE}); a row reproduces when >= "
                 f"{100 * seeds.REPRODUCED_AT:g} % of its seeds do, deviates when <= {100 * seeds.DEVIATES_AT:g} %, "
                 f"else it is fragile: {len(frag)} fragile row(s)"
                 + (" (" + ", ".join(f"`{r['claim_id']}`@{r['backend']} {float(r['seed_fraction']):.2f}"
                                     for r in frag[:12]) + (", ..." if len(frag) > 12 else "") + ")" if frag else "")
                 + ". Deterministic jobs run once (`seeds` = deterministic in claims.csv).")
    for name, part, opts in main_run_options():
        L.append(f"Main run vs the literal reading: `{name}` part `{part}` runs the declared non-literal option(s) "
                 + ", ".join(f"`{k} = {v}`" for k, v in opts.items())
                 + " (the sweep's literal reading is the ideal step there; its verdicts are that reading's).")
    return L + window_lines(rows) + prereg.report_lines()


def window_lines(rows) -> list[str]:
    """One line per (claim, plant) whose verdict depends on the declared recovery window
    (paper_repro/windows.py: the primary row is the literal 1 s, variant rows ``recovery_<x>s``)."""
    lit = f"recovery_{windows.option(windows.RECOVERY_LITERAL)}"
    by: dict = {}
    for r in rows:
        v = r["variant"]
        if v.startswith("recovery_") or v == "primary":
            by.setdefault((r["claim_id"], r["backend"]), {})[lit if v == "primary" else v] = r["verdict"]
    out = []
    for (cid, be), vs in sorted(by.items()):
        if len(vs) < 2 or len(set(vs.values())) < 2:
            continue
        opts = sorted(vs, key=lambda k: windows.recovery_of(k[len("recovery_"):]))
        ok = [o[len("recovery_"):] for o in opts if vs[o] == "reproduced"]
        out.append(f"Window-sensitive: `{cid}`@{be} " + ", ".join(f"{o[len('recovery_'):]}: {vs[o]}" for o in opts)
                   + (f" (reproduces only with a recovery of {', '.join(ok)})" if vs.get(lit) != "reproduced" and ok
                      else "") + ".")
    if out:
        out.insert(0, "Recovery windows (measured contact onset and logged disturbance edges, plus the recovery the "
                      "words allow; literal 1 s; paper_repro/windows.py): the verdicts below change with the window.")
    return out
