"""REPORT.md's section on the sweep reading a ``run --reading`` folder ran (its ``reading.json``).

Kept apart from :mod:`paper_repro.sweep.best_run` (which runs the pipeline) so that ``paper_repro.report``
can render it without importing the pipeline."""
from __future__ import annotations

import json
from pathlib import Path

__all__ = ["reading_section"]


def reading_section(out) -> str:
    """REPORT.md's section on the reading a ``run --reading`` folder ran ('' for a normal run)."""
    p = Path(out) / "reading.json"
    if not p.is_file():
        return ""
    info = json.loads(p.read_text())
    src = info["source"]
    dev = info["deviations"]
    what = {"best": "the calibrated best reading", "literal": "the literal reading"}.get(src["spec"], "reading")
    head = "This run is **not** the literal reproduction: every" if dev else "Every"
    lines = ["## Sweep reading of this run", "",
             f"{head} scenario ran under {what} `{info['reading_id']}`"
             + (f" of the sweep in `{src['sweep']}`" if src.get("sweep") else "") + ": "
             + (", ".join(f"`{k}={v}`" for k, v in sorted(dev.items())) or "every axis at its literal option") + ".",
             "Its verdicts are judged with the same tolerances; the `reading` column of `claims.csv` repeats the id, "
             "and `reading.json` holds the whole reading."]
    if src.get("axes_filled_literal"):
        lines.append("Axes the sweep did not have (set to their literal option): "
                     + ", ".join(f"`{a}`" for a in src["axes_filled_literal"]) + ".")
    if src.get("sweep_code_version") and src["sweep_code_version"] != info["code_version"]:
        lines.append(f"The sweep ran on code version `{src['sweep_code_version']}`, this run on "
                     f"`{info['code_version']}`: its numbers can differ from the sweep's.")
    if src.get("sweep_exploratory"):
        lines.append("The sweep was exploratory (pre-registration not enforced).")
    na = [r for r in info["applicability"] if not r["applied"]]
    ap = [r for r in info["applicability"] if r["applied"]]
    if ap:
        lines += ["", "Applied: " + "; ".join(f"`{r['axis']}={r['option']}` on {r['job']}" for r in ap) + "."]
    if na:
        lines += ["", "Options of this reading that could **not** apply (those jobs ran with the axis at its literal "
                  "option):", "", "| axis | option | job | why |", "|---|---|---|---|"]
        lines += [f"| {r['axis']} | {r['option']} | {r['job']} | {r['reason']} |" for r in na]
    if "fig10/force1d" in {"/".join(j.split("/")[:2]) for j in info["jobs"]}:
        lines += ["", "On the 1-DOF plant, Fig. 10 ran once under the reading's gain convention and event shape "
                  "(variant `primary`), not as the literal run's four variants."]
    lines.append("")
    return "\n".join(lines) + "\n"
