"""The manifest of a run: what each scenario promises to write, checked before the folder is swapped in.

Each scenario declares its outputs on its registration (``@SUITE.add(..., outputs=Outputs(...))``):

* ``traces``: :class:`Trace` entries, a name template (``{backend}`` and ``{part}`` are the job's; ``*``
  matches anything) and the stride at which the trace is stored (``every``: the rate its claims need;
  the stored trace says it in its parquet metadata, see :mod:`paper_repro.trace_store`);
* ``figures``: ``figures/<name>.png``; ``tables``: files at the folder's root (``removal.csv``);
* ``sections``: REPORT.md sections (a word of a ``## <title>`` heading, case-insensitive) in REPORT.md or
  in a file it links;
* ``claims_per_plant``: every job of the scenario that ran gives at least one claim row on its plant.

:func:`check` compares a results folder with the promises of the jobs it ran (``run.json``'s
``job_seconds`` minus its ``errors``) and returns what is missing as ``(scenario, output)`` pairs; the
pipeline raises :class:`MissingOutput` before the atomic swap, so nothing a run promises can vanish
without the run failing (``paper_repro.pipeline.run_all``).  A trace shared with the literal run
(``traces/SHARED.json`` of a ``--reading`` run) counts as present.
"""
from __future__ import annotations

import csv
import dataclasses
import fnmatch
import json
import re
from pathlib import Path

from core.errors import HfpcError
from paper_repro import scenarios
from paper_repro.scenarios.outputs import NONE, Outputs, Trace

__all__ = ["Trace", "Outputs", "MissingOutput", "check", "stride_of", "broken_links", "NONE"]


class MissingOutput(HfpcError, RuntimeError):
    """A promised output of a scenario is not in the results folder (the message names both)."""


def stride_of(trace_name: str, scenario: str | None = None) -> int:
    """The declared storage stride of a trace (1 if no scenario declares a matching template)."""
    specs = scenarios.registry()
    for name, spec in specs.items():
        if scenario is not None and name != scenario:
            continue
        for t in getattr(spec, "outputs", NONE).traces:
            if fnmatch.fnmatchcase(trace_name, re.sub(r"\{\w+\}", "*", t.name)):
                return t.every
    return 1


def _jobs_ran(folder: Path) -> list[tuple[str, str, str]]:
    with open(folder / "run.json") as f:
        run = json.load(f)
    bad = set(run.get("errors", []))
    return [tuple(j.split("/", 2)) for j in sorted(run.get("job_seconds", {})) if j not in bad]


def _part_skipped(folder: Path) -> set[str]:
    """Scenarios some of whose jobs a ``--robot`` run skipped (run.json ``skipped``: ``scenario/...`` ids)."""
    p = folder / "run.json"
    if not p.is_file():
        return set()
    with open(p) as f:
        return {str(j).split("/", 1)[0] for j, *_ in json.load(f).get("skipped", [])}


def _trace_names(folder: Path) -> set[str]:
    td = folder / "traces"
    names = {p.name.split(".")[0] for p in td.glob("*") if p.suffix in (".parquet", ".csv", ".gz")}
    shared = td / "SHARED.json"
    if shared.is_file():
        with open(shared) as f:
            names |= {n.split(".")[0] for n in json.load(f).get("names", [])}
    return names


def _headings(folder: Path) -> list[str]:
    """``##`` headings of REPORT.md and of every .md file it links in the folder."""
    rep = folder / "REPORT.md"
    if not rep.is_file():
        return []
    files, text = [rep], rep.read_text()
    for link in re.findall(r"\]\(([^)#\s]+\.md)\)", text):
        p = folder / link
        if p.is_file() and p not in files:
            files.append(p)
    return [ln[3:].strip() for p in files for ln in p.read_text().splitlines() if ln.startswith("## ")]


def check(folder, jobs=None) -> list[tuple[str, str]]:
    """``[(scenario, missing output)]`` of the jobs ``folder`` ran (or ``jobs``: ``(scenario, plant, part)``)."""
    folder = Path(folder)
    jobs = _jobs_ran(folder) if jobs is None else [tuple(j[:3]) for j in jobs]
    reg = scenarios.registry()
    have = _trace_names(folder)
    heads = _headings(folder)
    rows = []
    if (folder / "claims.csv").is_file():
        with open(folder / "claims.csv", newline="") as f:
            rows = list(csv.DictReader(f))
    claims_of = {}
    for r in rows:
        claims_of.setdefault(r["backend"], set()).add(r["claim_id"])
    missing = []
    part_skipped = _part_skipped(folder)
    for mod in sorted({j[0] for j in jobs}):
        out = getattr(reg[mod], "outputs", NONE) if mod in reg else NONE
        if mod in part_skipped:  # a --robot run skipped some of its jobs: figures/tables/sections need them all
            out = dataclasses.replace(out, figures=(), tables=(), sections=())
        for f in out.figures:
            if not (folder / "figures" / f"{f}.png").is_file():
                missing.append((mod, f"figures/{f}.png"))
        for t in out.tables:
            if not (folder / t).is_file():
                missing.append((mod, t))
        for s in out.sections:
            if not any(s.lower() in h.lower() for h in heads):
                missing.append((mod, f"REPORT.md section '## {s}'"))
        for _, be, part in (j for j in jobs if j[0] == mod):
            for t in out.traces:
                if t.applies(be) and not t.optional and not fnmatch.filter(have, t.pattern(be, part)):
                    missing.append((mod, f"traces/{t.pattern(be, part)}.parquet (job {mod}/{be}/{part})"))
            if out.claims_per_plant and not (claims_of.get(be, set()) & reg[mod].claims):
                missing.append((mod, f"claim rows on plant {be} (job {mod}/{be}/{part})"))
    return missing


def require(folder, jobs=None) -> None:
    """Raise :class:`MissingOutput` naming every missing promised output and its scenario."""
    miss = check(folder, jobs)
    if miss:
        raise MissingOutput("the run did not write outputs its scenarios promise: "
                            + "; ".join(f"{out} (scenario {mod!r})" for mod, out in miss))


_LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def broken_links(folder) -> list[tuple[str, str]]:
    """``[(md file, link)]`` of every relative link of every .md under ``folder`` that resolves to nothing."""
    folder = Path(folder)
    bad = []
    for md in sorted(folder.rglob("*.md")):
        for link in _LINK.findall(md.read_text()):
            target = link.split("#", 1)[0]
            if not target or re.match(r"^[a-z]+:", target):
                continue
            if not (md.parent / target).exists():
                bad.append((str(md.relative_to(folder)), link))
    return bad
