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

Writing: every file goes into a temporary folder next to ``OUT/sweep/`` that is swapped in whole
at the end (``core._io.staged``; the cache is carried over), so an interrupted sweep leaves the
previous set; ``OUT/sweep/`` is locked against a second writer, and a design that would drop
readings of the folder's sweep is refused unless ``force``.  Bounds: the design size is computed
before it is enumerated and printed with a time estimate (the cache's measured run times); above
:data:`MAX_READINGS` readings or :data:`MAX_RUNS` runs it is refused unless ``force``.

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

from core._io import WouldLose, staged, write_json
from core._validate import check_int
from core.errors import InvalidParameter
from paper_repro import calibration, prereg
from paper_repro.executor import _seconds, check_address
from paper_repro.robot_plan import preflight, sweep_jobs
from paper_repro.robot_task import label_frame, sweep_note  # --robot: name the robot, label "other-robot:"
from paper_repro.seeds import SeedSet
from paper_repro.sweep import curves, engine, keyclaims, search, tables, verdicts
from paper_repro.sweep import reach as reach_mod
from paper_repro.sweep.cache import entry_problem, robot_key
from paper_repro.sweep.coverage import uncovered_pairs
from paper_repro.sweep.executor import ROOT, SerialExecutor, make_executor
from paper_repro.sweep.holdout import objective as cal_objective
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
from paper_repro.sweep.sweep_files import heldout_files

__all__ = ["design_readings", "run_sweep", "preregistration", "PLANTS", "design_size", "estimate", "MAX_READINGS",
           "MAX_RUNS"]

PLANTS = ("force1d", "reference")
DESIGNS = ("default", "oat", "factorial", "random")


def preregistration() -> dict:
    return {"space_toml": {"path": "paper_repro/space.toml", "blob": blob_hash(SPACE_FILE), "dirty": dirty(SPACE_FILE)},
            "calibration_set": {"path": "paper_repro/sweep/calibration_set.toml", "blob": blob_hash(CALSET_FILE),
                                "dirty": dirty(CALSET_FILE)},
            "tolerances": prereg.state()}


#: declared bounds of one sweep (refused above them unless force=True / --force)
MAX_READINGS = 2000
MAX_RUNS = 5000


def design_size(space, design: str, axes=None, n: int = 20) -> int:
    """Readings the design asks for, computed without enumerating it (before any memory is spent)."""
    if design == "factorial":
        size = 1
        for a in axes or AVIC_AXES:
            size *= len(space.axis(a).options)
        return size
    if design == "random":
        return int(n)
    per = [len(a.options) - 1 for a in space.axes if design != "oat" or not axes or a.name in axes]
    size = 1 + sum(per)
    if design == "default":
        size += design_size(space, "factorial")
    return size


def design_readings(space, design: str, axes=None, n: int = 20, seed: int = 0, force: bool = False,
                    cap: int = MAX_READINGS) -> list[tuple[str, object]]:
    """[(design tag, reading)] without duplicates (first occurrence kept).  Above ``cap`` readings the
    design is refused (InvalidParameter) unless ``force``, before it is enumerated."""
    if design not in DESIGNS:
        raise InvalidParameter("design", design, "one of " + ", ".join(DESIGNS))
    if axes:
        if design == "default":
            raise InvalidParameter("axes", ",".join(axes), "no --axes with --design default (oat over every axis + "
                                   "the AVIC factorial); use --design oat, factorial or random with --axes")
        for a in axes:
            space.axis(a)  # unknown axis -> InvalidParameter naming the known ones
    n = check_int("n", n, 1)
    seed = check_int("seed", seed, 0)
    size = design_size(space, design, axes, n)
    if size > cap and not force:
        raise InvalidParameter("n" if design == "random" else "design", f"{design} of {size} readings",
                               f"at most {cap} readings per sweep (--force to run more)")
    if design == "oat":
        tagged = [("oat", r) for r in oat(space, axes)]
    elif design == "factorial":
        tagged = [("factorial", r) for r in factorial(space, tuple(axes or AVIC_AXES))]
    elif design == "random":
        tagged = [("random", r) for r in random_design(space, n, seed, axes)]
    else:  # default: oat over every axis + the AVIC factorial
        tagged = [("oat", r) for r in oat(space)] + [("factorial", r) for r in factorial(space, AVIC_AXES)]
    seen, out = set(), []
    for tag, r in tagged:
        if r.rid not in seen:
            seen.add(r.rid)
            out.append((tag, r))
    return out


def estimate(cache_root: Path, todo, workers: int) -> tuple[float, str]:
    """(seconds, where the per-job costs come from) for the runs ``todo`` on ``workers`` workers: the mean
    measured run time per job of every entry under the cache root (any code version), else the declared
    cost (``engine._cost``)."""
    measured: dict = {}
    for p in Path(cache_root).glob("*/*/*.json"):
        try:
            e = json.loads(p.read_text())
        except (OSError, ValueError):
            continue
        if entry_problem(e, e.get("job") if isinstance(e, dict) else None,
                         e.get("reading") if isinstance(e, dict) else None) is None:
            measured.setdefault(e["job"], []).append(float(e["seconds"]))
    total, n_measured = 0.0, 0
    for t in todo:
        c = measured.get(t.job)
        total += sum(c) / len(c) if c else engine._cost(t.job)
        n_measured += bool(c)
    src = (f"measured run times of {sum(len(v) for v in measured.values())} cached runs" if n_measured == len(todo)
           else f"measured run times for {n_measured} of {len(todo)} runs, declared costs for the others")
    return total / max(1, workers), src


def _prune(space, best: str, readings, objective: dict, cache, cal, claims, jobs=(engine.CAL_JOB,)):
    """The best reading with every axis reverted to its literal option where that does not raise the
    calibration objective on the calibration rows measured on ``jobs`` (the sweep passes every job a
    calibration row is measured on; a job the reverted axis cannot move is a cache hit).  Calibration
    cannot choose an axis that does not move its rows, so such an axis must not ride along at a
    tie-broken value."""
    def j_of(r):
        per, nr = engine.plan_tasks(space, [r], list(jobs))
        if nr:
            return None
        res, _ = engine.compute(list(per[r.rid].values()), cache, SerialExecutor(), cal, False)
        rows = verdicts.claims_by_reading(per, res, claims)
        here = set(zip(rows.claim_id, rows.backend))
        return cal_objective(rows, claims, [k for k in space.calibration if k in here]).get(r.rid, float("inf"))

    cur = next(r for r in readings if r.rid == best)
    j_cur = j_of(cur)
    for axis in sorted(space.deviations(cur)):
        cand = cur.replace(**{axis: space.axis(axis).literal})
        j = j_of(cand)
        if j is not None and j_cur is not None and j <= j_cur + 1e-12:
            cur, j_cur = cand, j
    return cur


def _drop_blocked(space, readings, tagged, per_reading):
    """Readings that run on none of the jobs their options change (an [[incompatible]] pair or a declared-not-run
    option on every such job) are left out of the computed readings: they stay in not_run.csv with the reason,
    and their rows would only repeat the literal reading's on the jobs they do not change."""
    keep = set()
    for r in readings:
        dev = space.deviations(r)
        jobs = {j for a in dev for j in space.axis(a).jobs}
        if not dev or jobs & set(per_reading.get(r.rid, {})):
            keep.add(r.rid)
        else:
            per_reading.pop(r.rid, None)
    return [r for r in readings if r.rid in keep], [(t, r) for t, r in tagged if r.rid in keep]


def _inside_results(out: Path) -> bool:
    out = out.resolve()
    res = (ROOT / "results").resolve()
    return out == res or res in out.parents


def _duration(secs: float) -> str:
    return f"{secs:.0f} s" if secs < 120 else f"{secs / 60:.1f} min"


def _check_out(out: Path) -> None:
    """--out must be a folder (or creatable): refused up front, before any computation."""
    for p in (out, *out.parents):
        if p.exists():
            if not p.is_dir():
                raise InvalidParameter("out", str(out), "a folder" + ("" if p == out else f" ({str(p)!r} is a file)"))
            return


def _refuse_shrink(d: Path, readings, force: bool) -> None:
    """An existing sweep folder whose readings the new design does not hold is refused unless force."""
    old = d / "readings.csv"
    if force or not old.is_file():
        return
    try:
        have = set(pd.read_csv(old, usecols=["reading_id"], dtype=str).reading_id)
    except (OSError, ValueError):
        raise WouldLose(f"{str(old)!r} is unreadable; the sweep would replace it: --force to do so") from None
    lost = sorted(have - {r.rid for r in readings})
    if lost:
        raise WouldLose(f"{str(d)!r} holds {len(have)} readings; this design would drop {len(lost)} of them "
                        f"({', '.join(lost[:3])}{' ...' if len(lost) > 3 else ''}); give another --out, or --force")


def run_sweep(out, design="default", axes=None, n=20, seed=0, plants=PLANTS, jobs=2, scheduler=None,
              executor="dask", exploratory=False, progress=True, with_literal_only=True, robot=None,
              optuna_readings=0, optuna_seconds=0.0, optuna_sampler=search.DEFAULT_SAMPLER,
              seeds: int = 1, force=False, worker_timeout=None,
              announce=None) -> dict:
    """The sweep into ``out/sweep/`` (swapped in whole, locked; the cache carried over).  ``announce``:
    called with one line (the design size and the time estimate) before any run; ``print`` when None
    and ``progress``.  ``force``: allow a design above the caps, and replacing a sweep with fewer readings."""
    t_start = time.perf_counter()
    if not isinstance(out, (str, os.PathLike)) or not str(out).strip():  # Path('') is '.': never the cwd
        raise InvalidParameter("out", out, "a folder path (e.g. results)")
    out = Path(out)
    _check_out(out)
    for p in plants:
        if p not in PLANTS:
            raise InvalidParameter("backend", p, "one of " + ", ".join(PLANTS))
    if scheduler is not None:
        check_address(scheduler)  # a malformed address: one typed line before anything runs
    if worker_timeout is not None:
        worker_timeout = _seconds("worker_timeout", worker_timeout)
    jobs = check_int("jobs", jobs, 1, 256)

    SeedSet(seeds)  # --seeds: an integer >= 1 (InvalidParameter otherwise)
    pre = preregistration()
    if _inside_results(out) and not exploratory and any(v["dirty"] for v in pre.values()):
        raise InvalidParameter("out", str(out), "a folder outside results/ while space.toml or calibration_set.toml "
                               "has uncommitted changes, or the tolerance columns of claims.csv differ from "
                               "sweep/tolerances_prereg.csv (python -m paper_repro.prereg) (commit them first: "
                               "pre-registration), or --exploratory")
    space = load_space()
    tagged = design_readings(space, design, axes, n, seed, force)
    readings = [r for _, r in tagged]
    job_list = engine.jobs_for(plants, with_literal_only)
    skipped = []
    if robot is not None:  # --robot: only the jobs that run on another arm; homes solved now (robot_task.py)
        job_list, skipped = sweep_jobs(job_list, engine.JOB_PARTS)
        robot = preflight(robot, {engine.JOB_PARTS[j][0] for j in job_list})
    per_reading, not_run = engine.plan_tasks(space, readings, job_list)
    readings, tagged = _drop_blocked(space, readings, tagged, per_reading)
    d = out / "sweep"
    _refuse_shrink(d, readings, force)
    cal = calibration.load()
    version = engine.code_version()
    with staged(d, force=force, what="paper_repro sweep", carry=("cache",)) as st:
        if d.is_dir():  # a folder of the CSV format: its big tables to parquet, exactly (the swap then loses none)
            tables.convert(d)
        cache = d / "cache" / (version if robot is None else f"{version}-{robot_key(robot)}")
        seeded = engine.seed_tasks(per_reading, int(seeds))  # sweep --seeds N: seeds 1..N-1 of the stochastic jobs
        tasks = [t for r in per_reading.values() for t in r.values()]
        tasks += [t for r in seeded.values() for ts in r.values() for t in ts]
        uniq = list({t.key: t for t in tasks}.values())
        todo = [t for t in uniq if engine.cached(cache, t) is None]
        if len(todo) > MAX_RUNS and not force:
            raise InvalidParameter("design", f"{design}: {len(todo)} runs to compute",
                                   f"at most {MAX_RUNS} runs per sweep (--force to run more)")
        busy = bool(todo) or (optuna_readings > 0 and optuna_seconds > 0)  # the study runs new readings
        workers = 1 if executor == "serial" or not busy else jobs
        secs, src = estimate(d / "cache", todo, workers)
        line = (f"design {design}: {len(readings)} readings, {len(uniq)} distinct runs ({len(uniq) - len(todo)} "
                f"cached, {len(todo)} to compute); estimated {_duration(secs)} on {workers} worker(s) ({src})")
        if announce is not None:
            announce(line)
        elif progress:
            print(line)
        remote = busy and scheduler is not None
        ex = make_executor(executor, jobs, scheduler, worker_timeout=worker_timeout) if remote else None
        t0 = time.perf_counter()
        if todo:  # before a LocalCluster starts its workers: concurrent numba cache writes race
            engine.warm(sorted({t.job for t in todo}))
        t_warm = time.perf_counter() - t0
        if ex is None:  # all cached: no cluster
            ex = make_executor(executor if busy else "serial", jobs, worker_timeout=worker_timeout)
        try:
            t0 = time.perf_counter()
            results, stats = engine.compute(tasks, cache, ex, cal, progress, robot)
            t_compute = time.perf_counter() - t0
            found = None
            if optuna_readings > 0 and optuna_seconds > 0:  # the interaction search, same executor and cache
                reg = verdicts.load_registry()
                designed = (list(readings), verdicts.claims_by_reading(per_reading, results, reg))  # first seed
                found = search.search(space, job_list, cache, ex, cal, reg, optuna_readings, optuna_seconds, seed,
                                      robot, design=designed, sampler=optuna_sampler)
                for r in found["readings"]:
                    if r.rid not in per_reading:
                        tagged.append(("optuna", r))
                        readings.append(r)
                per_reading.update({k: val for k, val in found["per_reading"].items()})
                results.update(found["results"])
                stats["errors"] += found["errors"]
            n_workers = ex.workers
            refused = dict(getattr(ex, "refused", {}))
        finally:
            ex.close()
        claims = verdicts.load_registry()
        cbr = verdicts.claims_by_reading(per_reading, results, claims, seeded)
        best, objective = verdicts.best_reading(space, readings, cbr, claims)
        t0 = time.perf_counter()
        cal_jobs = sorted(set(cbr[[k in set(space.calibration) for k in zip(cbr.claim_id, cbr.backend)]].job))
        pruned = _prune(space, best, readings, objective, cache, cal, claims, cal_jobs) if best else None
        partial = (pruned is not None and pruned.rid == best  # a study reading ran the calibration jobs only
                   and set(per_reading.get(best, {})) < set(engine.plan_tasks(space, [pruned], job_list)[0][best]))
        if pruned is not None and (pruned.rid != best or partial):  # run the pruned best reading on every job
            if not partial:
                tagged.append(("best", pruned))
                readings.append(pruned)
            per2, nr2 = engine.plan_tasks(space, [pruned], job_list)
            per_reading.update(per2)
            not_run += nr2
            seeded.update(engine.seed_tasks(per2, int(seeds)))
            res2, st2 = engine.compute([t for t in per2[pruned.rid].values()]
                                       + [t for ts in seeded.get(pruned.rid, {}).values() for t in ts], cache,
                                       SerialExecutor(), cal, False, robot)
            results.update(res2)
            stats["errors"] += st2["errors"]
            cbr = verdicts.claims_by_reading(per_reading, results, claims, seeded)
            best, objective = verdicts.best_reading(space, readings, cbr, claims)
        t_prune = time.perf_counter() - t0
        reach = reach_mod.measure_reach(space, readings, cbr)
        rob = verdicts.robust(space, readings, cbr, best, not_run, claims, reach)
        sens = verdicts.sensitivity(space, readings, cbr, not_run, claims)
        w = st.path  # every output goes into the staged folder; commit() swaps it in whole
        blocked = {}
        for rid, job, *_ in not_run:
            blocked.setdefault(rid, set()).add(job)
        rows = []
        for tag, r in tagged:
            rows.append({"reading_id": r.rid, **r.as_dict(), "design": tag, "n_axes_changed": len(space.deviations(r)),
                         "not_run_on": ";".join(sorted(blocked.get(r.rid, ())))})
        _csv(pd.DataFrame(rows, columns=["reading_id", *space.names, "design", "n_axes_changed", "not_run_on"]),
             w / "readings.csv")

        tables.write(label_frame(cbr, robot), w, "claims_by_reading")  # parquet (paper_repro/sweep/tables.py)
        _csv(label_frame(rob, robot), w / "robust.csv")
        _csv(label_frame(sens, robot), w / "sensitivity.csv")

        pairs = uncovered_pairs(space, per_reading)  # two-way coverage: every option pair ran or is listed
        tables.write(pd.DataFrame(not_run + pairs, columns=["reading_id", "job", "axis", "option", "reason"]), w,
                     "not_run")
        verdicts.heatmap(cbr, rob, readings, w / "heatmap.png")
        tables.write(reach, w, "reach")
        _csv(reach_mod.hand_list_check(space, reach), w / "reach_vs_space_toml.csv")
        design_of = {r.rid: tag for tag, r in tagged}
        t0 = time.perf_counter()
        held = heldout_files(space, readings, design_of, cbr, claims, reach, w, objective, found)
        t_holdout = time.perf_counter() - t0
        meta = {"design": design, "axes": list(axes or []), "n": n, "seed": seed, "seeds": int(seeds),
                "plants": list(plants),
                "jobs_requested": jobs, "workers": n_workers, "executor": ex.name, "scheduler": scheduler or "",
                "refused_workers": refused, "exploratory": bool(exploratory), "preregistration": pre,
                "code_version": version,
                "n_readings": len(readings), "literal": space.literal().rid, "best": best,
                "best_objective": objective.get(best), "best_deviations": space.deviations(
                    next(r for r in readings if r.rid == best)) if best else {},
                "tasks": stats["tasks"], "cached": stats["cached"], "computed": stats["computed"],
                "errors": stats["errors"], "worker_pids": stats["pids"], "seconds_warm": t_warm,
                "seconds_compute": t_compute, "seconds_prune": t_prune,
                "seconds_holdout": t_holdout, **held, "seconds_total": time.perf_counter() - t_start,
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
        write_json(w / "meta.json", meta, default=str)
        t0 = time.perf_counter()

        curves.write_curves(w, claims, workers=min(2, jobs))  # --jobs 1: this process only
        keyclaims.write(w, w / "keyclaims.md", out if (out / "claims.csv").is_file() else ROOT / "results")
        meta["seconds_curves_keyclaims"] = time.perf_counter() - t0
        write_json(w / "meta.json", meta, default=str)
        text = sweep_section(out, folder=w)
        if robot is not None:
            text = sweep_note(meta) + text
        (w / "SWEEP.md").write_text(text)
        st.commit()
        return meta


def _csv(df: pd.DataFrame, path: Path) -> None:
    df.to_csv(path, index=False)
