"""Write claims.csv, cross_sim.csv/.md, run.json and REPORT.md (each atomically)."""
from __future__ import annotations

import csv
import io
import json
import math
import platform
from pathlib import Path

import numpy as np

import backends as _b
from backends.accuracy import report_section
from core._io import write_text
from paper_repro import calibration, removal_report, trace_store
from paper_repro._cli_checks import _module
from paper_repro.diff import Change, diff_rows, summary_line, to_csv
from paper_repro.measure import trace_file
from paper_repro.registry import load_claims
from paper_repro.report_common import (  # noqa: F401 - re-exported
    _CAL_ROLES,
    _VERDICTS,
    FIGURE_FILES,
    NO_COUNTERPART,
    _flag,
    _num,
    distinct_rows,
    headline_counts,
)
from paper_repro.report_pages import claims_page, details_page, front_page
from paper_repro.sweep.reading_section import reading_section  # run --reading: say which reading, under the title
from paper_repro.sweep.report import sweep_section
from paper_repro.verdict import judge

__all__ = ["write_all", "rewrite", "CLAIM_COLUMNS", "headline_counts", "distinct_rows"]

CLAIM_COLUMNS = ("claim_id", "source", "quantity", "backend", "paper_value", "measured", "unit", "tolerance",
                 "verdict", "trace", "signal", "variant", "expected", "kind", "role", "recipe", "note",
                 "n_seeds", "seed_fraction", "median", "p05", "p95", "first_seed_verdict", "seeds")  # issue 19: seeds


def _write(path: Path, text: str) -> None:  # atomic: `report`/`profiles` rewrite REPORT.md in a published folder
    write_text(path, text, newline="")


def _csv(rows, cols) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(cols), extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


CROSS_COLUMNS = ("scenario", "controller", "metric", "variant", "profile", "dt", "reference",
                 "max_abs_delta_vs_reference", "min", "max", "spread", "rel_spread", "verdicts", "engine_sensitive")


def _trace_dt(out, trace, cache) -> str:
    """The step of a trace's ``t`` column (every 6-DOF scenario logs every plant step), as text."""
    if out is None or trace in cache:
        return cache.get(trace, "")
    import pandas as pd

    p = Path(out) / "traces" / trace_file(trace)
    dt = ""
    try:
        t = (trace_store.stored(p, ["t"]) if p.suffix == ".parquet" else pd.read_csv(p, usecols=["t"]))["t"]
        if len(t) > 1:
            dt = f"{float(np.median(np.diff(t.to_numpy()))):.6g}"
    except (OSError, ValueError, KeyError):
        dt = ""
    cache[trace] = dt
    return dt


def cross_sim(results, out=None, claims=None) -> list[dict]:
    """One row per scenario x controller x metric x variant x engine profile over the 6-DOF plants.

    ``profile`` is the engine profile (``ENGINE@PROFILE`` plants; bare names are ``normalised``) and
    ``dt`` the trace's step.  ``min``/``max`` is the band across the engines.  Under ``normalised``
    with a reference-plant value, the engines' values are one column, ``max_abs_delta_vs_reference``
    (the per-engine columns stay empty: they equal the reference by construction up to that number);
    otherwise (native contact variant, native/defaults profiles) every engine has its column.
    ``engine_sensitive`` is True when a claim's verdict differs between the engines of the row."""
    six = set(_b.registered())
    by_id = {c.claim_id: c for c in (load_claims() if claims is None else claims)}
    groups: dict = {}
    dts: dict = {}
    cache: dict = {}
    for res in results:
        for r in res["rows"]:
            m = r["m"]
            eng, _, prof = m.backend.partition("@")
            if eng not in six:
                continue
            key = (m.scenario, m.controller, m.claim_id or m.label, m.variant, prof or "normalised")
            groups.setdefault(key, {})[eng] = r["value"]
            d = _trace_dt(out, m.trace, cache)
            if d:
                dts.setdefault(key, set()).add(d)
    out_rows = []
    for key, vals in sorted(groups.items(), key=lambda kv: tuple(str(x) for x in kv[0])):
        sc, ctl, metric, var, prof = key
        fin = [v for v in vals.values() if math.isfinite(v)]
        row = {"scenario": sc, "controller": ctl, "metric": metric, "variant": var, "profile": prof,
               "dt": ";".join(sorted(dts.get(key, ())))}
        ref = vals.get("reference")
        collapsed = prof == "normalised" and ref is not None
        if collapsed:
            row["reference"] = repr(ref)
            d = [abs(v - ref) for b, v in vals.items() if b != "reference"]
            row["max_abs_delta_vs_reference"] = repr(max(d)) if d else ""
        else:
            for b, v in vals.items():
                row[b] = repr(v)
        if len(fin) == len(vals) and fin:
            lo, hi = min(fin), max(fin)
            row["min"], row["max"], row["spread"] = repr(lo), repr(hi), repr(hi - lo)
            mean = float(np.mean(np.abs(fin)))
            row["rel_spread"] = repr((hi - lo) / mean) if mean > 0 else "0.0"
        else:
            row["spread"] = row["rel_spread"] = "inf/nan"
        c = by_id.get(metric)
        if c is not None:
            verdicts = {b: judge(c, v) for b, v in vals.items()}
            row["verdicts"] = ";".join(f"{b}={verdicts[b]}" for b in vals)
            row["engine_sensitive"] = len(set(verdicts.values())) > 1
        out_rows.append(row)
    return out_rows


def _versions() -> dict:
    v = {"python": platform.python_version()}
    for name in _b.available():
        v.update(_b.versions(name))
    import numba
    import numpy
    import torch

    v.update({"numpy": numpy.__version__, "numba": numba.__version__, "torch": torch.__version__})
    return v


def changes_since(rows, baseline, ran=None) -> list:
    """``paper_repro.diff`` changes from ``baseline`` (claims rows of the committed run) to ``rows``, over the
    (scenario module, plant) pairs this run ran (``ran``; None: every row)."""
    if baseline is None:
        return []
    mod = {c.claim_id: _module(c.scenario) for c in load_claims()}
    mods = None if ran is None else {m for m, _ in ran}
    keep = (lambda r: True) if ran is None else (lambda r: (mod.get(r["claim_id"]), r["backend"]) in ran
                                                 or (r["backend"] == "none" and mod.get(r["claim_id"]) in mods))
    return diff_rows([r for r in baseline if keep(r)], [r for r in rows if keep(r)])


def write_all(out: Path, rows, results, cal, wall, jobs, baseline=None, baseline_name="") -> dict:
    out = Path(out)
    _write(out / "claims.csv", _csv(rows, CLAIM_COLUMNS))
    cs = cross_sim(results, out)
    engines = [b for b in _b.registered() if b != "reference" and any(b in r for r in cs)]
    cols = [*CROSS_COLUMNS[:7], *engines, *CROSS_COLUMNS[7:]]
    _write(out / "cross_sim.csv", _csv(cs, cols))
    mdcols = [c for c in cols if c != "verdicts"]
    md = ["# Cross-simulator table", "", "Each scenario x controller x metric x engine profile on the 6-DOF plants. "
          "Under the normalised profile every engine reproduces the reference plant up to "
          "`max_abs_delta_vs_reference` (one column instead of four equal ones); the native-contact variant and the "
          "native/defaults profiles (`python -m paper_repro profiles`) list each engine. min/max/spread: across the "
          "engines of the row; rel_spread = spread / mean |value|; engine_sensitive: the claim's verdict differs "
          "between them; dt: the trace's step (s).", "",
          "| " + " | ".join(mdcols) + " |", "|" + "---|" * len(mdcols)]
    for r in cs:
        md.append("| " + " | ".join(_num(r.get(c, "")) if c not in mdcols[:5] else str(r.get(c, ""))
                                    for c in mdcols) + " |")
    _write(out / "cross_sim.md", "\n".join(md) + "\n")
    choices, errors, secs, unmeasured = {}, [], {}, {}
    for res in results:
        choices.update(res["info"].get("choices", {}))
        if res["info"].get("not_measured"):  # claims a job says it could not measure, with the reason
            unmeasured["/".join(res["job"])] = dict(res["info"]["not_measured"])
        if res["error"]:
            errors.append(("/".join(res["job"]), res["error"]))
        secs["/".join(res["job"])] = round(res["seconds"], 2)
    run = {"wall_seconds": wall, "jobs": jobs, "job_seconds": secs, "choices": choices,
           "errors": [e[0] for e in errors], "versions": _versions(),
           "n_clipped_fig7": next((r["info"]["n_clipped"] for r in results if "n_clipped" in r["info"]), None),
           "removal": removal_report.summary(out)}
    if unmeasured:
        run["not_measured"] = unmeasured
    ran = {tuple(j.split("/")[:2]) for j in secs if not j.startswith("claims/")}
    changes = changes_since(rows, baseline, ran)
    if baseline is not None:
        run["compared_with"] = {"baseline": baseline_name, "line": summary_line(changes, baseline_name, out),
                                "n_changes": len(changes)}
        _write(out / "CHANGES.csv", to_csv(changes))
    _write(out / "run.json", json.dumps(run, indent=2, sort_keys=True) + "\n")
    _write_report(out, rows, run, cal, changes)
    counts = headline_counts(rows)
    summary_changes = changes
    unexpected = [r for r in rows if r["expected"] == "reproduced" and r["verdict"] != "reproduced"]
    return {"counts": counts, "errors": errors, "unexpected": unexpected, "changes": summary_changes,
            "compared_with": run.get("compared_with")}


def rewrite(out: Path) -> None:
    out = Path(out)
    with open(out / "claims.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    with open(out / "run.json") as f:
        run = json.load(f)
    changes = []
    if (out / "CHANGES.csv").is_file():
        with open(out / "CHANGES.csv", newline="") as f:
            changes = [Change(**r) for r in csv.DictReader(f)]
    _write_report(out, rows, run, calibration.load(), changes)


def _write_report(out: Path, rows, run, cal, changes) -> None:
    """REPORT.md (one screen of headline, key claims and changes, then the shorter sections), CLAIMS.md (the
    full claim ledger) and DETAILS.md (calibration, Table 1, audit, scenario choices)."""
    _write(out / "REPORT.md", _with_sweep(front_page(rows, run, changes, out), out))
    _write(out / "CLAIMS.md", claims_page(rows, run, out))
    _write(out / "DETAILS.md", _with_engine(details_page(rows, run, cal), out))


def _engine_sections(out: Path) -> str:
    """The engine-profile table (``profiles.csv``) and speed-accuracy study (``accuracy.csv``) sections, when
    ``out`` holds them (``python -m paper_repro profiles --out OUT``, ``python -m backends.accuracy --out OUT``)."""
    out = Path(out)
    L = []
    if (out / "profiles.md").is_file():
        L.append("\n" + (out / "profiles.md").read_text())
    if (out / "accuracy.csv").is_file():
        L.append("\n" + report_section(out / "accuracy.csv"))
    return "".join(L)


def _with_sweep(text: str, out: Path) -> str:
    """REPORT.md with the sweep's headline section placed right after the run's headline (and the engine
    sections before the per-claim table)."""
    note = reading_section(out)
    text = text.replace("\n", "\n\n" + note, 1) if note else text
    sec = _sweep_section(out)
    key = "\n## Material removal"
    if not sec:
        return text
    if key in text:
        i = text.index(key)
        return text[:i] + sec + text[i:]
    return text + sec


def _with_engine(text: str, out: Path) -> str:
    """DETAILS.md with the engine-profile and speed-accuracy sections appended (when ``out`` holds them)."""
    return text + _engine_sections(out)


def _sweep_section(out: Path) -> str:
    """The reconstruction sweep's section (issue 8) when ``out/sweep/`` holds a sweep, else ''.

    ``python -m paper_repro run`` replaces its folder whole, so the committed results are made by
    ``run``, then ``sweep --out results``, then ``report`` (which appends this section)."""
    if not (Path(out) / "sweep" / "robust.csv").is_file():
        return ""
    return "\n" + sweep_section(out, link_prefix="sweep/")  # REPORT.md sits beside sweep/


def render(rows, run, cal) -> str:
    """The report's text without a results folder: front page then details (``paper_repro.report_pages``)."""
    return front_page(rows, run, [], None) + "\n" + details_page(rows, run, cal)
