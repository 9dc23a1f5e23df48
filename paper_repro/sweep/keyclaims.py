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
from paper_repro.sweep.calset import family
from paper_repro.sweep.space import Reading, load_space
from paper_repro.verdict import judge

__all__ = ["KEY_CLAIMS", "table", "markdown", "write", "key_claims_table"]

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


def _read(p: Path) -> pd.DataFrame | None:
    return pd.read_csv(p, keep_default_na=False, dtype={"measured": str}) if p.is_file() else None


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
    cbr, folds, reach = _read(d / "claims_by_reading.csv"), _read(d / "holdout_folds.csv"), _read(d / "reach.csv")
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
                            "holds under": "-", "hinges on": "-"})
                continue
            for be in plants:
                h = g[g.backend == be] if len(g) else g
                if len(h) == 0:  # no sweep job measures it: the main run only
                    out.append({"claim": label, "row": cid, "plant": be,
                                "literal": f"{main[(cid, be)]} (main run; no axis reaches it)",
                                "held-out": main[(cid, be)] + " (no reading to choose)", "holds under": "1 reading",
                                "hinges on": "none"})
                    continue
                frac = "fraction" in h.columns
                sc = pd.to_numeric(h.fraction, errors="coerce").fillna(0.0) if frac else (h.verdict == "reproduced")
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
                            "hinges on": ", ".join(hinge) or "none one at a time"})
    return pd.DataFrame(out, columns=["claim", "row", "plant", "literal", "held-out", "holds under", "hinges on"])


def markdown(sweep_dir, results_dir=None) -> str:
    t = table(sweep_dir, results_dir)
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


def key_claims_table(rows, out=None) -> list[str]:
    """REPORT.md's key-claims slot (``paper_repro.report_pages.KEY_CLAIMS_HOOK``): the table from the sweep in
    ``out/sweep`` when there is one, else the literal verdicts of the run's own rows (``rows``, primary variant)."""
    d = Path(out) / "sweep" if out is not None else None
    if d is not None and (d / "claims_by_reading.csv").is_file():
        return markdown(d, out).splitlines()[2:]
    ids = {cid: label for label, cids in KEY_CLAIMS for cid in cids}
    L = ["No sweep in this folder: literal verdicts of this run only (held-out verdicts and fractions of readings "
         "come with `python -m paper_repro sweep --out` this folder).", "",
         "| claim | row | plant | literal |", "|---|---|---|---|"]
    for r in rows:
        if r["claim_id"] in ids and r.get("variant", "primary") in ("primary", ""):
            L.append(f"| {ids[r['claim_id']]} | {r['claim_id']} | {r['backend']} | {r['verdict']} |")
    return L
