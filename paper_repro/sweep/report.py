"""The sweep's report section (markdown), from the files of ``DIR/sweep/``; the lead wires it into REPORT.md.

Headline: one row per claim family with ReScience-style marks, [Re] reproduced under the
literal reading / under the calibrated best reading / only somewhere else, [¬Re] deviates
under every reading run.  Counts are (claim, plant) rows of validation claims only: never
calibration rows, never not-simulable ones.  The sweep's plants (force1d, reference, and the
model-only figures) hold no row twice by construction, so nothing is double counted.
"""
from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from paper_repro.registry import load_claims
from paper_repro.sweep import tables
from paper_repro.sweep.coverage import NOT_IN_DESIGN

__all__ = ["sweep_section", "headline", "rates"]


def _load(out: Path, folder=None):
    d = Path(folder) if folder is not None else Path(out) / "sweep"
    rob = pd.read_csv(d / "robust.csv", keep_default_na=False)
    sens = pd.read_csv(d / "sensitivity.csv", keep_default_na=False)
    meta = json.loads((d / "meta.json").read_text())
    nr = tables.read(d, "not_run", keep_default_na=False)
    return rob, sens, meta, nr


def _validation(rob: pd.DataFrame) -> pd.DataFrame:
    role = {c.claim_id: c.role for c in load_claims()}
    v = rob[[role.get(c) == "validate" for c in rob.claim_id]]
    return v[~v.robust_verdict.isin(["calibration", "not-simulable"])]


def headline(rob: pd.DataFrame) -> pd.DataFrame:
    v = _validation(rob).assign(family=lambda x: x.claim_id.str.split(".").str[0])
    rows = []
    for fam, g in v.groupby("family", sort=True):
        rv = g.robust_verdict
        rows.append({"family": fam, "rows": len(g), "[Re] literal": int((rv == "reproduced-literal").sum()),
                     "[Re] best": int((g.best_verdict == "reproduced").sum()),
                     "[Re] somewhere": int((rv == "reproduced-somewhere").sum()),
                     "[¬Re] everywhere": int((rv == "deviates-everywhere").sum()),
                     "open": int((rv == "open").sum())})
    return pd.DataFrame(rows)


def rates(rob: pd.DataFrame) -> pd.DataFrame:
    v = _validation(rob)
    rows = []
    for be, g in v.groupby("backend", sort=True):
        n = len(g)
        lit = int((g.literal_verdict == "reproduced").sum())
        best = int((g.best_verdict == "reproduced").sum())
        some = int((g.n_reproduced > 0).sum())
        pct = {k: f"{x}/{n} ({100 * x / n:.0f} %)" for k, x in (("literal", lit), ("best", best), ("somewhere", some))}
        rows.append({"plant": be, "validation rows": n, **pct})
    return pd.DataFrame(rows)


def _md(df: pd.DataFrame) -> str:
    if df.empty:
        return "(none)\n"
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(str(x) for x in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join(lines) + "\n"


def _findings(rob, sens, meta, nr) -> list[str]:
    v = _validation(rob)
    out = []
    ho = meta.get("heldout") or {}
    if ho:
        out.append("Held-out reproduction rate (each claim family judged under the reading chosen on the other "
                   "families' calibration rows): " + "; ".join(f"{k} {x}" for k, x in ho.items()) + ".")
    rt = rates(rob)
    if len(rt):
        out.append("Validation reproduction rate, literal -> calibrated best reading (its calibration rows "
                   "in-sample): " + "; ".join(f"{r.plant} {r.literal} -> {r.best}" for r in rt.itertuples()) + ".")
    dev = v[v.robust_verdict == "deviates-everywhere"]
    if len(dev):
        out.append(f"{len(dev)} claim rows deviate under every declared reading that was run and have no "
                   "declared-not-run option left (findings about the paper), e.g. " + "; ".join(
                       f"`{r.claim_id}` on {r.backend}: {r.cause}" for r in dev.head(3).itertuples()) + ".")
    some = v[v.robust_verdict == "reproduced-somewhere"]
    if len(some):
        out.append(f"{len(some)} claim rows reproduce only under readings the calibration did not choose, e.g. "
                   + "; ".join(f"`{r.claim_id}` on {r.backend} under {r.readings.split(';')[0]}"
                               for r in some.head(3).itertuples()) + ".")
    top = sens.sort_values(["n_changed", "axis"], ascending=[False, True]).head(3)
    if len(top) and top.n_changed.iloc[0] > 0:
        out.append("Most consequential axes (validation verdicts that change when only that axis moves): "
                   + ", ".join(f"`{r.axis}` ({r.n_changed})" for r in top.itertuples()) + ".")
    wr = v[v.robust_verdict == "open"]
    axes = meta.get("declared_not_run_axes", [])
    out.append(f"{len(wr)} claim rows are `open`: they deviate wherever run, but an axis that can reach their job "
               f"still has declared options that did not run there ({len(nr)} entries in not_run.csv; axes not "
               "implemented at all: " + (", ".join(f"`{a}`" for a in axes) or "none") + "); they are not counted "
               "as findings.")
    return out[:6]


def best_run_note(out: Path, meta: dict) -> str:
    """Where the best reading's full run is (``run --reading best``, issue 8 item 10), or how to make it."""
    if not meta.get("best"):
        return "No best reading, so no best-reading run."
    p = out / "best" / "reading.json"
    if p.is_file():
        info = json.loads(p.read_text())
        same = info.get("reading_id") == meta["best"] or info.get("source", {}).get("sweep_reading_id") == meta["best"]
        if same:
            return (f"The best reading's full run on every plant: [`best/REPORT.md`](best/REPORT.md) "
                    f"(in the results folder; its `claims.csv` has the reading id `{info['reading_id']}` in every "
                    "row).")
        return (f"`best/` holds a run under reading `{info.get('reading_id')}`, not this sweep's best reading "
                f"`{meta['best']}`: rerun `python -m paper_repro run --reading best --sweep {out} --out {out}/best`.")
    return (f"The best reading's full run is not in this folder yet: `python -m paper_repro run --reading best "
            f"--sweep {out} --out {out}/best` writes it (every figure on every installed plant).")


def _csv_or_none(p: Path):
    """The table, or None when the file is missing or holds no columns (an empty table of a small sweep)."""
    if not p.is_file():
        return None
    try:
        return pd.read_csv(p, keep_default_na=False)
    except pd.errors.EmptyDataError:
        return None


def heldout_lines(out: Path, meta: dict, folder=None, link_prefix: str = "") -> list[str]:
    """The issue-20 sections: held-out rates, calibration choice and reach, the search, specification curves
    (of ``out/sweep/``, or of ``folder``: the sweep's staged set before its swap).  ``link_prefix``: where the
    sweep folder is, seen from the page the lines go into (``""`` for SWEEP.md, ``"sweep/"`` for REPORT.md)."""
    d = Path(folder) if folder is not None else out / "sweep"
    L = []
    ho, folds = _csv_or_none(d / "holdout.csv"), _csv_or_none(d / "holdout_folds.csv")
    if ho is not None and len(ho):
        L += ["", "### Held-out reproduction rate (cross-validation over claim families)", "",
              "For each plant and claim family F, the reading is chosen on the pre-registered calibration rows of the "
              "*other* families (candidates: the one-at-a-time and factorial readings, never one a search chose) and "
              "F's rows are judged under it. *Best single reading* is selected on the very rows it scores: an upper "
              "bound, not a prediction.", "", _md(ho)]
    if folds is not None and len(folds):
        L += ["Folds (`sweep/holdout_folds.csv`):", "",
              _md(folds[["plant", "family", "n_rows", "n_cal_used", "reading", "reproduced", "rate"]].assign(
                  rate=lambda x: x.rate.map(lambda v: f"{100 * float(v):.0f} %")))]
    ch = _csv_or_none(d / "calibration_chosen.csv")
    if ch is not None and len(ch):
        L += ["### Calibration-chosen reading per plant", "",
              _md(ch[["plant", "n_cal_rows", "reading", "objective", "literal_objective", "differs_from_literal",
                      "why_literal"]])]
    cr = _csv_or_none(d / "calibration_reach.csv")
    if cr is not None and len(cr):
        free = cr[cr.row == "(none)"].axes_moving_it.tolist()
        L += ["### What the calibration rows can move (measured reach)", "",
              _md(cr[cr.row != "(none)"]),
              "Axes no calibration row constrains (no calibration row moves one at a time): "
              + (", ".join(f"`{a}`" for a in free) or "none") + ".", ""]
    srch = meta.get("search") or {}
    if srch:
        db, o = srch.get("design_best") or {}, srch.get("optuna")
        txt = (f"Best one-at-a-time / factorial reading on the calibration objective: `{db.get('reading')}` "
               f"(objective {db.get('objective', float('nan')):.6g}).")
        if o:
            ob = o.get("best") or {}
            txt += (f" Optuna study (sampler {o.get('sampler', 'tpe')}; {o['n_evaluated']} new readings evaluated, "
                    f"{o['n_pruned']} pruned as incompatible or declared-not-run, {o.get('n_warm', 0)} designed "
                    f"readings as warm-start trials, {o['seconds']:.0f} s): best new reading `{ob.get('reading')}` "
                    f"(objective {ob.get('objective', float('nan')):.6g}).")
            sb = o.get("study_best") or {}
            if sb.get("warm_start"):
                txt += (f" The study's best trial overall is a warm-start trial, i.e. the designed reading "
                        f"`{sb.get('reading')}` (objective {sb.get('objective', float('nan')):.6g}).")
        else:
            txt += " No optuna study in this sweep (`--optuna-readings 0`)."
        L += ["### Search that sees interactions", "", txt, ""]
    rv = _csv_or_none(d / "reach_vs_space_toml.csv")
    if rv is not None and len(rv):
        L += ["### Measured axis reach against the hand-written lists of space.toml", "",
              "`sweep/reach.csv` records, per one-at-a-time run, which rows moved beyond round-off; the findings rule "
              "uses it (a deviating row is a finding only when every axis that can reach its job ran every option "
              "there; otherwise `open`).", "",
              _md(rv[["axis", "measured_on", "rows_moved", "n_moved_not_listed", "n_listed_not_moved"]])]
    cdir = d / "curves"
    if cdir.is_dir():
        figs = sorted(cdir.glob("*.png"))
        if figs:
            L += ["### Specification curves", "",
                  "Per claim row: the measured value under every reading that ran (sorted), the paper value and band, "
                  "and below it the options each reading takes. One figure per claim family: "
                  + ", ".join(f"[{p.stem}]({link_prefix}curves/{p.name})" for p in figs) + ".", ""]
    if (d / "keyclaims.md").is_file():  # REPORT.md has the one-row-per-claim table on its first screen
        L += ["", "### Key claims of the paper", "",
              f"Per row and plant: [{link_prefix}keyclaims.md]({link_prefix}keyclaims.md)." if link_prefix else
              (d / "keyclaims.md").read_text().split("\n", 2)[2]]
    return L


def sweep_section(out, folder=None, link_prefix: str = "") -> str:
    """The section of the sweep in ``out/sweep/`` (or in ``folder``: the sweep's staged set before its swap)."""
    rob, sens, meta, nr = _load(Path(out), folder)
    pre = meta["preregistration"]
    mark = " (EXPLORATORY: pre-registration not enforced)" if meta["exploratory"] else ""
    lines = [f"## Reconstruction sweep{mark}", "",
             f"Design `{meta['design']}`: {meta['n_readings']} readings on {', '.join(meta['plants'])} "
             f"(+ model-only figures), {meta['tasks']} distinct runs ({meta['cached']} from the cache), "
             f"{meta['workers']} worker(s), {meta['seconds_total']:.0f} s wall time. Code version "
             f"`{meta['code_version']}`.",
             f"Pre-registered: `{pre['space_toml']['path']}` blob `{pre['space_toml']['blob']}`"
             f"{' (uncommitted changes)' if pre['space_toml']['dirty'] else ''}, "
             f"`{pre['calibration_set']['path']}` blob `{pre['calibration_set']['blob']}`"
             f"{' (uncommitted changes)' if pre['calibration_set']['dirty'] else ''}.",
             f"Best reading (chosen on the calibration claims only): `{meta['best']}` = "
             + (", ".join(f"{k}={v}" for k, v in sorted(meta["best_deviations"].items())) or "the literal reading")
             + f", objective {meta['best_objective']:.4g}." if meta["best"] else "No best reading (calibration "
             "claims not measured).", "",
             "### Headline (validation rows only; calibration rows excluded)", "", _md(headline(rob)),
             "### Validation reproduction rate per plant", "", _md(rates(rob)),
             "### Findings", ""]
    lines += [f"{i}. {f}" for i, f in enumerate(_findings(rob, sens, meta, nr), 1)]

    is_pair = nr.reading_id.astype(str) == ""  # two-way coverage rows (coverage.py), summarised below
    pairs, blocked_pairs = nr[is_pair & (nr.reason == NOT_IN_DESIGN)], nr[is_pair & (nr.reason != NOT_IN_DESIGN)]
    nr = nr[~is_pair]
    if len(nr):
        dn = nr.groupby(["axis", "option", "reason"], sort=True).job.agg(lambda j: ", ".join(sorted(set(j))))
        lines += ["", "### Declared, not run (never dropped: these readings could not run yet)", "",
                  _md(dn.reset_index()[["axis", "option", "job", "reason"]])]
    if len(pairs):
        pj = pairs.groupby("job").size()
        lines += ["", f"Two-way coverage: {len(pairs)} pairs of non-literal options of two axes of one job never ran "
                  "together (listed in `not_run.csv`, reason *not in the design*): "
                  + ", ".join(f"{j} {n}" for j, n in pj.items()) + f"; {len(blocked_pairs)} more pairs cannot run "
                  "(an [[incompatible]] entry or a declared-not-run option, reason in the file). Every other option "
                  "pair ran together in some reading."]
    lines += ["", best_run_note(Path(out), meta)]
    lines += heldout_lines(Path(out), meta, folder, link_prefix)
    lines += ["", "### Sensitivity (validation verdicts changed when only one axis moves)", "",
              _md(sens[["axis", "options_run", "options_not_run", "n_changed"]]),
              "Files: `sweep/readings.csv`, `sweep/claims_by_reading.parquet`, `sweep/robust.csv`, "
              "`sweep/sensitivity.csv`, `sweep/not_run.parquet`, `sweep/reach.parquet`, `sweep/heatmap.png`, "
              "`sweep/meta.json` (the .parquet tables hold the CSV text exactly: "
              "`paper_repro.sweep.tables.read`).", ""]
    return "\n".join(lines)
