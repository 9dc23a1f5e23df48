"""A search that sees interactions (issue 20 item 3): an optuna study on the calibration objective.

TPE (``optuna.samplers.TPESampler``, multivariate, seeded) over the categorical axes: every implemented
axis, its options restricted to those that run on every job of the axis (an option declared-not-run on
one of its jobs would stop every reading holding it; it is listed in not_run.csv by the other designs).
A sampled reading that an ``[[incompatible]]`` entry stops on any sweep job is *pruned* (told to the
study as pruned, never run); the first trial is the literal reading.
The others run through the sweep's engine: the same executor (dask) and
the same content-keyed cache, in batches of the executor's worker count (``constant_liar`` keeps a
batch's trials apart).  The value of a trial is the calibration objective of
:func:`paper_repro.sweep.holdout.objective` on the pre-registered calibration rows the sweep measures.

Budget: ``readings`` evaluated trials (pruned ones cost nothing and do not count; at most
``10 * readings`` trials in all) and ``seconds`` of wall time (checked between batches).  The study's
readings enter the sweep with design tag ``optuna``; they are never candidates of the held-out
cross-validation (they were chosen with every calibration row in view).
"""
from __future__ import annotations

import time

from paper_repro.sweep import engine, verdicts
from paper_repro.sweep.holdout import TIE_WEIGHT, objective

__all__ = ["search", "DEFAULT_READINGS", "DEFAULT_SECONDS"]

DEFAULT_READINGS = 24
DEFAULT_SECONDS = 240.0


def _axes(space) -> list:
    out = []
    for a in space.axes:
        opts = [o for o in a.options if all(a.runnable(o, j) for j in a.jobs)]  # declared-not-run: never sampled
        if len(opts) > 1:
            out.append((a.name, opts))
    return out


def search(space, job_list, cache, executor, cal, claims, readings=DEFAULT_READINGS, seconds=DEFAULT_SECONDS,
           seed=0, robot=None) -> dict:
    """Run the study; returns {readings: [Reading], per_reading, results, values: {rid: J}, n_pruned,
    n_trials, seconds, errors}."""
    import optuna


    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=int(seed), multivariate=True, constant_liar=True,
                                         n_startup_trials=max(4, int(readings) // 3))
    study = optuna.create_study(direction="minimize", sampler=sampler)
    axes = _axes(space)
    lit = space.literal()
    study.enqueue_trial({name: lit[name] for name, _ in axes})  # first trial: the literal reading (a cache hit)
    t0 = time.perf_counter()
    out = {"readings": [], "per_reading": {}, "results": {}, "values": {}, "n_pruned": 0, "n_trials": 0,
           "errors": []}
    seen = {}
    batch = max(1, int(getattr(executor, "workers", 1) or 1))
    while (len(out["readings"]) < readings and out["n_trials"] < 10 * readings
           and time.perf_counter() - t0 < seconds):
        trials, todo = [], []
        for _ in range(min(batch, readings - len(out["readings"]))):
            tr = study.ask()
            out["n_trials"] += 1
            r = lit.replace(**{name: tr.suggest_categorical(name, opts) for name, opts in axes})
            if any(space.not_run(r, j) for j in job_list):
                study.tell(tr, state=optuna.trial.TrialState.PRUNED)
                out["n_pruned"] += 1
                continue
            if r.rid in seen:  # a repeat: the known value, no run
                study.tell(tr, seen[r.rid])
                continue
            per, _ = engine.plan_tasks(space, [r], job_list)
            trials.append((tr, r, per))
            todo += list(per[r.rid].values())
        if not trials:
            continue
        res, stats = engine.compute(todo, cache, executor, cal, False, robot)
        out["errors"] += stats["errors"]
        out["results"].update(res)
        for tr, r, per in trials:
            rows = verdicts.claims_by_reading(per, out["results"], claims)  # all results: a diverged run's rows
            here = set(zip(rows.claim_id, rows.backend))
            # a reading whose rows are missing (diverged before any run of its job gave the row list): every row missed
            j = objective(rows, claims, [k for k in space.calibration if k in here]).get(
                r.rid, len(space.calibration) + TIE_WEIGHT)
            study.tell(tr, j)
            seen[r.rid] = j
            out["values"][r.rid] = j
            out["readings"].append(r)
            out["per_reading"].update(per)
    out["seconds"] = time.perf_counter() - t0
    return out
