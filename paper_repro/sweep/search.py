"""A search that sees interactions (issue 20 item 3): an optuna study on the calibration objective.

An optuna sampler (default ``gp``: ``optuna.samplers.GPSampler``, a Gaussian process with log expected
improvement; ``tpe``: ``TPESampler``, multivariate, constant liar; both seeded) over the categorical axes
that the calibration rows reach, each restricted to the options that run on every job of the axis (an option
declared-not-run on one of its jobs would stop every reading holding it; it is listed in not_run.csv
by the other designs):

* **Reach.** An axis is sampled when its one-at-a-time runs move a calibration row (the measured
  reach of :mod:`paper_repro.sweep.reach`, from the designed readings), or, when no one-at-a-time
  run measured it, when one of its jobs holds a calibration row.  The other axes stay literal: they
  cannot move the objective one at a time.
* **Warm start.** The designed readings' objective values (already computed by the sweep: no extra
  run) enter the study as completed trials (``study.add_trials``), on their options of the sampled
  axes; nothing hand-picked is enqueued.  Both are computed on the same calibration rows and the same
  (first-seed) rows as the study's own trials.
* **Pruning.** A sampled reading that an ``[[incompatible]]`` entry or a declared-not-run option stops
  on any sweep job is pruned before anything runs: told to the study as infeasible (constraint
  ``blocked`` > 0, ``Trial.set_constraint``; optuna's GP ignores PRUNED trials and proposed them
  again), with the value of a reading none of whose rows was measured, and never reported as a result.
  A sampled reading whose options the design (or an earlier trial) already holds is told its known
  value and runs nothing.
* **Runs.** A new reading runs the calibration rows' jobs only (the objective needs nothing else), and
  on a job where its projection is a designed reading's it reuses that run's rows (no run); the rest go
  through the sweep's engine: the same executor (dask) and the same content-keyed cache, in batches of
  the executor's worker count (TPE's ``constant_liar`` keeps a batch's trials apart; a GP proposal
  repeated inside a batch runs once, so GP may use fewer workers than there are).  The sweep's best
  reading, if it is one of these, is then run on every job (``run._prune``).  The value of a trial is
  :func:`paper_repro.sweep.holdout.objective` on the pre-registered calibration rows the sweep measures.

Why GP by default (measured, the committed 256-reading sweep's 233 distinct designed readings as warm
start, default budget, 1 worker, machine load 7-9 on 2 cores): TPE's proposals changed 5-9 of the 24
sampled axes at once (the one-at-a-time design tells it almost nothing about a non-literal option, so
its density ratio is the prior's) and its 8 new readings in 262 s (3 of them cache hits of an earlier
attempt) reached J 14.05-17.06; GP's proposals
are one- or two-axis moves from the designed best, cheap because they reuse the designed runs of the
jobs they do not change: 24 new readings (the whole budget) in 224 s, best new J 12.04664 against the
designed 12.04701 (the same rows reproduced, a smaller distance term).  On a small design (one-at-a-time over six AVIC /
event axes, 1-DOF Fig. 10 only, 19 warm-start trials, 12 new readings) TPE did better (J 3.02 against
the designed 6.07; GP 6.068): ``--optuna-sampler tpe`` keeps it.

Budget: ``readings`` NEW readings (pruned trials, repeats and warm-start trials do not count; at
most ``10 * readings`` asked trials in all) and ``seconds`` of wall time (checked between batches).
The result names the best new reading the study proposed (``best_new``), the best designed reading on the
same objective (``design_best``) and the study's best trial overall (which may be a warm-start, i.e.
designed, reading: ``warm_start``).  Under ``sweep --seeds N`` the study judges every trial, warm-start
ones included, on the first seed (the new readings run no further seeds); ``design_best`` is then the
like-with-like comparison, while the sweep's own objective of a designed reading is over its N seeds.
The study's readings enter the sweep with design tag ``optuna``; they are never candidates of the
held-out cross-validation (they were chosen with every calibration row in view).
"""
from __future__ import annotations

import time
import warnings

from core.errors import InvalidParameter
from paper_repro.sweep import engine, verdicts
from paper_repro.sweep import reach as reach_mod
from paper_repro.sweep.holdout import TIE_WEIGHT, label, objective

__all__ = ["search", "sampled_axes", "DEFAULT_READINGS", "DEFAULT_SECONDS", "DEFAULT_SAMPLER", "SAMPLERS"]

DEFAULT_READINGS = 24
DEFAULT_SECONDS = 240.0


def sampled_axes(space, reach=None, cal_jobs=None, cal_rows=()) -> list:
    """[(axis name, runnable options)] the study samples: axes with more than one option that runs on every
    one of their jobs, and that reach a calibration row (module docstring; ``reach`` None: every axis)."""
    measured = set() if reach is None or not len(reach) else set(reach.axis)
    moving = set()
    if reach is not None and len(reach):
        for c, b in cal_rows:
            moving |= set(reach_mod.axes_moving(reach, c, b))
    out = []
    for a in space.axes:
        opts = [o for o in a.options if all(a.runnable(o, j) for j in a.jobs)]  # declared-not-run: never sampled
        if len(opts) < 2:
            continue
        if reach is not None and not (a.name in moving
                                      or (a.name not in measured and set(a.jobs) & set(cal_jobs or ()))):
            continue
        out.append((a.name, opts))
    return out


def _warm_trials(space, axes, readings, values) -> tuple[list, dict]:
    """(FrozenTrials of the designed readings on the sampled axes, {params key: (J, reading id)}); a designed
    reading holding an option the study does not sample is left out; of several readings with the same
    sampled options, the one closest to the literal reading gives the value."""
    import optuna

    dists = {n: optuna.distributions.CategoricalDistribution(opts) for n, opts in axes}
    best = {}
    for r in sorted(readings, key=lambda r: (len(space.deviations(r)), r.rid)):
        if r.rid not in values:
            continue
        params = {n: r[n] for n, _ in axes}
        if any(params[n] not in opts for n, opts in axes):
            continue
        best.setdefault(tuple(params.items()), (values[r.rid], r.rid))
    trials = [optuna.trial.create_trial(params=dict(k), distributions=dists, value=float(j),
                                        user_attrs={"warm_start": rid},
                                        system_attrs={"constraints:blocked": -1.0})  # Trial.set_constraint's key
              for k, (j, rid) in best.items()]
    return trials, best


SAMPLERS = ("tpe", "gp")
DEFAULT_SAMPLER = "gp"  # measured better than tpe on the warm start (module docstring)


def _feasible(trial) -> bool:
    return all(v <= 0.0 for v in trial.constraints.values())


def _sampler(optuna, name: str, seed, readings):
    """``tpe``: TPESampler (multivariate, constant liar); ``gp``: GPSampler (Gaussian process, log EI,
    noise-free: the objective is deterministic).  Both read the trials' constraint ``blocked``
    (``Trial.set_constraint``: > 0 for a reading that is never run)."""
    if name == "tpe":
        return optuna.samplers.TPESampler(seed=int(seed), multivariate=True, constant_liar=True,
                                          n_startup_trials=max(4, int(readings) // 3))
    if name == "gp":
        with warnings.catch_warnings():  # deterministic_objective is experimental in the pinned optuna 5.1
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return optuna.samplers.GPSampler(seed=int(seed), n_startup_trials=max(4, int(readings) // 3),
                                             deterministic_objective=True)
    raise InvalidParameter("sampler", name, "one of " + ", ".join(SAMPLERS))


def _designed_runs(space, byrid, rows, jobs) -> dict:
    """{task key: result} of the designed runs on ``jobs``, rebuilt from their first-seed rows: a study
    reading whose projection on a job is a designed reading's reuses its rows (no run, as a cache hit would)."""
    out = {}
    if not len(rows):
        return out
    for (rid, job), g in rows[rows.job.isin(list(jobs))].groupby(["reading_id", "job"], sort=False):
        if rid not in byrid or (g.variant == "diverged").any():
            continue
        t = engine.Task(job, space.projection(byrid[rid], job))
        out.setdefault(t.key, {"job": job, "rows": [
            {"claim_id": c, "backend": b, "variant": v, "measured": None if m in ("", None) else float(m)}
            for c, b, v, m in zip(g.claim_id, g.backend, g.variant, g.measured)]})
    return out


def search(space, job_list, cache, executor, cal, claims, readings=DEFAULT_READINGS, seconds=DEFAULT_SECONDS,
           seed=0, robot=None, design=None, sampler=DEFAULT_SAMPLER) -> dict:
    """Run the study; ``design``: (designed readings, their claims_by_reading rows on the first seed) of the
    sweep (the warm start and the reach; None: a cold study over every axis and job).  Returns {readings:
    [new Reading], per_reading, results, values: {rid: J}, n_pruned, n_trials, n_repeats, n_warm, axes, jobs,
    best_new, study_best, design_best (the best warm-start trial), seconds, errors}."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    lit = space.literal()
    cal_rows, cal_jobs, warm, known, byrid = list(space.calibration), list(job_list), [], {}, {}
    axes = sampled_axes(space)
    if design is not None:
        d_readings, rows = design
        byrid = {r.rid: r for r in d_readings}
        here = set(zip(rows.claim_id, rows.backend))
        cal_rows = [k for k in space.calibration if k in here]
        cal_jobs = sorted({j for c, b, j in zip(rows.claim_id, rows.backend, rows.job) if (c, b) in set(cal_rows)}
                          & set(job_list)) or list(job_list)
        reach = reach_mod.measure_reach(space, d_readings, rows)
        axes = sampled_axes(space, reach, cal_jobs, cal_rows)
        warm, known = _warm_trials(space, axes, d_readings, objective(rows, claims, cal_rows))
    reuse = _designed_runs(space, byrid, rows, cal_jobs) if design is not None else {}
    study = optuna.create_study(direction="minimize", sampler=_sampler(optuna, sampler, seed, readings))
    missed = len(cal_rows) + TIE_WEIGHT  # the value of a reading none of whose rows was measured
    study.add_trials(warm)
    seen = {k: j for k, (j, _) in known.items()}
    t0 = time.perf_counter()
    out = {"sampler": sampler, "readings": [], "per_reading": {}, "results": {}, "values": {}, "n_pruned": 0,
           "n_trials": 0, "n_repeats": 0, "n_warm": len(warm), "axes": [n for n, _ in axes], "jobs": cal_jobs,
           "errors": []}
    batch = max(1, int(getattr(executor, "workers", 1) or 1))
    while (axes and len(out["readings"]) < readings and out["n_trials"] < 10 * readings
           and time.perf_counter() - t0 < seconds):
        trials, todo = [], []
        for _ in range(min(batch, readings - len(out["readings"]))):
            tr = study.ask()
            out["n_trials"] += 1
            params = {name: tr.suggest_categorical(name, opts) for name, opts in axes}
            r = lit.replace(**params)
            key = tuple(params.items())
            if any(space.not_run(r, j) for j in job_list):  # pruned: infeasible for the sampler, never run
                tr.set_constraint("blocked", 1.0)
                study.tell(tr, missed)
                out["n_pruned"] += 1
                continue
            if key in seen or any(key == k for _, _, k in trials):  # a repeat: the known value, no run
                if key in seen:
                    tr.set_constraint("blocked", -1.0)
                    study.tell(tr, seen[key])
                else:
                    study.tell(tr, state=optuna.trial.TrialState.PRUNED)  # its twin in this batch runs it
                out["n_repeats"] += 1
                continue
            per, _ = engine.plan_tasks(space, [r], cal_jobs)
            trials.append((tr, r, key))
            out["per_reading"].update(per)
            todo += [t for t in per[r.rid].values() if t.key not in reuse]  # a designed run is not run again
        if not trials:
            continue
        if todo:
            res, stats = engine.compute(todo, cache, executor, cal, False, robot)
            out["errors"] += stats["errors"]
            out["results"].update(res)
        for tr, r, key in trials:
            per = {r.rid: out["per_reading"][r.rid]}
            # all results (a diverged run's rows), and the designed runs' rows where the projection is one
            rows = verdicts.claims_by_reading(per, {**reuse, **out["results"]}, claims)
            # a reading whose rows are missing (diverged before any run of its job gave the row list): every row missed
            j = objective(rows, claims, cal_rows).get(r.rid, missed)
            tr.set_constraint("blocked", -1.0)
            study.tell(tr, j)
            seen[key] = j
            out["values"][r.rid] = j
            out["readings"].append(r)
    out["seconds"] = time.perf_counter() - t0
    new = min(((j, len(space.deviations(r)), r.rid, r) for r in out["readings"] for j in [out["values"][r.rid]]),
              default=None, key=lambda x: x[:3])
    out["best_new"] = None if new is None else {"reading_id": new[2], "objective": new[0],
                                                 "reading": label(space, new[3])}
    # the designed best on the study's own objective (first seed; the sweep's objective is over --seeds N)
    d = min(((j, len(space.deviations(byrid[rid])), rid) for j, rid in known.values()), default=None)
    out["design_best"] = None if d is None else {"reading_id": d[2], "objective": d[0],
                                                  "reading": label(space, byrid[d[2]])}
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE and _feasible(t)]
    if done:
        bt = min(done, key=lambda t: t.value)
        ws = bt.user_attrs.get("warm_start")
        rb = byrid[ws] if ws else lit.replace(**bt.params)
        out["study_best"] = {"objective": bt.value, "warm_start": bool(ws), "reading_id": rb.rid,
                             "reading": label(space, rb)}
    else:
        out["study_best"] = None
    return out

