"""The calibration objective, the calibration-chosen reading per plant, and held-out verdicts.

Every function here takes *rows* (``claims_by_reading``-like: reading_id, claim_id, backend,
measured, verdict) and scores a row by :func:`score`: the ``fraction`` column (the fraction of
seeds that reproduce it, once the sweep runs seed ensembles) when present, else 1 for a
``reproduced`` verdict and 0 otherwise.  So a per-reading seed fraction replaces the single verdict
without a change here.

Objective of a reading on a set of calibration rows (:func:`objective`):
``J = sum_rows (1 - score) + 0.1 * mean_rows squash(d)``, ``d`` = the distance of the measured
value outside the paper's band divided by the band's scale (``squash(d) = d / (1 + d)``, 1 for a
missing value).  The first term counts the rows not reproduced; the second only orders readings that
miss the same number of rows.  Ties: fewest axes away from the literal reading, then the reading id.

Held-out verdicts (:func:`cross_validate`), per plant: for each claim family F with rows on the
plant, the reading is chosen on the calibration rows of the plant *outside* F, among the candidate
readings (the data-independent designs only: one-at-a-time, factorial, random; never a reading a
search or the pruning chose with every calibration row in view); F's validation rows are then
judged under it.  The held-out rate is the share of rows reproduced, pooled over folds, with the
spread of the per-fold rates.
"""
from __future__ import annotations

import math

import pandas as pd

from paper_repro.registry import parse_tolerance
from paper_repro.sweep.calset import family

__all__ = ["score", "distance", "objective", "choose", "cross_validate", "rates", "validation_rows", "family_of",
           "CANDIDATE_DESIGNS", "TIE_WEIGHT"]

TIE_WEIGHT = 0.1
CANDIDATE_DESIGNS = ("oat", "factorial", "random")


def score(rows: pd.DataFrame) -> pd.Series:
    """Per row in [0, 1]: the ``fraction`` column when present, else verdict == reproduced."""
    if "fraction" in rows.columns:
        return pd.to_numeric(rows["fraction"], errors="coerce").fillna(0.0).clip(0.0, 1.0)
    return (rows["verdict"] == "reproduced").astype(float)


def distance(claim, measured) -> float:
    """Squashed distance of ``measured`` outside the claim's band (0 inside, -> 1 far away; 1 if missing)."""
    try:
        m = float(measured)
    except (TypeError, ValueError):
        return 1.0
    if not math.isfinite(m):
        return 1.0
    op, a = parse_tolerance(claim.tolerance)
    p = claim.paper_value
    if op == "rel":
        lo, hi, sc = p - a[0] * abs(p), p + a[0] * abs(p), a[0] * abs(p)
    elif op == "abs":
        lo, hi, sc = p - a[0], p + a[0], a[0]
    elif op == "factor":
        lo, hi, sc = p / a[0], p * a[0], abs(p) * (a[0] - 1.0)
    elif op in ("lt", "le"):
        lo, hi, sc = -math.inf, a[0], abs(a[0])
    elif op in ("gt", "ge"):
        lo, hi, sc = a[0], math.inf, abs(a[0])
    elif op == "range":
        lo, hi, sc = a[0], a[1], (a[1] - a[0]) / 2
    else:
        return 1.0
    d = max(lo - m, m - hi, 0.0) / (sc if sc > 0 else 1.0)
    return d / (1.0 + d)


def _keyed(rows: pd.DataFrame) -> pd.DataFrame:
    if "seed" in rows.columns and "fraction" not in rows.columns and len(rows):
        rows = rows[rows.seed == rows.seed.min()]
    return rows.drop_duplicates(["reading_id", "claim_id", "backend"])


def objective(rows: pd.DataFrame, claims, cal_rows, readings=None) -> dict:
    """{reading id: J} over ``cal_rows`` ((claim, plant) pairs); a reading missing any of them is left out."""
    byid = {c.claim_id: c for c in claims}
    want = set(cal_rows)
    if not want:
        rids = readings if readings is not None else rows.reading_id.unique()
        return {rid: 0.0 for rid in rids}
    if not len(rows):  # nothing measured (a run that diverged before any run of its job gave the rows)
        return {}
    g = _keyed(rows)
    key = list(zip(g.claim_id, g.backend))
    g = g[[k in want for k in key]].assign(s=score(g[[k in want for k in key]]))
    out = {}
    for rid, h in g.groupby("reading_id", sort=False):
        if readings is not None and rid not in readings:
            continue
        if len(h) != len(want):
            continue
        miss = float((1.0 - h.s).sum())
        dist = [distance(byid[c], m) for c, m in zip(h.claim_id, h.measured)]
        out[rid] = miss + TIE_WEIGHT * sum(dist) / len(dist)
    return out


def choose(space, readings, rows: pd.DataFrame, claims, cal_rows) -> tuple[str, dict]:
    """(chosen reading id, {reading id: J}) on ``cal_rows`` only; ties as in the module docstring."""
    ndev = {r.rid: len(space.deviations(r)) for r in readings}
    obj = objective(rows, claims, cal_rows, readings=set(ndev))
    if not obj:
        return "", obj
    return min(obj, key=lambda rid: (obj[rid], ndev[rid], rid)), obj


def family_of(claims) -> dict:
    return {c.claim_id: family(c) for c in claims}


def validation_rows(rows: pd.DataFrame, claims) -> list[tuple[str, str]]:
    """(claim, plant) rows of validation claims measured in ``rows``."""
    byid = {c.claim_id: c for c in claims}
    keys = set(zip(rows.claim_id, rows.backend))
    return sorted(k for k in keys if k[0] in byid and byid[k[0]].role == "validate" and byid[k[0]].simulable)


def _complete(rows: pd.DataFrame, readings, need: set) -> list:
    """Readings with a value for every row of ``need``."""
    have = {}
    for rid, c, b in zip(rows.reading_id, rows.claim_id, rows.backend):
        if (c, b) in need:
            have.setdefault(rid, set()).add((c, b))
    return [r for r in readings if have.get(r.rid, set()) >= need]


def cross_validate(space, candidates, rows: pd.DataFrame, claims, cal_rows, plants=None) -> pd.DataFrame:
    """One row per (plant, family): the reading chosen without the family, and the family's rows under it.

    Columns: plant, family, n_rows, n_cal_used, reading_id, reading, reproduced (sum of scores), rate."""
    fam = family_of(claims)
    val = validation_rows(rows, claims)
    g = _keyed(rows)
    sc = dict(zip(zip(g.reading_id, g.claim_id, g.backend), score(g)))
    out = []
    for be in sorted({b for _, b in val} if plants is None else plants):
        prow = [k for k in val if k[1] == be]
        cands = _complete(g, candidates, set(prow))
        if not cands:
            continue
        for f in sorted({fam[c] for c, _ in prow}):
            test = [k for k in prow if fam[k[0]] == f]
            used = [k for k in cal_rows if k[1] == be and fam.get(k[0]) != f]
            rid, _ = choose(space, cands, g, claims, used)
            if not rid:  # no calibration row outside F on this plant: nothing to choose on, the literal reading
                rid = space.literal().rid
            r = next((x for x in cands if x.rid == rid), None)
            if r is None:  # the literal reading did not run every row of F: no held-out verdict for F
                continue
            rep = sum(sc.get((rid, c, b), 0.0) for c, b in test)
            out.append({"plant": be, "family": f, "n_rows": len(test), "n_cal_used": len(used), "reading_id": rid,
                        "reading": label(space, r), "reproduced": rep, "rate": rep / len(test)})
    return pd.DataFrame(out, columns=["plant", "family", "n_rows", "n_cal_used", "reading_id", "reading",
                                      "reproduced", "rate"])


def label(space, reading) -> str:
    return "+".join(f"{k}={v}" for k, v in sorted(space.deviations(reading).items())) or "literal"


def rates(space, readings, rows: pd.DataFrame, claims, cal_rows, folds: pd.DataFrame) -> pd.DataFrame:
    """Per plant and overall: literal, calibration-chosen (on rows outside the calibration set), held-out
    (pooled, and the spread over folds) and best single reading (selected on the rows it scores)."""
    val = validation_rows(rows, claims)
    g = _keyed(rows)
    sc = dict(zip(zip(g.reading_id, g.claim_id, g.backend), score(g)))
    lit = space.literal().rid
    out = []
    plants = sorted({b for _, b in val})
    for be in plants + ["overall"]:
        prow = [k for k in val if be in ("overall", k[1])]
        f = folds if be == "overall" else folds[folds.plant == be]
        if not prow or f.empty:
            continue
        n = len(prow)
        lit_n = sum(sc.get((lit, c, b), 0.0) for c, b in prow)
        cands = _complete(g, readings, set(prow))
        best_n, best_r = max(((sum(sc.get((r.rid, c, b), 0.0) for c, b in prow), r) for r in cands),
                             key=lambda x: (x[0], -len(space.deviations(x[1])), x[1].rid), default=(0.0, None))
        cal_here = [k for k in cal_rows if be in ("overall", k[1])]
        chosen, _ = choose(space, cands, g, claims, cal_here)
        out_rows = [k for k in prow if k not in set(cal_rows)]
        ch_n = sum(sc.get((chosen, c, b), 0.0) for c, b in out_rows)
        ho = float(f.reproduced.sum())
        fr = f.rate
        out.append({"plant": be, "validation rows": n,
                    "literal": f"{lit_n:g}/{n} ({100 * lit_n / n:.0f} %)",
                    "calibrated (rows outside the calibration set)": f"{ch_n:g}/{len(out_rows)} "
                    f"({100 * ch_n / max(len(out_rows), 1):.0f} %)",
                    "held-out": f"{ho:g}/{n} ({100 * ho / n:.0f} %)",
                    "held-out per fold: mean ± sd [min, max]": f"{100 * fr.mean():.0f} ± {100 * fr.std(ddof=0):.0f} % "
                    f"[{100 * fr.min():.0f}, {100 * fr.max():.0f}] over {len(f)} folds",
                    "best single reading (selected on the rows it scores)": f"{best_n:g}/{n} ({100 * best_n / n:.0f} %)"
                    + (f" `{label(space, best_r)}`" if best_r is not None else ""),
                    "calibration-chosen reading": label(space, next(r for r in cands if r.rid == chosen))
                    if chosen else ""})
    return pd.DataFrame(out)
