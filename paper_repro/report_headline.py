"""REPORT.md's headline (issue 19 Done-when 1): per plant, the verdicts under the literal reading and across
the declared readings, and the one-line notes (seeds, main run vs literal, windows, tolerances).

* **Literal** (the main run, ``claims.csv``): distinct validation rows, primary variant, calibration rows and
  the suite's own checks (``source`` starting ``ours``) left out, counted reproduced / fragile / deviates /
  not simulable.  Under a seed ensemble a row is fragile when 10-90 % of its seeds reproduce.
* **Across readings** (the sweep, ``sweep/robust.csv``; :mod:`paper_repro.sweep.verdicts`): the same rows,
  counted by their robust verdict: *reproduced* under at least one declared reading (the literal, the
  calibrated best or another one), *fragile* over seeds under every reading that reproduces it at all,
  *deviates* under every declared reading that can move it (every option of every axis measured to reach its
  job ran: a finding about the paper), *open* (deviates wherever it ran, but an axis that reaches its job has
  options still to run).  A row the sweep does not hold is *not swept*; a plant with no sweep row at all (the
  engine plants: the sweep runs ``sweep/meta.json``'s plants and the model-only figures) says so.
"""
from __future__ import annotations

import re
from pathlib import Path

from paper_repro.report_common import _CAL_ROLES

__all__ = ["headline_table", "ACROSS", "condense_notes", "front_rows"]

#: robust verdict (sweep/robust.csv) -> the headline's across-readings column
ACROSS = {"reproduced-literal": "reproduced", "reproduced-best": "reproduced", "reproduced-somewhere": "reproduced",
          "fragile": "fragile", "deviates-everywhere": "deviates", "open": "open"}
_LITERAL = ("reproduced", "fragile", "deviates", "not-simulable")
_ACROSS_COLS = ("reproduced", "fragile", "deviates", "open")


def front_rows(rows) -> list[dict]:
    """The rows the headline counts: primary variant, validation (no calibration role), not the suite's own."""
    return [r for r in rows if r["variant"] in ("primary", "") and r["role"] not in _CAL_ROLES
            and not r.get("source", "").lower().startswith("ours")]


def _robust(out) -> dict | None:
    """{(claim, plant): robust verdict} of ``out/sweep/robust.csv``, or None without a sweep."""
    if out is None:
        return None
    p = Path(out) / "sweep" / "robust.csv"
    if not p.is_file():
        return None
    import csv

    with open(p, newline="") as f:
        return {(r["claim_id"], r["backend"]): r["robust_verdict"] for r in csv.DictReader(f)}


def _verdict_word(v: str) -> str:
    return "fragile" if v.endswith("fragile") else v


def headline_table(rows, out) -> list[str]:
    """The headline's explanation line and table (one row per plant)."""
    prim = front_rows(rows)
    rob = _robust(out)
    swept = {b for _, b in rob} if rob else set()
    L = ["Per plant, distinct validation rows (primary variant; calibration rows and our own checks not counted). "
         "**Literal**: the main run. **Across readings**: the same rows in the reconstruction sweep "
         "(`sweep/robust.csv`): reproduced under some declared reading; fragile over seeds; deviates under every "
         "declared reading that can move it (a finding about the paper); open (deviates wherever run, options "
         "still to run). " + ("" if rob else "No sweep in this folder (`python -m paper_repro sweep --out` it)."), "",
         "| plant | literal: reproduced | fragile | deviates | not simulable | across readings: reproduced | fragile "
         "| deviates | open | not swept |", "|---|---|---|---|---|---|---|---|---|---|"]
    for b in sorted({r["backend"] for r in prim}):
        rb = [r for r in prim if r["backend"] == b]
        lit = [sum(_verdict_word(r["verdict"]) == v for r in rb) for v in _LITERAL]
        cells = [str(x) for x in lit]
        if rob is None:
            cells += ["-"] * 5
        elif b == "none":  # claims no scenario measures (roughness, repeatability, Table 1)
            cells += ["not simulable", "", "", "", ""]
        elif b not in swept:
            cells += ["not swept (engine plant)", "", "", "", str(len(rb))]
        else:
            sim = [r for r in rb if r["verdict"] != "not-simulable"]
            across = [ACROSS.get(rob.get((r["claim_id"], b), ""), "") for r in sim]
            cells += [str(across.count(v)) for v in _ACROSS_COLS] + [str(across.count(""))]
        L.append(f"| {b} | " + " | ".join(cells) + " |")
    return L


_WIN = re.compile(r"^Window-sensitive: `([^`]+)`@(\S+) .*?(?:\(reproduces only with a recovery of ([^)]+)\))?\.$")
_LAST_PREREG = "Tolerance changes made by the last pre-registration"
PENDING_SHOWN = 5


def condense_notes(lines: list[str], window: list[str], prereg: list[str]) -> tuple[list[str], list[str]]:
    """(front-page lines, DETAILS.md lines) from the generated headline lines (``paper_repro.verdict``):
    the recovery-window lines become one line linking DETAILS.md; the last pre-registration's changes and
    pending changes beyond :data:`PENDING_SHOWN` move to DETAILS.md; every other line stays."""
    win, pre = set(window), set(prereg)
    front, details = [], [*window, *prereg]
    rows = [m.groups() for m in map(_WIN.match, window) if m]
    summary = ""
    if window:
        claims = sorted({c for c, _, _ in rows})
        plants = sorted({p for _, p, _ in rows})
        only = [w for _, _, w in rows if w]
        summary = (f"Recovery windows: {len(rows)} row(s) change verdict with the declared recovery window ("
                   + ", ".join(f"`{c}`" for c in claims) + f" on {', '.join(plants)}"
                   + (f"; {len(only)} reproduce only with a longer recovery ({', '.join(sorted(set(only)))})"
                      if only else "") + "): [DETAILS.md](DETAILS.md#recovery-windows-and-tolerances).")
    pend = [x for x in prereg if x.startswith("- pending:")]
    for x in lines:
        if x in win:
            if summary:  # the one line, where the window lines were
                front.append(summary)
                summary = ""
            continue
        if x in pre and x.startswith(_LAST_PREREG):
            front.append("Tolerance changes of the last pre-registration: "
                         "[DETAILS.md](DETAILS.md#recovery-windows-and-tolerances).")
        elif x in pre and x.startswith("- pending:"):
            if pend.index(x) < PENDING_SHOWN:
                front.append(x)
            elif pend.index(x) == PENDING_SHOWN:
                front.append(f"- and {len(pend) - PENDING_SHOWN} more pending: "
                             "[DETAILS.md](DETAILS.md#recovery-windows-and-tolerances)")
        else:
            front.append(x)
    return front, details
