"""The paper's key claims in one table (issue 20 item 4), for the top of REPORT.md.

:data:`KEY_CLAIMS` declares the comparisons a reader cites, each as the claim rows of claims.csv
that check it.  Per (claim, plant) row the table gives:

* the literal verdict (the sweep's literal reading; a claim no sweep job measures takes the main
  run's verdict from ``claims.csv`` of the results folder, primary variant, and says so);
* the held-out verdict: the row's verdict under the reading its family's fold chose without it
  (``holdout_folds.csv``);
* the fraction of readings under which it holds: distinct computations of its job (readings that
  differ only in axes the job ignores are one); with a ``fraction`` column (seed ensembles) the mean
  seed fraction over those computations, and the seeds are named;
* the axes it hinges on: the axes whose one-at-a-time runs flip its verdict (``reach.csv``).
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import pandas as pd

from paper_repro.registry import load_claims
from paper_repro.sweep import tables
from paper_repro.sweep.calset import family
from paper_repro.sweep.space import Reading, load_space
from paper_repro.verdict import judge

__all__ = ["KEY_CLAIMS", "table", "markdown", "write", "key_claims_table", "compact", "SHOWN"]

KEY_CLAIMS = (
    ("AVIC: smaller overshoot than AIC", ("fig10.avic.smaller_overshoot", "fig10a.reduction.overshoot")),
    ("AVIC: faster settling / recovery than AIC", ("fig10.avic.faster_recovery", "fig10a.reduction.settling")),
    ("NFTSMC converges faster than SMC (40 %, 38.7 %)", ("fig8.nftsmc_vs_smc.faster_pct",
                                                          "abstract.convergence_vs_smc", "conclusion.smc_improvement")),
    ("NFTSMC improves on PID (42 %)", ("abstract.pid_improvement", "experiment.pid_improvement")),
    ("grinding force error < 1 N", ("abstract.force_error", "conclusion.ss_force_error")),
    ("tracking error < 0.4 deg", ("abstract.tracking_error", "conclusion.tracking_error")),
    ("theory guarantees", ("theory.reaching_time_35", "theory.sliding_time_37", "theory.observer_finite_time",
                           "theory.global_asymptotic", "theory.estimator_asymptotic")),
)


#: the columns of the per-row table (keyclaims.md) and the numbers :func:`compact` sums over a claim's rows
SHOWN = ("claim", "row", "plant", "literal", "held-out", "holds under", "hinges on")
NUMERIC = ("n_hold", "n_runs", "hinge")


def _read(d: Path, name: str) -> pd.DataFrame | None:
    return tables.read(d, name, keep_default_na=False, dtype={"measured": str}) if tables.exists(d, name) else None


def _main_run(results: Path | None) -> dict:
    """(claim, plant) -> verdict of the main run's primary rows."""
    if results is None or not (results / "claims.csv").is_file():
        return {}
    with open(results / "claims.csv", newline="") as f:
        return {(r["claim_id"], r["backend"]): r["verdict"] for r in csv.DictReader(f) if r["variant"] == "primary"}


def _holds(v) -> str:
    return {1.0: "reproduced", 0.0: "deviates"}.get(v, f"fragile ({v:.0%})") if isinstance(v, float) else v


def _projector(d: Path):
    """(reading id, job) -> id of the reading's projection on the job (one computation)."""
    space = load_space()
    rd = pd.read_csv(d / "readings.csv", keep_default_na=False, dtype=str) if (d / "readings.csv").is_file() else None
    rmap = {}
    if rd is not None:
        for row in rd.to_dict("records"):
            rmap[row["reading_id"]] = Reading.of({a: row.get(a) or space.axis(a).literal for a in space.names})
    memo = {}

    def proj(rid, job):
        if (rid, job) not in memo:
            r = rmap.get(rid)
            memo[(rid, job)] = rid if r is None else space.projection(r, job).rid
        return memo[(rid, job)]

    return proj


def table(sweep_dir, results_dir=None) -> pd.DataFrame:
    d = Path(sweep_dir)
    cbr, folds, reach = _read(d, "claims_by_reading"), _read(d, "holdout_folds"), _read(d, "reach")
    meta_lit = None
    if (d / "meta.json").is_file():
        import json

        meta_lit = json.loads((d / "meta.json").read_text()).get("literal")
    byid = {c.claim_id: c for c in load_claims()}
    proj = _projector(d)
    main = _main_run(Path(results_dir) if results_dir else None)

    out = []
    for label, ids in KEY_CLAIMS:
        for cid in ids:
            c = byid.get(cid)
            if c is None:
                continue
            g = cbr[cbr.claim_id == cid] if cbr is not None else pd.DataFrame()
            plants = sorted(set(g.backend)) if len(g) else sorted({b for (k, b) in main if k == cid})
            if not plants:
                out.append({"claim": label, "row": cid, "plant": "-", "literal": "not measured", "held-out": "-",
                            "holds under": "-", "hinges on": "-", "n_hold": 0.0, "n_runs": 0, "hinge": ""})
                continue
            for be in plants:
                h = g[g.backend == be] if len(g) else g
                if len(h) == 0:  # no sweep job measures it: the main run only
                    out.append({"claim": label, "row": cid, "plant": be,
                                "literal": f"{main[(cid, be)]} (main run; no axis reaches it)",
                                "held-out": main[(cid, be)] + " (no reading to choose)", "holds under": "1 reading",
                                "hinges on": "none", "n_hold": float(main[(cid, be)] == "reproduced"), "n_runs": 1,
                                "hinge": ""})
                    continue
                fcol = next((c for c in ("seed_fraction", "fraction") if c in h.columns), None)  # seed ensembles
                frac = fcol is not None and (pd.to_numeric(h.get("n_seeds", 1), errors="coerce").fillna(1) > 1).any()
                sc = (pd.to_numeric(h[fcol], errors="coerce").fillna(0.0) if frac
                      else (h.verdict == "reproduced"))
                h = h.assign(s=sc.astype(float))
                runs = h.assign(p=[proj(rid, j) for rid, j in zip(h.reading_id, h.job)]).drop_duplicates("p")
                lit = h[h.reading_id == meta_lit].s if meta_lit else pd.Series(dtype=float)
                ho = "-"
                if folds is not None:
                    f = folds[(folds.plant == be) & (folds.family == family(c))]
                    if len(f):
                        rr = h[h.reading_id == f.reading_id.iloc[0]].s
                        ho = _holds(float(rr.iloc[0])) + f" under `{f.reading.iloc[0]}`" if len(rr) else "-"
                hinge = []
                if reach is not None:
                    rr = reach[(reach.claim_id == cid) & (reach.backend == be)]
                    for r in rr.itertuples():
                        m0 = float(r.literal_measured) if r.literal_measured != "" else math.nan
                        m1 = float(r.measured) if r.measured != "" else math.nan
                        if judge(c, m0) != judge(c, m1):
                            hinge.append(f"{r.axis}={r.option}")
                out.append({"claim": label, "row": cid, "plant": be,
                            "literal": _holds(float(lit.iloc[0])) if len(lit) else "not run",
                            "held-out": ho,
                            "holds under": f"{runs.s.sum():g}/{len(runs)} readings" + (" (seed-weighted)" if frac
                                                                                       else ""),
                            "hinges on": ", ".join(hinge) or "none one at a time",
                            "n_hold": float(runs.s.sum()), "n_runs": len(runs), "hinge": ";".join(hinge)})
    return pd.DataFrame(out, columns=[*SHOWN, *NUMERIC])


def markdown(sweep_dir, results_dir=None) -> str:
    t = table(sweep_dir, results_dir)[list(SHOWN)]
    lines = ["## Key claims of the paper", "",
             "Literal: the sweep's literal reading (= the main run). Held-out: the reading chosen on the calibration "
             "rows of every *other* claim family (sweep/holdout_folds.csv). Holds under: distinct computations of the "
             "row's job under which it is reproduced. Hinges on: options that flip its verdict one at a time.", "",
             "| " + " | ".join(t.columns) + " |", "|" + "---|" * len(t.columns)]
    lines += ["| " + " | ".join(str(x).replace("|", "/") for x in row) + " |" for row in t.itertuples(index=False)]
    return "\n".join(lines) + "\n"


def write(sweep_dir, path, results_dir=None) -> str:
    text = markdown(sweep_dir, results_dir)
    Path(path).write_text(text)
    return text


def _word(v: str) -> str:
    """The verdict word of a cell (``deviates under `x` `` -> ``deviates``, ``fragile (40%)`` -> ``fragile``)."""
    w = str(v).split(" ", 1)[0]
    return w if w in ("reproduced", "deviates", "fragile", "not-simulable") else "n/a"


def _tally(cells) -> str:
    """``deviates (4 rows)``, or ``2 reproduced, 3 deviates (of 5)`` when the rows differ."""
    words = [_word(v) for v in cells]
    order = ("reproduced", "fragile", "deviates", "not-simulable", "n/a")
    n = {w: words.count(w) for w in order if words.count(w)}
    if len(n) == 1:
        (w, k), = n.items()
        return f"{w} ({k} row{'s' if k > 1 else ''})" if w != "n/a" else "n/a"
    return ", ".join(f"{k} {w}" for w, k in n.items()) + f" (of {len(words)})"


def compact(t: pd.DataFrame) -> pd.DataFrame:
    """One row per key claim (:data:`KEY_CLAIMS`) from :func:`table`'s per-(row, plant) rows: the literal and
    held-out verdicts tallied over its rows and plants, the fraction of (row, reading) computations under which
    it holds (seed-weighted with a seed ensemble), and the axes that flip one of its rows one at a time."""
    out = []
    for label, _ in KEY_CLAIMS:
        g = t[t.claim == label]
        if not len(g):
            continue
        hold, runs = float(g.n_hold.sum()), int(g.n_runs.sum())
        axes: dict = {}
        for h in g.hinge:
            for x in filter(None, str(h).split(";")):
                a = x.split("=", 1)[0]
                axes[a] = axes.get(a, 0) + 1
        top = sorted(axes, key=lambda a: (-axes[a], a))
        plants = sorted(set(g.plant) - {"-"})
        out.append({"key claim": label, "plants": ", ".join(plants) or "-", "literal": _tally(g.literal),
                    "held-out": _tally(g["held-out"]),
                    "holds under": f"{hold:g}/{runs} ({100 * hold / runs:.0f} %)" if runs else "-",
                    "hinges on": (", ".join(top[:3]) + (f" +{len(top) - 3} more" if len(top) > 3 else ""))
                    if top else "none one at a time"})
    return pd.DataFrame(out, columns=["key claim", "plants", "literal", "held-out", "holds under", "hinges on"])


def key_claims_table(rows, out=None) -> list[str]:
    """REPORT.md's key-claims slot (``paper_repro.report_pages.KEY_CLAIMS_HOOK``): one row per key claim
    (:func:`compact`) from the sweep in ``out/sweep`` when there is one, with a link to the per-row table
    (``sweep/keyclaims.md``); else the literal verdicts of the run's own rows (``rows``, primary variant)."""
    d = Path(out) / "sweep" if out is not None else None
    if d is not None and tables.exists(d, "claims_by_reading"):
        c = compact(table(d, out))
        per_row = ("per row and plant: [sweep/keyclaims.md](sweep/keyclaims.md)" if (d / "keyclaims.md").is_file()
                   else "per row and plant: `python -m paper_repro sweep` writes sweep/keyclaims.md")
        L = ["Literal: the sweep's literal reading; held-out: the reading chosen on the calibration rows of every "
             "other claim family; holds under: reproduced (row, distinct computation) pairs over all that ran, "
             "seed-weighted with a seed ensemble; hinges on: axes that flip a row one at a time; " + per_row + ".",
             "", "| " + " | ".join(c.columns) + " |", "|" + "---|" * len(c.columns)]
        return L + ["| " + " | ".join(str(x).replace("|", "/") for x in r) + " |" for r in c.itertuples(index=False)]
    ids = {cid: label for label, cids in KEY_CLAIMS for cid in cids}
    by: dict = {}
    for r in rows:
        if r["claim_id"] in ids and r.get("variant", "primary") in ("primary", ""):
            by.setdefault(ids[r["claim_id"]], []).append(r)
    L = ["No sweep in this folder: literal verdicts of this run only (held-out verdicts and fractions of readings "
         "come with `python -m paper_repro sweep --out` this folder).", "",
         "| key claim | literal | rows |", "|---|---|---|"]
    for label, _ in KEY_CLAIMS:
        rs = by.get(label, [])
        if rs:
            L.append(f"| {label} | {_tally(r['verdict'] for r in rs)} | "
                     + ", ".join(f"`{r['claim_id']}`@{r['backend']} {r['verdict']}" for r in rs[:4])
                     + (f" +{len(rs) - 4} more" if len(rs) > 4 else "") + " |")
    return L
