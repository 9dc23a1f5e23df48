"""Calibration discipline and robust verdicts of a sweep; the files of ``DIR/sweep/``.

* Best reading: the reading that minimises the pre-registered objective on the calibration
  rows only (``calibration_set.toml``, drawn by the rule of :mod:`paper_repro.sweep.calset`;
  objective :func:`paper_repro.sweep.holdout.objective`); ties go to the reading with the fewest
  axes away from the literal one, then to the smaller id.  Other rows never choose.
* Verdicts: :func:`paper_repro.verdict.judge` on each measured value (tolerances and windows
  as registered; nothing is changed here).
* Readings per claim are counted as distinct projections on the claim's job (two readings
  that differ only in axes the job ignores are one computation, counted and listed once).
* Robust verdict of a (claim, plant): ``calibration`` (role calibrate / calibrate-derived, on the
  plant the calibration was fitted on, ``calibration.PLANT``; a validation on the others),
  ``not-simulable``, ``reproduced-literal``, ``reproduced-best``, ``reproduced-somewhere``
  (only under readings calibration did not choose; listed), ``fragile`` (``sweep --seeds N``: no
  reading reproduces on >= 90 % of its seeds, and some reproduce on more than 10 %), ``deviates-everywhere`` (no
  declared reading reproduces it, every declared option of every axis that can move it was
  run; the cause names the closest reading), and ``open`` (as before, but some declared option
  of an axis that can reach the row's job did not run there: declared-not-run, or not in the
  design; they are named in ``not_run`` and the verdict is not promoted to a finding about the
  paper).  Which axes can reach a row comes from the measured axis reach
  (:mod:`paper_repro.sweep.reach`, ``reach.csv``), never from the hand-written claim lists of
  space.toml (``moved_by``: the axes measured to move the row one at a time).
* ``window_verdicts`` (issue 19 item 5): for every row on a job of the declared window axis
  (``paper_repro.windows.AXIS``, recovery_window), its verdict under each option of that axis with every
  other axis literal (``0.5s:deviates;1s:deviates;2s:reproduced``; ``not-run`` where the sweep did not
  run it), so a row that passes only under a generous window is visible in robust.csv itself.
"""
from __future__ import annotations

import math

import pandas as pd

from core.png import save_png
from paper_repro import calibration, windows
from paper_repro.registry import load_claims
from paper_repro.seeds import ensemble_verdict
from paper_repro.sweep import reach as reach_mod
from paper_repro.sweep.holdout import choose
from paper_repro.sweep.space import Space
from paper_repro.verdict import judge

__all__ = ["claims_by_reading", "best_reading", "robust", "sensitivity", "heatmap", "ROBUST"]

ROBUST = ("reproduced-literal", "reproduced-best", "reproduced-somewhere", "fragile", "deviates-everywhere",
          "open", "not-simulable", "calibration")
CAL_PLANT = calibration.PLANT  # a calibration claim is calibration on this plant only, a validation elsewhere


def _fmt(v) -> str:
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else repr(float(v))


def claims_by_reading(per_reading: dict, results: dict, claims, seeded: dict | None = None) -> pd.DataFrame:
    """reading_id, claim_id, backend, variant, measured, verdict (one row per reading and measured claim),
    n_seeds, seed_fraction.

    A run that diverged (``SimulationDiverged``) gives every claim its job measures elsewhere,
    with no value, verdict ``deviates`` and variant ``diverged``.  ``seeded`` (``sweep --seeds N``:
    ``engine.seed_tasks``): the row's verdict is :func:`paper_repro.seeds.ensemble_verdict` over the
    seeds of its (reading, job) -- the per-reading seed fraction the robust verdict then uses; ``measured``
    stays the first seed's (the main run's)."""
    byid = {c.claim_id: c for c in claims}
    per_job = {}  # the rows a job gives when it runs (for readings under which it diverged)
    for res in results.values():
        if res.get("rows") and res.get("job"):
            per_job.setdefault(res["job"], [{**r, "measured": None, "variant": "diverged"} for r in res["rows"]])
    out = []

    def rows_of(t, job):
        res = results.get(t.key)
        if res is None or res.get("error"):
            return None
        return per_job.get(job, []) if res.get("diverged") else res["rows"]

    for rid, tasks in per_reading.items():
        for job, t in tasks.items():
            rows = rows_of(t, job)
            if rows is None:
                continue
            later = [rows_of(ts, job) for ts in (seeded or {}).get(rid, {}).get(job, [])]
            later = [{(r["claim_id"], r["backend"], r["variant"]): r["measured"] for r in rs} for rs in later if rs]
            for row in rows:
                c = byid.get(row["claim_id"])
                if c is None:
                    continue
                m = row["measured"]
                key = (row["claim_id"], row["backend"], row["variant"])
                vals = [m] + [d[key] for d in later if key in d]
                vs = [judge(c, math.nan if v is None else v) for v in vals]
                out.append({"reading_id": rid, "claim_id": row["claim_id"], "backend": row["backend"],
                            "variant": row["variant"], "measured": _fmt(m), "verdict": ensemble_verdict(vs),
                            "job": job, "n_seeds": len(vs),
                            "seed_fraction": sum(v == "reproduced" for v in vs) / len(vs)})
    return pd.DataFrame(out, columns=["reading_id", "claim_id", "backend", "variant", "measured", "verdict", "job",
                                      "n_seeds", "seed_fraction"])


def best_reading(space: Space, readings, cbr: pd.DataFrame, claims) -> tuple[str, dict]:
    """(best reading id, {reading id: objective}) on the pre-registered calibration rows only
    (``space.calibration``, those this sweep measures: a sweep on fewer plants calibrates on their rows;
    objective and ties: :mod:`paper_repro.sweep.holdout`)."""
    here = set(zip(cbr.claim_id, cbr.backend))
    return choose(space, readings, cbr, claims, [k for k in space.calibration if k in here])


def _label(space: Space, reading_items: dict) -> str:
    dev = {k: v for k, v in reading_items.items() if space.axis(k).literal != v}
    return "+".join(f"{k}={v}" for k, v in sorted(dev.items())) or "literal"


def robust(space: Space, readings, cbr: pd.DataFrame, best: str, not_run: list, claims, reach=None) -> pd.DataFrame:
    """``reach``: the measured axis reach (:func:`paper_repro.sweep.reach.measure_reach`; measured here when
    not given).  ``not_run`` is kept for the callers; the open axes come from the runs themselves."""
    if reach is None:
        reach = reach_mod.measure_reach(space, readings, cbr)
    byid = {c.claim_id: c for c in claims}
    robj = {r.rid: r for r in readings}
    proj = {}  # (reading id, job) -> the reading's projection on the job (what was computed)

    def pj(rid, job):
        if (rid, job) not in proj:
            proj[(rid, job)] = space.projection(robj[rid], job)
        return proj[(rid, job)]

    lit = space.literal().rid
    wax = space.axis(windows.AXIS) if windows.AXIS in space.names else None

    def window_verdicts(g, job):
        if wax is None or job not in wax.jobs:
            return ""
        at = {}
        for rid, v in zip(g.reading_id, g.verdict):
            at.setdefault(pj(rid, job).rid, v)
        lit_r = space.literal()
        return ";".join(f"{o}:{at.get(space.projection(lit_r.replace(**{wax.name: o}), job).rid, 'not-run')}"
                        for o in wax.options)

    out = []
    for (cid, be), g in cbr.groupby(["claim_id", "backend"], sort=True):
        c = byid[cid]
        job = g.job.iloc[0]
        lv = g[g.reading_id == lit].verdict
        bv = g[g.reading_id == best].verdict
        rmap = {rid: pj(rid, job).as_dict() for rid in g.reading_id.unique()}
        runs = g.reading_id.map(lambda rid, job=job: pj(rid, job).rid)  # distinct computations of this claim's job
        rep = g[g.verdict == "reproduced"]
        labels = sorted({_label(space, rmap[rid]) for rid in rep.reading_id})
        ran = {(k, v) for rid in g.reading_id.unique() for k, v in rmap[rid].items()}
        blocked = reach_mod.open_axes(space, reach, job, cid, ran)  # measured reach, not the hand lists
        moved_by = reach_mod.axes_moving(reach, cid, be)
        base = {"claim_id": cid, "backend": be, "literal_verdict": lv.iloc[0] if len(lv) else "not-run",
                "n_readings": int(runs.nunique()), "n_reproduced": int(runs[g.verdict == "reproduced"].nunique()),
                "best_verdict": bv.iloc[0] if len(bv) else "not-run", "readings": ";".join(labels),
                "not_run": ";".join(blocked), "moved_by": ";".join(moved_by), "cause": "",
                "window_verdicts": window_verdicts(g, job)}
        if c.role in ("calibrate", "calibrate-derived") and be == CAL_PLANT:
            v = "calibration"
        elif not c.simulable:
            v = "not-simulable"
        elif base["literal_verdict"] == "reproduced":
            v = "reproduced-literal"
        elif base["best_verdict"] == "reproduced":
            v = "reproduced-best"
        elif len(rep):
            v = "reproduced-somewhere"
        elif (g.verdict == "fragile").any():  # sweep --seeds: no reading reproduces on >= 90 % of its seeds
            v = "fragile"
            base["cause"] = "fragile over seeds under " + ";".join(
                sorted({_label(space, rmap[rid]) for rid in g[g.verdict == "fragile"].reading_id}))
        else:
            v = "open" if blocked else "deviates-everywhere"
            base["cause"] = _cause(space, c, g, rmap) + ("" if moved_by else "; no axis moved it one at a time")
        out.append({**base, "robust_verdict": v})
    seen = {r["claim_id"] for r in out}
    for c in claims:  # registered claims no scenario measures (roughness, repeatability, Table 1)
        if c.claim_id not in seen and not c.simulable:
            out.append({"claim_id": c.claim_id, "backend": "none", "literal_verdict": "not-simulable", "n_readings": 0,
                        "n_reproduced": 0, "best_verdict": "not-simulable", "readings": "", "not_run": "",
                        "moved_by": "", "cause": c.note, "robust_verdict": "not-simulable", "window_verdicts": ""})
    cols = ["claim_id", "backend", "literal_verdict", "n_readings", "n_reproduced", "best_verdict", "robust_verdict",
            "readings", "not_run", "moved_by", "cause", "window_verdicts"]
    return pd.DataFrame(out, columns=cols)


def _cause(space, claim, g, rmap) -> str:
    """The closest reading (smallest relative distance to the paper value) and what it gives."""
    p = claim.paper_value
    vals = [(abs(float(m) - p) / max(abs(p), 1e-12), float(m), rid) for m, rid in zip(g.measured, g.reading_id)
            if m != ""]
    if not vals:
        return f"never measured (no finite value under {g.reading_id.nunique()} readings)"
    d, m, rid = min(vals)
    lo, hi = min(v[1] for v in vals), max(v[1] for v in vals)
    return (f"measured {lo:.4g}..{hi:.4g} over the readings against the paper's {p:g} "
            f"({claim.tolerance}); closest {m:.4g} under {_label(space, rmap[rid])}")


def sensitivity(space: Space, readings, cbr: pd.DataFrame, not_run: list, claims) -> pd.DataFrame:
    """Per axis: claims (claim, plant, validation only) whose verdict changes when only that axis moves."""
    byid = {c.claim_id: c for c in claims}
    lit = space.literal()
    base = {(r.claim_id, r.backend): r.verdict for r in cbr[cbr.reading_id == lit.rid].itertuples()}
    by_r = {rid: g for rid, g in cbr.groupby("reading_id")}
    out = []
    for a in space.axes:
        run, blocked, changed = [], [], set()
        for o in a.options:
            if o == a.literal:
                continue
            r = lit.replace(**{a.name: o})
            blocked += [f"{o}@{job}" for rid, job, ax, _, _ in not_run if rid == r.rid and ax == a.name]
            g = by_r.get(r.rid)
            g = None if g is None else g[g.job.isin(a.jobs)]  # only the jobs this axis can move
            if g is None or g.empty:
                if not any(b.startswith(o + "@") for b in blocked):
                    blocked.append(f"{o}@not-in-design")
                continue
            run.append(o)
            for row in g.itertuples():
                key = (row.claim_id, row.backend)
                validates = byid[row.claim_id].role == "validate" or row.backend != CAL_PLANT
                if validates and key in base and base[key] != row.verdict:
                    changed.add(f"{row.claim_id}@{row.backend}")
        out.append({"axis": a.name, "options_run": ";".join(run), "options_not_run": ";".join(sorted(set(blocked))),
                    "n_changed": len(changed), "claims_changed": ";".join(sorted(changed))})
    return pd.DataFrame(out)


def heatmap(cbr: pd.DataFrame, rob: pd.DataFrame, readings, path) -> None:
    """Claims x readings, coloured by verdict (green reproduced, red deviates, grey not run, blue calibration)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.colors import ListedColormap

    rows = [(r.claim_id, r.backend, r.robust_verdict) for r in rob.itertuples() if r.robust_verdict != "not-simulable"]
    cols = [r.rid for r in readings]
    idx = {(c, b): i for i, (c, b, _) in enumerate(rows)}
    jdx = {rid: j for j, rid in enumerate(cols)}
    grid = np.zeros((len(rows), len(cols)))
    calrows = {i for i, (_, _, v) in enumerate(rows) if v == "calibration"}
    for r in cbr.itertuples():
        i, j = idx.get((r.claim_id, r.backend)), jdx.get(r.reading_id)
        if i is None or j is None:
            continue
        grid[i, j] = 3 if i in calrows else (2 if r.verdict == "reproduced" else 1)
    fig, ax = plt.subplots(figsize=(max(6, 0.12 * len(cols) + 4), max(4, 0.13 * len(rows) + 1.5)))
    ax.imshow(grid, aspect="auto", interpolation="nearest", vmin=0, vmax=3,
              cmap=ListedColormap(["#d0d0d0", "#d7301f", "#1a9850", "#4575b4"]))
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([f"{c} @{b}" for c, b, _ in rows], fontsize=5)
    ax.set_xticks(range(len(cols)))
    ax.set_xticklabels(cols, rotation=90, fontsize=4)
    ax.set_xlabel("reading (first column: literal)")
    ax.set_title("verdict per claim and reading: green reproduced, red deviates, grey not run, blue calibration",
                 fontsize=7)
    fig.tight_layout()
    save_png(fig, path, dpi=130)
    plt.close(fig)


def load_registry():
    return load_claims()
