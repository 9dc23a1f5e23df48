"""``python -m paper_repro sweep``: designs -> tasks -> executor -> files of ``DIR/sweep/``.

Files: ``readings.csv`` (reading_id, one column per axis, then design, n_axes_changed and
the jobs it could not run on), ``claims_by_reading.csv`` (reading_id, claim_id, backend,
variant, measured, verdict, job), ``robust.csv`` (claim_id, backend, literal_verdict,
n_readings, n_reproduced, best_verdict, robust_verdict, readings, not_run, cause),
``sensitivity.csv``, ``not_run.csv`` (declared-not-run reading x job x axis, with the
reason), ``heatmap.png``, ``meta.json`` (pre-registration hashes, code version, design,
best reading and its objective, timings, errors) and ``SWEEP.md`` (the report section).

Best reading: chosen on the calibration claims (``verdicts.best_reading``), then *pruned*: each
axis it changes is set back to its literal option if that does not raise the calibration
objective (calibration cannot choose an axis that does not move its claims); the pruned
reading is run on every job and becomes the best reading (design tag ``best``).

Pre-registration: writing under a ``results`` folder of the repository refuses when
``space.toml`` or ``calibration_set.toml`` has uncommitted changes, unless
``exploratory=True`` (then meta.json and the report say *exploratory*).
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pandas as pd

from core.errors import InvalidParameter
from paper_repro import calibration
from paper_repro.robot_plan import preflight, sweep_jobs
from paper_repro.robot_task import label_frame, sweep_note  # --robot: name the robot, label "other-robot:"
from paper_repro.sweep import engine, verdicts
from paper_repro.sweep.executor import ROOT, SerialExecutor, make_executor
from paper_repro.sweep.report import sweep_section
from paper_repro.sweep.space import (
    AVIC_AXES,
    CALSET_FILE,
    SPACE_FILE,
    blob_hash,
    dirty,
    factorial,
    load_space,
    oat,
    random_design,
)

__all__ = ["design_readings", "run_sweep", "preregistration", "PLANTS"]

PLANTS = ("force1d", "reference")
DESIGNS = ("default", "oat", "factorial", "random")


def preregistration() -> dict:
    return {"space_toml": {"path": "paper_repro/space.toml", "blob": blob_hash(SPACE_FILE), "dirty": dirty(SPACE_FILE)},
            "calibration_set": {"path": "paper_repro/sweep/calibration_set.toml", "blob": blob_hash(CALSET_FILE),
                                "dirty": dirty(CALSET_FILE)}}


def design_readings(space, design: str, axes=None, n: int = 20, seed: int = 0) -> list[tuple[str, object]]:
    """[(design tag, reading)] without duplicates (first occurrence kept)."""
    if design not in DESIGNS:
        raise InvalidParameter("design", design, "one of " + ", ".join(DESIGNS))
    if axes:
        for a in axes:
            space.axis(a)  # unknown axis -> InvalidParameter naming the known ones
    if design == "oat":
        tagged = [("oat", r) for r in oat(space, axes)]
    elif design == "factorial":
        tagged = [("factorial", r) for r in factorial(space, tuple(axes or AVIC_AXES))]
    elif design == "random":
        if int(n) < 1:
            raise InvalidParameter("n", n, "an integer >= 1")
        tagged = [("random", r) for r in random_design(space, int(n), int(seed), axes)]
    else:  # default: oat over every axis + the AVIC factorial
        tagged = [("oat", r) for r in oat(space)] + [("factorial", r) for r in factorial(space, AVIC_AXES)]
    seen, out = set(), []
    for tag, r in tagged:
        if r.rid not in seen:
            seen.add(r.rid)
            out.append((tag, r))
    return out


def _prune(space, best: str, readings, objective: dict, cache, cal, claims):
    """The best reading with every axis reverted to its literal option where that does not raise the
    calibration objective (one 1-DOF run per tried axis).  Calibration cannot choose an axis that does
    not move the calibration claims, so such an axis must not ride along at a tie-broken value."""
    cur = next(r for r in readings if r.rid == best)
    j_cur = objective[best]
    for axis in sorted(space.deviations(cur)):
        cand = cur.replace(**{axis: space.axis(axis).literal})
        per, nr = engine.plan_tasks(space, [cand], [engine.CAL_JOB])
        if nr:
            continue
        res, _ = engine.compute(list(per[cand.rid].values()), cache, SerialExecutor(), cal, False)
        _, obj = verdicts.best_reading(space, [cand], verdicts.claims_by_reading(per, res, claims), claims)
        if obj.get(cand.rid, float("inf")) <= j_cur + 1e-12:
            cur, j_cur = cand, obj[cand.rid]
    return cur


def _inside_results(out: Path) -> bool:
    out = out.resolve()
    res = (ROOT / "results").resolve()
    return out == res or res in out.parents


def run_sweep(out, design="default", axes=None, n=20, seed=0, plants=PLANTS, jobs=2, scheduler=None,
              executor="dask", exploratory=False, progress=True, with_literal_only=True, robot=None) -> dict:
    t_start = time.perf_counter()
    out = Path(out)
    for p in plants:
        if p not in PLANTS:
            raise InvalidParameter("backend", p, "one of " + ", ".join(PLANTS))
    pre = preregistration()
    if _inside_results(out) and not exploratory and (pre["space_toml"]["dirty"] or pre["calibration_set"]["dirty"]):
        raise InvalidParameter("out", str(out), "a folder outside results/ while space.toml or calibration_set.toml "
                               "has uncommitted changes (commit them first: pre-registration), or --exploratory")
    space = load_space()
    tagged = design_readings(space, design, axes, n, seed)
    readings = [r for _, r in tagged]
    job_list = engine.jobs_for(plants, with_literal_only)
    skipped = []
    if robot is not None:  # --robot: only the jobs that run on another arm; homes solved now (robot_task.py)
        job_list, skipped = sweep_jobs(job_list, engine.JOB_PARTS)
        robot = preflight(robot, {engine.JOB_PARTS[j][0] for j in job_list})
    per_reading, not_run = engine.plan_tasks(space, readings, job_list)
    cal = calibration.load()
    version = engine.code_version()
    cache = out / "sweep" / "cache" / (version if robot is None else f"{version}-{robot.key()}")
    tasks = [t for d in per_reading.values() for t in d.values()]
    todo = [t for t in {t.key: t for t in tasks}.values() if not engine._cache_path(cache, t).exists()]
    t0 = time.perf_counter()
    if todo:
        engine.warm(sorted({t.job for t in todo}))
    t_warm = time.perf_counter() - t0
    ex = make_executor(executor if todo else "serial", jobs, None if not todo else scheduler)  # all cached: no cluster
    try:
        t0 = time.perf_counter()
        results, stats = engine.compute(tasks, cache, ex, cal, progress, robot)
        t_compute = time.perf_counter() - t0
        n_workers = ex.workers
    finally:
        ex.close()
    claims = verdicts.load_registry()
    cbr = verdicts.claims_by_reading(per_reading, results, claims)
    best, objective = verdicts.best_reading(space, readings, cbr, claims)
    t0 = time.perf_counter()
    pruned = _prune(space, best, readings, objective, cache, cal, claims) if best else None
    if pruned is not None and pruned.rid != best:  # run the pruned best reading on every job
        tagged.append(("best", pruned))
        readings.append(pruned)
        per2, nr2 = engine.plan_tasks(space, [pruned], job_list)
        per_reading.update(per2)
        not_run += nr2
        res2, st2 = engine.compute([t for t in per2[pruned.rid].values()], cache, SerialExecutor(), cal, False,
                                   robot)
        results.update(res2)
        stats["errors"] += st2["errors"]
        cbr = verdicts.claims_by_reading(per_reading, results, claims)
        best, objective = verdicts.best_reading(space, readings, cbr, claims)
    t_prune = time.perf_counter() - t0
    rob = verdicts.robust(space, readings, cbr, best, not_run, claims)
    sens = verdicts.sensitivity(space, readings, cbr, not_run, claims)
    d = out / "sweep"
    d.mkdir(parents=True, exist_ok=True)
    blocked = {}
    for rid, job, *_ in not_run:
        blocked.setdefault(rid, set()).add(job)
    rows = []
    for tag, r in tagged:
        rows.append({"reading_id": r.rid, **r.as_dict(), "design": tag, "n_axes_changed": len(space.deviations(r)),
                     "not_run_on": ";".join(sorted(blocked.get(r.rid, ())))})
    _csv(pd.DataFrame(rows, columns=["reading_id", *space.names, "design", "n_axes_changed", "not_run_on"]),
         d / "readings.csv")

    _csv(label_frame(cbr, robot), d / "claims_by_reading.csv")
    _csv(label_frame(rob, robot), d / "robust.csv")
    _csv(label_frame(sens, robot), d / "sensitivity.csv")
    _csv(pd.DataFrame(not_run, columns=["reading_id", "job", "axis", "option", "reason"]), d / "not_run.csv")
    verdicts.heatmap(cbr, rob, readings, d / "heatmap.png")
    meta = {"design": design, "axes": list(axes or []), "n": n, "seed": seed, "plants": list(plants),
            "jobs_requested": jobs, "workers": n_workers, "executor": ex.name, "scheduler": scheduler or "",
            "exploratory": bool(exploratory), "preregistration": pre, "code_version": version,
            "n_readings": len(readings), "literal": space.literal().rid, "best": best,
            "best_objective": objective.get(best), "best_deviations": space.deviations(
                next(r for r in readings if r.rid == best)) if best else {},
            "tasks": stats["tasks"], "cached": stats["cached"], "computed": stats["computed"],
            "errors": stats["errors"], "worker_pids": stats["pids"], "seconds_warm": t_warm,
            "seconds_compute": t_compute, "seconds_prune": t_prune, "seconds_total": time.perf_counter() - t_start,
            "declared_not_run_axes": [a.name for a in space.axes if not a.implemented],
            "robot": None if robot is None else robot.as_dict(), "skipped_on_robot": [list(x) for x in skipped]}
    history = []  # every invocation on this folder (a resumed sweep keeps the first run's timings)
    if (d / "meta.json").exists():
        try:
            history = json.loads((d / "meta.json").read_text()).get("history", [])
        except (OSError, ValueError):
            history = []
    meta["history"] = history + [{k: meta[k] for k in ("design", "n_readings", "tasks", "cached", "computed",
                                                       "workers", "seconds_total", "code_version")}]
    _write_json(d / "meta.json", meta)

    text = sweep_section(out)
    if robot is not None:
        text = sweep_note(meta) + text
    tmp = d / f".SWEEP.md.tmp{os.getpid()}"
    tmp.write_text(text)
    os.replace(tmp, d / "SWEEP.md")
    return meta


def _csv(df: pd.DataFrame, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    df.to_csv(tmp, index=False)
    os.replace(tmp, path)


def _write_json(path: Path, obj) -> None:
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=2, sort_keys=True, default=str)
        f.write("\n")
    os.replace(tmp, path)
