"""The sweep's held-out files (issue 20): calibration reach, calibration-chosen readings, cross-validation.

Written into ``DIR/sweep/`` by :func:`heldout_files`:

* ``calibration_reach.csv``: per calibration row, the axes measured to move it (``reach.csv``), and
  one row per axis that no calibration row constrains (``row = (none)``);
* ``calibration_chosen.csv``: per plant, the reading the calibration rows of that plant choose,
  whether it differs from the literal reading, and, where it does not, why;
* ``holdout_folds.csv``: one row per (plant, claim family) fold (:func:`holdout.cross_validate`);
* ``holdout.csv``: the rates per plant and overall (:func:`holdout.rates`).
"""
from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

from paper_repro.sweep import holdout
from paper_repro.sweep import reach as reach_mod

__all__ = ["heldout_files", "calibration_reach", "calibration_chosen", "search_vs_design"]


def calibration_reach(space, reach: pd.DataFrame) -> pd.DataFrame:
    rows = []
    constrained = set()
    for cid, be in space.calibration:
        ax = reach_mod.axes_moving(reach, cid, be)
        constrained |= set(ax)
        rows.append({"row": f"{cid}@{be}", "axes_moving_it": ";".join(ax) or "(none)"})
    for a in space.axes:
        if a.name not in constrained:
            rows.append({"row": "(none)", "axes_moving_it": a.name})
    return pd.DataFrame(rows, columns=["row", "axes_moving_it"])


def calibration_chosen(space, readings, cbr, claims, reach) -> pd.DataFrame:
    lit = space.literal().rid
    byrid = {r.rid: r for r in readings}
    out = []
    for be in sorted({b for _, b in space.calibration}):
        cal_here = [k for k in space.calibration if k[1] == be]
        rid, obj = holdout.choose(space, readings, cbr, claims, cal_here)
        if not rid:
            continue
        moving = sorted({a for c, b in cal_here for a in reach_mod.axes_moving(reach, c, b)})
        why = ""
        if rid == lit or not space.deviations(byrid[rid]):
            if not moving:
                why = "no axis moves any calibration row of this plant one at a time"
            else:
                why = (f"axes {', '.join(moving)} move calibration rows of this plant, but no reading run lowers "
                       f"the objective below the literal reading's ({obj.get(lit, float('nan')):.4g})")
        out.append({"plant": be, "n_cal_rows": len(cal_here), "reading_id": rid,
                    "reading": holdout.label(space, byrid[rid]), "objective": obj[rid],
                    "literal_objective": obj.get(lit, float("nan")), "differs_from_literal": rid != lit and bool(
                        space.deviations(byrid[rid])), "axes_moving_cal_rows": ";".join(moving), "why_literal": why})
    return pd.DataFrame(out)


def _csv(df: pd.DataFrame, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    df.to_csv(tmp, index=False)
    os.replace(tmp, path)


def search_vs_design(space, readings, design_of: dict, objective: dict, found) -> dict:
    """The optuna study's best reading against the best one-at-a-time / factorial reading, same objective."""
    def best(tags):
        c = [(objective[r.rid], len(space.deviations(r)), r.rid, r) for r in readings
             if design_of.get(r.rid) in tags and r.rid in objective]
        return min(c, key=lambda x: x[:3]) if c else None

    d, o = best(("oat", "factorial", "random")), best(("optuna",))
    out = {"design_best": None if d is None else {"reading_id": d[2], "reading": holdout.label(space, d[3]),
                                                  "objective": d[0]}}
    if found is not None:
        out["optuna"] = {"n_trials": found["n_trials"], "n_pruned": found["n_pruned"],
                         "n_evaluated": len(found["readings"]), "seconds": found["seconds"],
                         "sampler": found.get("sampler", "tpe"),
                         "n_warm": found.get("n_warm", 0), "n_repeats": found.get("n_repeats", 0),
                         "axes": found.get("axes", []), "jobs": found.get("jobs", []),
                         "study_best": found.get("study_best"),  # may be a warm-start (designed) reading
                         "design_best_first_seed": found.get("design_best"),  # the study's objective
                         "best": None if o is None else {"reading_id": o[2], "reading": holdout.label(space, o[3]),
                                                         "objective": o[0]}}
    return out


def heldout_files(space, readings, design_of: dict, cbr, claims, reach, d: Path, objective=None, found=None) -> dict:
    """Write the held-out files; returns the meta.json entries."""
    cands = [r for r in readings if design_of.get(r.rid) in holdout.CANDIDATE_DESIGNS]
    folds = holdout.cross_validate(space, cands, cbr, claims, space.calibration)
    rt = holdout.rates(space, readings, cbr, claims, space.calibration, folds)
    ch = calibration_chosen(space, readings, cbr, claims, reach)
    _csv(calibration_reach(space, reach), d / "calibration_reach.csv")
    _csv(ch, d / "calibration_chosen.csv")
    _csv(folds, d / "holdout_folds.csv")
    _csv(rt, d / "holdout.csv")
    return {"search": search_vs_design(space, readings, design_of, objective or {}, found),
            "calibration_chosen": {r.plant: r.reading for r in ch.itertuples()},
            "heldout": {row["plant"]: row["held-out"] for row in rt.to_dict("records")}}
