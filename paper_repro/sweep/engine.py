"""The sweep engine: readings x jobs -> cached metric rows, computed on an executor.

A *job* is one scenario on one plant (``fig10/force1d``, ``fig10/reference``,
``fig8_9/reference``, ...).  For each reading and job the engine takes the reading's
*projection* on the job (the axes that can move that job; the others at their literal
option), so readings that differ only in axes a job ignores share one computation.  A
reading whose non-literal option on an axis cannot run on a job (``implemented = false``
or a declared ``not_implemented`` option) is recorded as declared-not-run for that job;
nothing is dropped silently.

Cache: ``DIR/sweep/cache/<code version>/<job>/<projection id>.json``, one file per
computation, written atomically (``core._io.write_json``) in the parent as each result
arrives, so an interrupted or extended sweep resumes without recomputing.  The code version
is the content hash of every input a job can read (``paper_repro.sweep.cache``: every project
module and data file, the URDFs, space.toml, claims.csv, the calibration data, the installed
engine and numerics versions); entries are checked against a schema when read, and a bad one
is named, deleted and recomputed.

Seeds (``sweep --seeds N``): the seeds of one (job, projection) are one executor task
(:func:`run_seeds`), so the sub-runs that draw from no seed stream (Fig. 10's AIC runs) are computed
once for all of them (:mod:`paper_repro.shared_runs`); each seed keeps its own cache file and key.

Rows hold metric values only (computed on the in-memory traces; the full run's CSV traces
are rounded to 10 significant digits, so the last digits can differ from ``results/``).
"""
from __future__ import annotations

import math
import os
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from backends.reference.force1d import ForcePlant1D, run_force_1d
from core._io import write_json
from core.errors import SimulationDiverged
from core.force.contact import Plane, SplineSurface
from core.process import PathCoordinate, ProcessDisturbance, ProcessSurface
from paper_repro import calibration, scenarios, shared_runs
from paper_repro import seeds as seeds_mod
from paper_repro.manifest import stride_of
from paper_repro.measure import evaluate
from paper_repro.robot_plan import for_scenario
from paper_repro.scenarios import fig8_9, fig10, grinding_setup
from paper_repro.scenarios.common import RunContext, force_controller
from paper_repro.seeds import Draw
from paper_repro.sweep.cache import read_entry
from paper_repro.sweep.code_version import code_version
from paper_repro.sweep.space import Reading, Space, digest
from paper_repro.trace_store import as_stored

__all__ = ["job_parts", "jobs_for", "code_version", "run_task", "job_ctx", "Task", "plan_tasks", "seed_tasks",
           "compute", "warm", "run_seeds", "run_group", "measured_by"]

CAL_JOB = "fig10/force1d"  # where the calibration claims are measured (verdicts.CAL_PLANT)


def job_parts() -> dict[str, tuple[str, str, str | None]]:
    """{job: (scenario, plant, part of the full run)} of every sweep job the scenarios declare
    (``@SUITE.add(sweep={job: SweepJob(plant, part, cost)})``)."""
    return scenarios.registry().job_parts()


def _cost(job: str) -> float:
    sj = scenarios.registry().sweep_jobs().get(job)
    return 1.0 if sj is None else sj[1].cost


def __getattr__(name: str):
    if name == "JOB_PARTS":  # derived from the scenario registry
        return job_parts()
    if name == "READING_MODULES":  # the scenarios that take a sweep reading (@SUITE.add(reading=...))
        return tuple(n for n, s in scenarios.registry().items() if s.reading is not None)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_PLANT_ORDER = {"model": 0, "force1d": 1}


def jobs_for(backends, with_literal_only=True) -> list[str]:
    """Jobs on the requested plants (``force1d``, ``reference``); the model-only figures ride along."""
    out = []
    parts = job_parts()
    for job in sorted(parts, key=lambda j: (_PLANT_ORDER.get(parts[j][1], 2), j)):
        be = parts[job][1]
        if be in backends or (be == "model" and with_literal_only):
            if with_literal_only or parts[job][0] == parts[CAL_JOB][0]:  # the calibration scenario's jobs
                out.append(job)
    return out


@dataclass(frozen=True)
class Task:
    job: str
    reading: Reading  # the projection of the requested reading(s) on ``job``
    seed: int = 0  # index into the declared seed set (paper_repro.seeds); 0: the main run's seeds

    @property
    def key(self) -> str:
        base = self.job + "|" + self.reading.rid
        return digest(base if not self.seed else f"{base}|seed{self.seed}")  # seed 0 keeps the old cache keys


def seed_tasks(per_reading: dict, n: int) -> dict:
    """{reading id: {job: [Task of seed 1..n-1]}} for every job whose scenario declares a seed stream
    (``sweep --seeds N``; seed 0 is the task of ``per_reading`` itself)."""
    if n <= 1:
        return {}
    reg = scenarios.registry()
    return {rid: {job: [Task(t.job, t.reading, i) for i in range(1, n)] for job, t in d.items()
                  if reg[job_parts()[job][0]].seeds} for rid, d in per_reading.items()}


def job_ctx(mod: str, be: str, part, reading: Reading, cal: dict, full_run: bool = False) -> tuple:
    """(part, RunContext) of scenario ``mod`` on plant ``be`` under ``reading`` (the sweep and ``run --reading``):
    the scenario's declared ``reading`` function, or ``RunContext(cal=cal)`` for a scenario that takes none.
    ``full_run`` (``run --reading``): a full run, not a sweep job (the scenario may run its variant runs)."""
    spec = scenarios.registry()[mod]
    if spec.reading is None:
        return part, RunContext(cal=cal)
    return spec.reading(reading, cal, be, part, full_run=full_run)


def run_task(job: str, items: tuple, cal: dict, robot=None, seed: int = 0) -> dict:
    """Compute one job under one (projected) reading; returns metric rows (no traces).
    ``robot``: a ``--robot`` sweep's RobotSpec (paper_repro/robot_task.py), put in the scenario's context;
    ``seed``: the index into the declared seed set (paper_repro.seeds) the run draws from."""
    return run_seeds(job, items, cal, robot, (seed,))[seed]


def run_seeds(job: str, items: tuple, cal: dict, robot=None, seeds: tuple = (0,)) -> dict:
    """{seed index: :func:`run_task`'s result} of one job under one (projected) reading, for every index of
    ``seeds``, in one process (:func:`run_group`)."""
    return dict(zip((int(s) for s in seeds), run_group(job, [(items, s) for s in seeds], cal, robot)))


def run_group(job: str, members, cal: dict, robot=None) -> list:
    """[:func:`run_task`'s result] of one job for each (projected reading items, seed index) of ``members``,
    in one process and one :func:`paper_repro.shared_runs.scope`: the sub-runs that draw from no seed stream
    (Fig. 10's AIC runs) are computed once for all seeds of a reading, and the runs of readings that differ
    only in the job's measurement-only axes (``SweepJob.measured_by``: grinding's recovery window) once per
    seed.  Each result is bitwise that of its own :func:`run_task` (``paper_repro/tests/test_shared_runs.py``)
    and records the seed streams its run consumed (``seed_streams``) and its own seconds (the first member
    computed carries the shared sub-runs)."""
    mod, be, part0 = job_parts()[job]
    with shared_runs.scope(seeded=len({tuple(items) for items, _ in members}) > 1):
        return [_run_one(job, mod, be, part0, items, cal, robot, int(seed)) for items, seed in members]


def measured_by(job: str) -> tuple:
    """The axes that only move how ``job``'s runs are measured (``SweepJob.measured_by``)."""
    sj = scenarios.registry().sweep_jobs().get(job)
    return () if sj is None else sj[1].measured_by


def _group_key(t) -> tuple:
    """Tasks of one key run in one :func:`run_group`: one job, and one reading but for its measurement-only axes."""
    skip = set(measured_by(t.job))
    return t.job, tuple((a, o) for a, o in t.reading.items if a not in skip)


def _run_one(job, mod, be, part, items, cal, robot, seed) -> dict:
    t0 = time.perf_counter()
    try:
        part, ctx = job_ctx(mod, be, part, Reading(items), cal)
        if robot is not None:
            ctx = ctx.replace(robot=for_scenario(robot, mod))  # the scenario's placement group (robot profile)
        if seed:
            ctx = ctx.replace(seeds=Draw(seed).context_seeds())
        seeds_mod.reset_consumed()
        res = scenarios.registry()[mod].run(be, part, ctx)
        used = list(seeds_mod.consumed())
        rows, stored = [], {}
        for m in res.measurements:
            if m.claim_id and m.variant == "primary":
                if m.trace not in stored:  # each trace as the run stores it, once (not once per measurement)
                    stored[m.trace] = as_stored(res.traces[m.trace], stride_of(m.trace, mod))
                v = evaluate(stored[m.trace], m)
                rows.append({"claim_id": m.claim_id, "backend": m.backend, "variant": m.variant,
                             "measured": None if (v is None or math.isnan(v)) else float(v)})
        return {"rows": rows, "error": None, "seconds": time.perf_counter() - t0, "pid": os.getpid(),
                "seed_streams": used}
    except SimulationDiverged as exc:  # a reading that diverges is a result: every claim of the job deviates
        return {"rows": [], "error": None, "diverged": str(exc), "seconds": time.perf_counter() - t0,
                "pid": os.getpid()}
    except Exception:  # noqa: BLE001 - reported in the sweep's meta.json and as missing rows
        return {"rows": [], "error": traceback.format_exc(), "seconds": time.perf_counter() - t0,
                "pid": os.getpid()}


def plan_tasks(space: Space, readings, jobs) -> tuple[dict, list]:
    """(reading id -> {job: Task}), [(reading id, job, axis, option, reason)] declared-not-run."""
    per_reading, not_run = {}, []
    for r in readings:
        space.check(r)
        d = {}
        for job in jobs:
            blocked = space.not_run(r, job)
            if blocked:
                not_run += [(r.rid, job, a, o, why) for a, o, why in blocked]
                continue
            d[job] = Task(job, space.projection(r, job))
        per_reading[r.rid] = d
    return per_reading, not_run


def _cache_path(cache: Path, t: Task) -> Path:
    return cache / t.job.replace("/", "_") / f"{t.key}.json"


def cached(cache: Path, t: Task, quiet: bool = False) -> dict | None:
    """The valid cache entry of ``t`` or None (an invalid one is named, deleted and so recomputed)."""
    return read_entry(_cache_path(cache, t), t.job, dict(t.reading.items), quiet)


def compute(tasks, cache: Path, executor, cal: dict, progress=True, robot=None) -> tuple[dict, dict]:
    """Results of every distinct task (from the cache or computed); (results by key, stats)."""
    uniq = {t.key: t for t in tasks}
    results, todo = {}, []
    for key, t in uniq.items():
        hit = cached(cache, t)
        if hit is not None:
            results[key] = hit
        else:
            todo.append(t)
    groups: dict = {}  # one task per job and reading (but for its measurement-only axes): see run_group
    for t in sorted(todo, key=lambda t: (t.seed, t.reading.rid)):
        groups.setdefault(_group_key(t), []).append(t)
    workers = max(1, int(getattr(executor, "workers", 1) or 1))
    if len(groups) < 4 * workers:  # a small sweep: each group split by seed over up to `workers` tasks
        groups = {(k, i): part for k, g in groups.items() for i in range(workers)
                  for part in [[t for t in g if t.seed % workers == i]] if part}
    order = sorted(groups.values(), key=lambda g: -_cost(g[0].job) * len(g))
    stats = {"tasks": len(uniq), "cached": len(results), "computed": len(todo), "errors": [], "pids": set(),
             "submitted": len(order)}
    futs = {}
    for g in order:
        futs[executor.submit(run_group, g[0].job, [(t.reading.items, t.seed) for t in g], cal, robot)] = g
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc="sweep", unit="run")
    for fut in executor.as_completed(list(futs)):
        g = futs[fut]
        try:
            out = fut.result()
        except Exception as exc:  # noqa: BLE001 - a lost worker (KilledWorker) is this run's error, not a crash
            out = [{"rows": [], "error": f"{type(exc).__name__}: {exc}", "seconds": 0.0, "pid": None} for _ in g]
        for t, res in zip(g, out):
            res.update(job=t.job, reading=dict(t.reading.items), seed=t.seed)
            stats["pids"].add(res.get("pid"))
            if res["error"]:
                stats["errors"].append((t.job, t.reading.rid, res["error"]))
            else:
                write_json(_cache_path(cache, t), res, indent=None)  # errors are not cached: a rerun retries them
            results[t.key] = res
            if bar:
                bar.update(1)
                bar.set_postfix_str(t.job)
    if bar:
        bar.close()
    stats["pids"] = sorted(p for p in stats["pids"] if p is not None)
    return results, stats


def warm(jobs) -> None:
    """Compile (or load) every numba kernel the jobs use, in this process, before workers start:
    concurrent ``cache=True`` writes race.  Runs each kernel for a few steps."""
    cal = calibration.load()
    for kind in ("aic", "avic", "basic"):
        run_force_1d(force_controller(kind, 2e-4, "inverse", cal), ForcePlant1D(), 15.0, 2e-3, 2e-4)
    if any(j.endswith("/reference") for j in jobs):
        saved = fig10.T, fig8_9.T
        try:
            fig10.T, fig8_9.T = 0.003, 0.003
            for kind in ("aic", "avic"):
                fig10._press_run("reference", "a", kind, RunContext(cal=cal))
            if "fig8_9/reference" in jobs:
                fig8_9.run("reference", "fig8_9", RunContext(cal=cal))
        finally:
            fig10.T, fig8_9.T = saved
    if "grinding/reference" in jobs:  # its laws' fused kernels (basic, PID joint loop, noisy sensor, curved face)
        ctx = RunContext(cal=cal)
        for kind, joint, path in (("basic", "nftsmc", None), ("aic", "nftsmc", None), ("avic", "nftsmc", None),
                                  ("avic", "pid", None), ("avic", "nftsmc", "curved")):
            grinding_setup.run_one("reference", kind, ctx, path=path, joint=joint, T=0.01)
        warm_process()


def warm_process() -> None:
    """The process surface's kernels (core/process/_kernels.py: the process_* axes of the grinding job), on a
    plane base and on a spline base, so that no two workers compile them at once."""
    arc = PathCoordinate([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    dist = ProcessDisturbance(waviness_amplitude=1e-5, stiffness_variation=0.1, spindle_frequency=1.0,
                              spindle_force=0.1)
    grid = np.linspace(-0.1, 0.2, 4)
    for base in (Plane([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]), SplineSurface(grid, grid, np.zeros((4, 4)))):
        ProcessSurface(base, dist, arc, 1e-3).contact_wrench(np.array([0.05, 0.0, -1e-3]), np.zeros(3), 1.0, 0.0)
