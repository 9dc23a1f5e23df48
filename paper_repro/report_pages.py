"""The pages of a results folder's report: REPORT.md (one screen first), CLAIMS.md and DETAILS.md.

REPORT.md opens with one screen (:data:`FRONT_LINES` lines, checked by paper_repro/tests/test_report_front.py):
the headline per plant under the literal reading and across readings (:mod:`paper_repro.report_headline`) with
one line each for seeds, the main run's non-literal options, recovery windows and tolerances, the paper's key
claims one row each (:data:`KEY_CLAIMS_HOOK`) and what changed since the committed run (``paper_repro.diff``);
then the removal section, the sweep's section and the figures.  The full claim ledger is CLAIMS.md;
calibration, Table 1, the audit, the recovery-window and tolerance lines in full, the scenario choices and the
engine sections are DETAILS.md.  Every link is relative to the folder
and points at a file the folder holds (:func:`trace_link`), so no link of a report resolves to nothing.
"""
from __future__ import annotations

import importlib
import json
from pathlib import Path

from paper_repro import prereg, removal_report
from paper_repro.audit import audit
from paper_repro.diff import table
from paper_repro.report_common import _CAL_ROLES, FIGURE_FILES, NO_COUNTERPART, _flag, distinct_rows, headline_counts
from paper_repro.report_common import _num as n
from paper_repro.report_headline import condense_notes, headline_table
from paper_repro.robot_task import report_lines
from paper_repro.scenarios.common import rnn_table
from paper_repro.verdict import headline_lines, window_lines

__all__ = ["front_page", "claims_page", "details_page", "trace_link", "key_claims_lines", "KEY_CLAIMS_HOOK"]

#: the slot for the key-claims table (helper "heldout"): ``"module:function"``, ``function(rows, out) -> [md lines]``.
#: When the module does not exist yet, :func:`key_claims_lines` lists the abstract's claims from claims.csv.
KEY_CLAIMS_HOOK = "paper_repro.sweep.keyclaims:key_claims_table"
FRONT_LINES = 60
CHANGES_SHOWN = 12


def _num(s, nd=4):
    return n(s, nd)


def trace_link(out, trace: str, text: str) -> str:
    """``[text](path)`` to the trace file as the folder holds it, or to the literal run's copy of a shared trace
    (``traces/SHARED.json``); plain code text when the folder does not hold it (e.g. gitignored traces)."""
    if not trace:
        return ""
    if out is None:
        return f"`{text}`"
    out = Path(out)
    if (out / trace).is_file():
        return f"[{text}]({trace})"
    shared = out / "traces" / "SHARED.json"
    if shared.is_file():
        s = json.loads(shared.read_text())
        name = Path(trace).name
        if name in s.get("names", []) and (out.parent / s.get("same_as", "traces") / name).is_file():
            return f"[{text}](../{s.get('same_as', 'traces')}/{name})"
    return f"`{text}`"


def key_claims_lines(rows, out=None) -> list[str]:
    """The key-claims table: the hook's, or the abstract's claims (primary rows) per plant."""
    mod, _, fn = KEY_CLAIMS_HOOK.partition(":")
    try:
        hook = getattr(importlib.import_module(mod), fn)
    except (ImportError, AttributeError):
        hook = None
    if hook is not None:
        return list(hook(rows, out))
    key = [r for r in rows if r.get("source", "").lower().startswith("abstract") and r["variant"] in ("primary", "")
           and r["role"] not in ("calibrate", "calibrate-derived")]
    key = [r for r in distinct_rows(key)]
    L = ["| claim | plant | paper | measured | verdict |", "|---|---|---|---|---|"]
    for r in key:
        L.append(f"| {r['claim_id']} | {r['backend']} | {_num(r['paper_value'])} {r['unit']} | {_num(r['measured'])} "
                 f"| **{r['verdict']}** |")
    return L if key else []


def front_page(rows, run, changes, out) -> str:
    L = ["# Reproduction report: Wei et al. 2026, Sci Rep 16:4190", "",
         f"`python -m paper_repro run --jobs {run['jobs']}`, wall time **{run['wall_seconds']:.1f} s**. Full claim "
         "ledger: [CLAIMS.md](CLAIMS.md); calibration, audit, choices, engines: [DETAILS.md](DETAILS.md).", ""]
    if run.get("robot"):  # a --robot run: which robot, how to read its verdicts (paper_repro/robot_task.py)
        L += report_lines(run)
    hc = headline_counts(rows)
    L += ["## Headline", "",
          f"Distinct validation results of the main run: **{hc['reproduced']} reproduced**, {hc['deviates']} "
          f"deviate, {hc['not-simulable']} not simulable (a claim identical on every 6-DOF plant counts once).", "",
          *headline_table(rows, out)]
    # issue 19 (helper verdicts): seeds, main run vs literal, windows, tolerance pre-registration; one line each
    front, _ = condense_notes(headline_lines(rows), window_lines(rows), prereg.report_lines())
    L += ["", *front]
    L += ["", "## Key claims of the paper", ""] + (key_claims_lines(rows, out) or ["(none in this run)"])
    L += ["", "## Changes since the committed run", ""]
    cw = run.get("compared_with")
    if cw is None:
        L.append("No baseline was compared (`python -m paper_repro diff results OUT` compares two folders).")
    else:
        L.append(cw["line"] + (" (all of them: [CHANGES.csv](CHANGES.csv))." if changes else "."))
        if changes:
            L += [""] + table(changes, CHANGES_SHOWN)
    L += [""]
    L += removal_report.report_lines(run.get("removal", []))
    L += ["", "## Figures", ""]
    for name, what in FIGURE_FILES:  # a subset run (profiles, --figure) links only the figures it drew
        drawn = out is None or (Path(out) / "figures" / f"{name}.png").is_file()
        L.append(f"- [{name}](figures/{name}.png): {what}" if drawn else f"- {name}: {what} (not in this run)")
    L += ["", "Paper figures without a simulated counterpart:", ""]
    L += [f"- {fig}: {why}" for fig, why in NO_COUNTERPART]
    L += ["", "## Versions", "", ", ".join(f"{k} {v}" for k, v in sorted(run["versions"].items())),
          "", "Job times (s): " + ", ".join(f"{k} {v}" for k, v in sorted(run["job_seconds"].items()))]
    if run["errors"]:
        L += ["", "## ERRORS", "", *[f"- {e}" for e in run["errors"]]]
    return "\n".join(L) + "\n"


def claims_page(rows, run, out) -> str:
    L = ["# Every claim row", "", "Back to [REPORT.md](REPORT.md). Each row names the trace and column(s) it was "
         "computed from; `claims.csv` has the recipe (core.metrics function + arguments) that recomputes it.", "",
         "| claim | plant | variant | paper | measured | tol | verdict | expected | trace:signal |",
         "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        tr = f"{trace_link(out, r['trace'], r['trace'])}:`{r['signal'][:40]}`" if r["trace"] else ""
        L.append(f"| {r['claim_id']} | {r['backend']} | {r['variant']} | {_num(r['paper_value'])} {r['unit']} | "
                 f"{_num(r['measured'])} | {r['tolerance']} | **{r['verdict']}** | {r['expected']} | {tr} |")
    notes = {r["claim_id"]: r["note"] for r in rows if r["note"]}
    if notes:
        L += ["", "## Causes and notes", ""]
        for k, v in notes.items():
            L.append(f"- `{k}`: {v}")
    return "\n".join(L) + "\n"


def details_page(rows, run, cal) -> str:
    L = ["# Details of the run", "", "Back to [REPORT.md](REPORT.md).", ""]
    prim = [r for r in rows if r["variant"] in ("primary", "") and r["role"] not in _CAL_ROLES]
    backs = sorted({r["backend"] for r in prim})
    varis = sorted({r["variant"] for r in rows if r["variant"] not in ("primary", "")})
    if varis:
        L += ["## Variants (gain convention, step vs ramp)", "", "| variant | plant | reproduced | deviates |",
              "|---|---|---|---|"]
        for v in ["primary", *varis]:
            for b in backs:
                rv = [r for r in rows if r["variant"] == v and r["backend"] == b and r["role"] == "validate"]
                if rv and (v != "primary" or b in ("force1d", "reference")):
                    L.append(f"| {v} | {b} | {sum(r['verdict'] == 'reproduced' for r in rv)} | "
                             f"{sum(r['verdict'] == 'deviates' for r in rv)} |")
        L += ["", "Counts over validation claims only. Primary = what the paper literally says (Gamma = P^-1 in (57), "
              "ideal steps in Fig. 10, literal K1/K2 multipliers in (13)).", ""]
    L += ["Plants: `model` = closed forms / double integrator; `force1d` = the 1-DOF normal-direction force "
          "plant (backends/reference/force1d.py); the others are the 6-DOF plants (same controller code).", ""]
    _, notes = condense_notes(headline_lines(rows), window_lines(rows), prereg.report_lines())
    if notes:
        L += ["## Recovery windows and tolerances", "",
              "The recovery-window verdicts (paper_repro/windows.py) and the tolerance pre-registration "
              "(paper_repro/prereg.py) in full; REPORT.md's headline has one line each.", "",
              *[x if x.startswith("- ") else f"- {x}" for x in notes], ""]
    L += ["## Calibration split", "", "Calibrated on (and only on): " + ", ".join(f"`{k}` = {v}" for k, v in
                                                                               cal["subset"].items()) + ".",
          f"Objective: {cal['objective_definition']}; exhaustive grid {cal['grid']}; fixed {cal['fixed']}. "
          f"Recompute: `{cal['command']}`.", "",
          "| convention | b | k | x_e0 | k_e0 | objective | max [N] | settling [s] |",
          "|---|---|---|---|---|---|---|---|"]
    for conv, c in cal["conventions"].items():
        L.append(f"| {conv} | {c['b']} | {c['k']} | {c['x_e0']} | {c.get('k_e0', 3000.0)} | {c['objective']:.4g} | "
                 f"{c['max']:.4g} | {c['settling']:.4g} |")
    for conv, why in cal.get("stale", {}).items():
        L.append(f"| {conv} | **STALE** | | | | recomputed {why['recomputed_objective']:.4g} | "
                 f"{why['recomputed_max']:.4g} | {why['recomputed_settling']:.4g} |")
    if cal.get("stale"):
        L += ["", "**The calibration file is stale**: the stored objective does not match the one recomputed at the "
              "stored point (or the point is off the grid); run `python -m paper_repro calibrate`."]
    cal_ids = sorted({r["claim_id"] for r in rows if r["role"].startswith("calibrate")})
    L += ["", f"Calibration claims (never used to validate): {', '.join(cal_ids)}. Every other simulable claim "
          "validates. Not calibrated (a-priori defaults): NFTSMC m = n = 5, h = kappa = 0.5, phi = 0.01; DOB Y = 20 I; "
          "SMC c = 5; the network (Table 1).", ""]
    L += ["## Table 1 (lost in the paper): the network parameters we use (ours)", "", "| parameter | value |",
          "|---|---|"]
    for k, v in rnn_table(cal).items():
        L.append(f"| {k} | {v} |")
    L += ["", "## Audit of the paper's own numbers", "", "| item | statements | computed | consistent | comment |",
          "|---|---|---|---|---|"]
    for a in audit():
        L.append(f"| {a['item']} | {a['statements']} | {a['computed']} | {_flag(a['consistent'])} | "
                 f"{a['comment']} |")
    L += ["", "## Scenario choices", ""]
    for k, v in sorted(run["choices"].items()):
        L.append(f"- **{k}**: {v}")
    if run.get("n_clipped_fig7"):
        L.append(f"- Fig. 7 clipped singular evaluations: {run['n_clipped_fig7']}")
    return "\n".join(L) + "\n"
