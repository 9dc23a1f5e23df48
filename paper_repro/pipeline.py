"""Run the scenarios (on an executor), write traces, evaluate claims, swap the results folder in atomically.

Everything a run writes goes into a temporary folder next to ``out`` that replaces
``out`` whole once the run is complete (``core._io.staged``: locked against a second writer,
refusing to drop entries it did not write unless ``force``): no file needs an atomic write
of its own, and an interrupted run leaves the previous ``out`` untouched."""
from __future__ import annotations

import contextlib
import difflib
import math
import time
import traceback
from pathlib import Path

import backends
from core import compile_time
from core._io import staged
from core.errors import InvalidParameter
from paper_repro import calibration, ensemble, manifest, precompile, report, scenarios, seeds, shared_runs, trace_store
from paper_repro import figures as figmod
from paper_repro.executor import Executor, make_executor
from paper_repro.manifest import stride_of
from paper_repro.measure import evaluate, trace_file
from paper_repro.registry import load_claims
from paper_repro.robot_plan import for_scenario, on_robot, preflight, skipped, write_robot_outputs
from paper_repro.scenarios.context import RunContext
from paper_repro.verdict import judge, tolerance_text

__all__ = ["plan", "run_all", "claim_rows", "coverage_errors", "figure_ids"]


def backends6(requested=None) -> list[str]:
    av = backends.available()
    return [b for b in av if requested is None or b in requested] + [  # ENGINE@PROFILE plants (--profile)
        b for b in requested or () if "@" in b and b.partition("@")[0] in av]


def figure_ids() -> list[str]:
    """Every figure id a scenario declares (``fig10a``-``fig10d`` select ``fig10``)."""
    return sorted({f for spec in scenarios.registry().values() for f in spec.figures})


def plan(figures=None, backend_names=None, robot=None) -> list[tuple[str, str, str]]:
    """Jobs ``(scenario, backend, part)``, slowest first.  ``robot`` (a ``--robot`` run): only the jobs
    that run on another arm (each scenario's ``@SUITE.add(robot=...)``); :func:`robot_skipped` says which not
    and why."""
    figs = None if not figures else {f.lower().rstrip("abcd") if f.lower().startswith("fig10") else f.lower()
                                     for f in figures}
    if figs is not None:
        known = figure_ids()
        for f in sorted(figs - set(known)):
            close = difflib.get_close_matches(f, known, n=1)
            hint = f"did you mean {close[0]!r}?" if close else ""
            raise InvalidParameter("figure", f, "one of " + ", ".join(known) + " (fig10a-d select fig10)", hint)
    b6 = backends6(backend_names)
    reg = scenarios.registry()
    out = []
    for name, spec in reg.items():
        if figs is not None and not (set(spec.figures) & figs):
            continue
        for be, part in spec.jobs(b6):
            if robot is not None and not on_robot(name, be, part, robot):
                continue
            out.append((name, be, part))
    out.sort(key=lambda j: -reg[j[0]].cost_of(j[2]))  # slowest first (stable: registry order otherwise)
    return out


def robot_skipped(figures=None, backend_names=None, robot=True) -> list[tuple[str, str]]:
    """[(job, why)] of the planned jobs a ``--robot`` run skips (printed by the CLI, listed in REPORT.md)."""
    return skipped(plan(figures, backend_names), plan(figures, backend_names, robot=robot), robot)


def _worker(args):
    """One job.  ``args``: (module, backend, part, trace folder, calibration, robot, ctx of a sweep reading or
    None, [reading id], [a paper_repro.seeds.Draw]).  A draw other than the first seed's writes no trace: its
    values are computed on the trace as the run would store it (``trace_store.as_stored``)."""
    # extra: (ctx,) of a sweep reading (run --reading; None: the main run's), then optionally the reading id
    mod, be, part, tracedir, cal, robot, *extra = args
    draw = next((e for e in extra if isinstance(e, seeds.Draw)), seeds.FIRST)
    extra = [e for e in extra if not isinstance(e, seeds.Draw)]
    reading = extra[1] if len(extra) > 1 else "literal"
    extra = [x for x in extra[:1] if x is not None]
    compile_time.install()  # numba compilation seconds of this job (issue 21 item 2: run prints the total)
    c0 = compile_time.seconds()
    t0 = time.perf_counter()
    try:
        ctx = extra[0] if extra else RunContext(cal=cal, robot=for_scenario(robot, mod))  # its placement group
        if draw.index:
            ctx = ctx.replace(seeds=draw.context_seeds())
        seeds.reset_consumed()
        spec = scenarios.registry()[mod]
        res = spec.run(be, part, ctx)
        used = seeds.consumed()
        if set(used) - set(spec.seeds):
            raise RuntimeError(f"scenario {mod!r} consumed the seed stream(s) {sorted(set(used) - set(spec.seeds))} "
                               f"that it does not declare (@SUITE.add(seeds=...): {spec.seeds})")
        if draw.index:  # only the first seed's traces are stored
            stored = {name: trace_store.as_stored(df, stride_of(name, mod)) for name, df in res.traces.items()}
        else:
            meta = trace_store.provenance(mod, be, part, ctx, reading)
            stored = {name: trace_store.write(df, Path(tracedir) / trace_file(name), meta, stride_of(name, mod))
                      for name, df in res.traces.items()}
        rows = []
        for m in res.measurements:
            rows.append({"m": m, "value": evaluate(stored[m.trace], m)})
        info = {**res.info, "seed_streams": list(used)}
        return {"job": (mod, be, part), "rows": rows, "info": info, "error": None,
                "seconds": time.perf_counter() - t0, "compile_seconds": compile_time.seconds() - c0, "draw": draw}
    except Exception:  # noqa: BLE001 - reported, makes the run fail
        return {"job": (mod, be, part), "rows": [], "info": {}, "error": traceback.format_exc(),
                "seconds": time.perf_counter() - t0, "compile_seconds": compile_time.seconds() - c0, "draw": draw}


def _worker_seeds(group):
    """Several seeds of one job (``run --seeds N``), one :func:`_worker` each, in this process: the sub-runs
    that draw from no seed stream are computed once for them (:mod:`paper_repro.shared_runs`)."""
    with shared_runs.scope():
        return [_worker(args) for args in group]


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    return repr(float(v))


def claim_rows(results: list[dict], claims=None, robot=None) -> list[dict]:
    """One row per (claim, measurement).  ``robot`` (a ``--robot`` run): every verdict is labelled
    ``other-robot:<verdict>`` and ``expected`` is ``other-robot`` (the paper's values are for its own arm)."""
    claims = load_claims() if claims is None else claims
    by_id: dict = {}
    for res in results:
        for r in res["rows"]:
            if r["m"].claim_id:
                by_id.setdefault(r["m"].claim_id, []).append(r)
    out = []
    for c in claims:
        ms = by_id.get(c.claim_id, [])
        base = {"claim_id": c.claim_id, "source": c.source, "quantity": c.quantity, "paper_value": _fmt(c.paper_value),
                "unit": c.unit, "tolerance": tolerance_text(c), "kind": c.kind, "role": c.role}
        if not ms:
            if c.simulable and c.scenario != "none":
                continue  # scenario not run in this (partial) run
            out.append({**base, "backend": "none", "variant": "", "measured": "", "verdict": "not-simulable",
                        "expected": c.expected("none"), "trace": "", "signal": "", "recipe": "", "note": c.note})
            continue
        for r in ms:
            m = r["m"]
            v = judge(c, r["value"])
            exp = c.expected(m.backend) if m.variant == "primary" else "info"
            # calibration only on the plant it was fitted on (calibration.PLANT); a validation elsewhere
            role = c.role if m.backend == calibration.PLANT else "validate"
            if role in ("calibrate", "calibrate-derived") and exp not in ("info",):
                exp = "info"
            if robot is not None:  # the paper's values are for its own arm
                v, exp = (v if v == "not-simulable" else f"other-robot:{v}"), "other-robot"
            out.append({**base, "role": role, "backend": m.backend, "variant": m.variant, "measured": _fmt(r["value"]),
                        "verdict": v, "expected": exp, "trace": f"traces/{trace_file(m.trace)}",
                        "signal": ";".join(m.signals), "recipe": m.recipe(), "note": c.note})
    if robot is not None:  # the registry's notes describe the project arm's results
        for row in out:
            row.update(robot_urdf=robot.urdf, tool_frame=robot.tool_frame, robot_dof=robot.dof,
                       note=f"[note on the project arm's results] {row['note']}" if row["note"] else "")
    return out


def coverage_errors(results: list[dict], claims=None) -> list[dict]:
    """Pseudo-results (``error`` set) for claims the scenarios did not measure as they declared.

    * a simulable claim of claims.csv that no registered scenario declares;
    * a simulable claim declared by a scenario whose jobs all ran without error, with no measurement
      (and no reason in a job's ``info["not_measured"]``);
    * a claim measured by a scenario that does not declare it.

    The pipeline appends them to the job results, so the run fails like a failing
    job: ``python -m paper_repro run`` prints them and exits 2, and REPORT.md lists
    them under ERRORS.
    """
    claims = load_claims() if claims is None else claims
    reg = scenarios.registry()
    simulable = {c.claim_id for c in claims if c.simulable}
    declared = {cid for spec in reg.values() for cid in spec.claims}
    measured: dict[str, set] = {}
    failed: set[str] = set()
    for res in results:
        mod = res["job"][0]
        if mod not in reg:
            continue
        if res["error"]:
            failed.add(mod)
        measured.setdefault(mod, set()).update(r["m"].claim_id for r in res["rows"] if r["m"].claim_id)
        # a scenario may say why it did not measure a claim on a plant (Result.info["not_measured"]:
        # {claim_id: reason}, e.g. the curved face under native contact); such a claim is accounted for
        measured[mod].update(c for c in (res.get("info") or {}).get("not_measured", {}) if c in reg[mod].claims)
    out = []

    def err(mod, what, ids):
        out.append({"job": ("claims", mod, what), "rows": [], "info": {}, "seconds": 0.0,
                    "error": f"{what}: " + ", ".join(sorted(ids))})

    if simulable - declared:
        err("*", "simulable claims no registered scenario declares", simulable - declared)
    for mod, ids in sorted(measured.items()):
        if ids - reg[mod].claims:
            err(mod, f"claims measured but not declared by scenario {mod!r}", ids - reg[mod].claims)
        if mod not in failed and (reg[mod].claims & simulable) - ids:
            err(mod, f"declared simulable claims with no measurement from scenario {mod!r}",
                (reg[mod].claims & simulable) - ids)
    return out


def run_all(out: Path, figures=None, backend_names=None, jobs: int = 1, progress=True,
            executor: str | Executor = "process", address: str | None = None, robot=None, planned=None,
            reading: str = "literal", baseline=None, baseline_name: str = "",
            seedset: seeds.SeedSet | None = None, force: bool = False) -> dict:
    """Run the planned jobs and write ``out``.

    ``executor``: ``"process"`` (a spawn process pool of ``jobs`` workers; in this
    process when ``jobs == 1``), ``"serial"``, ``"dask"`` (a LocalCluster of ``jobs``
    workers, or the scheduler at ``address``; the workers write the traces, so a
    remote cluster needs ``out``'s folder on a shared file system), or an
    :class:`~paper_repro.executor.Executor` (left open).  The numbers do not depend on it.
    ``planned``: jobs ``(module, backend, part, ctx)`` to run instead of ``plan(figures, backend_names)``
    (``python -m paper_repro run --reading``: each job's ctx under a sweep reading); ``reading``: its id, in
    every trace's provenance.  Before the swap the folder is checked against the scenarios' manifest
    (``paper_repro.manifest``): a missing promised output fails the run (``MissingOutput``).
    ``seedset`` (``run --seeds N``): every stochastic job runs under each of its N seeds
    (:mod:`paper_repro.ensemble`); the traces are the first seed's, every seed's values go to seeds.csv.
    Top-level entries of ``out`` this run does not write (other commands' sets: ``sweep/``, ``best/``,
    ``profiles/``, ...) are carried into the new folder; ``force`` drops them.  ``out`` is locked against a
    second writer meanwhile (``core._io.OutputLocked``).
    """
    out = Path(out)
    t_start = time.perf_counter()
    cal = calibration.load()
    if robot is not None and planned is not None:
        raise ValueError("run_all: robot= and planned= (a sweep reading's jobs) do not combine")
    todo = plan(figures, backend_names, robot) if planned is None else list(planned)
    skipped = []
    if robot is not None:  # every home pose solved (and every target checked for reach) before any job
        robot = preflight(robot, {j[0] for j in todo})
        skipped = robot_skipped(figures, backend_names, robot)
    own = not isinstance(executor, Executor)
    ex = make_executor(executor, jobs, address) if own else executor
    closing = contextlib.closing(ex) if own else contextlib.nullcontext()  # open until the figures are drawn
    with staged(out, force=force, what="paper_repro run") as st, closing:  # locked; swapped in whole by commit()
        tmp = st.path
        (tmp / "traces").mkdir()
        (tmp / "figures").mkdir()
        helper = precompile.start(todo) if ex.jobs == 1 else None  # the 1-DOF kernels on the idle core
        # each job with its seeds (run --seeds N), in groups that share their seed-independent sub-runs
        groups = [[(mod, be, part, str(tmp / "traces"), cal, robot, (ctx or [None])[0], reading, d)
                   for (mod, be, part, *ctx), d in g]
                  for g in ensemble.seed_groups(todo, seedset, scenarios.registry(), ex.jobs)]
        try:
            results = [r for rs in ex.map(_worker_seeds, groups, progress="paper_repro" if progress else None)
                       for r in rs]
        finally:
            precompile.finish(helper)
        seed_results = [r for r in results if r["draw"].index]
        results = [r for r in results if not r["draw"].index]
        results += [{**r, "job": ("seeds", f"{r['job'][0]}/{r['job'][1]}/{r['job'][2]}", f"seed {r['draw'].index}")}
                    for r in seed_results if r["error"]]  # a failing seed fails the run
        results.sort(key=lambda r: r["job"])
        trace_store.delta_pass(tmp / "traces", [b for b in backends.registered() if b != "reference"])
        rows = ensemble.apply(claim_rows(results, robot=robot), results, [r for r in seed_results if not r["error"]])
        (tmp / "seeds.csv").write_text(report._csv(ensemble.seed_table(results, seed_results), ensemble.SEED_COLUMNS))
        results += coverage_errors(results)
        figmod.make_all(tmp, rows, executor=ex)  # on the run's workers when it has several
        wall = time.perf_counter() - t_start
        summary = report.write_all(tmp, rows, results, cal, wall, ex.jobs, baseline, baseline_name)
        if robot is not None:
            write_robot_outputs(tmp, rows, robot, skipped)
        summary["skipped"] = skipped
        summary["compile"] = sum(r.get("compile_seconds", 0.0) for r in results)
        if not summary["errors"]:  # a failed job already fails the run; its outputs are not promised
            manifest.require(tmp)
        if not force:  # what other commands wrote here (sweep/, best/, profiles/, ...) is kept, not deleted
            st.carry = tuple(n.rstrip("/") for n in st.lost())
        st.commit()  # swap the finished folder in (never leaves a half-written results/)
    summary["wall"] = time.perf_counter() - t_start
    return summary
