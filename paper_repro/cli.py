"""``python -m paper_repro {run,list,report,calibrate}``.

``run`` replaces its ``--out`` folder (default ``results/``) atomically.  It refuses to replace a
folder holding results of jobs it would not run (a ``--figure``/``--backend`` subset, or fewer
installed plants than the folder covers) unless ``--force`` is given: write subsets elsewhere.
``--check`` compares the fresh verdicts with a baseline (default: the repository's committed
``results/claims.csv``, read before the run) and fails on any change, in either direction.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from core.errors import HfpcError
from paper_repro import _cli_checks as chk
from paper_repro import (
    robot_options,  # --lock, --lock-outside-chain, --regularise-inertia, --tool-rpy, --robot-profile
    scenarios,
)
from paper_repro._cli_checks import positive_int, positive_jobs
from paper_repro.diff import SEED_KEY, failures, seed_count
from paper_repro.diff import main as _diff
from paper_repro.profiles import add_parser as _add_profiles  # issue 9: the engine-profile table
from paper_repro.profiles import expand, parse_profiles  # --profile (issue 9): ENGINE@PROFILE plants
from paper_repro.registry import load_claims
from paper_repro.seeds import SeedSet
from paper_repro.sweep.cli import add_parser as _add_sweep  # issue 8: the reconstruction sweep

__all__ = ["main"]


def _err(msg) -> int:
    print(f"error: {msg}", file=sys.stderr)
    return 2


def _run(a) -> int:
    if a.reading is not None:  # issue 8 item 10: the whole run under one sweep reading ('' is refused there)
        return _run_reading(a)
    # why: heavy (numba kernels, pinocchio), loaded by this command only: `--help` stays fast
    from paper_repro import calibration

    # why: heavy (numba kernels, pinocchio), loaded by this command only: `--help` stays fast
    from paper_repro.pipeline import plan, run_all

    try:
        explicit = a.out is not None
        out = chk.check_out_dir(a.out if explicit else "results")
        requested = chk.check_backends(a.backend)
        robot = _robot(a)  # --robot/--tool-frame: your own arm (paper_repro/robot_task.py); None otherwise
        requested, notes = expand(requested, parse_profiles(a.profile) if a.profile else None)
        for n in notes:
            print(f"note: {n}")
        todo = plan(a.figure, requested, robot)
        empty = chk.zero_job_plants(requested, todo)
        if empty:
            raise chk.CliError(f"no job runs on the requested plant(s) {', '.join(empty)} for the selected figures "
                               f"({', '.join(a.figure or ['all'])})")
        if not todo:
            raise chk.CliError("the selection plans no job" + (" that runs on another arm (the skipped jobs are "
                                                               "listed above)" if robot else ""))
        if not explicit and not a.force and chk.would_shrink(out, todo, a.seeds):
            # the default run never destroys the committed results: it writes a folder of its own
            out = chk.check_out_dir(str(chk.OWN_RESULTS))
            print(f"note: this run does not recompute everything {chk.REPO_RESULTS.name}/ holds (a base install, "
                  f"a subset or fewer seeds); writing {out}/ instead and comparing it with the committed results")
        chk.refuse_shrinking(out, todo, a.force, a.seeds)
        committed = chk.REPO_RESULTS / "claims.csv"
        compare = chk.read_claims_csv(committed) if committed.is_file() else None  # read now: may be replaced
        baseline = None
        if a.check:
            bpath = Path(a.baseline) if a.baseline else chk.REPO_RESULTS / "claims.csv"
            if not bpath.is_file():
                raise chk.CliError(f"--check needs a baseline claims.csv; {str(bpath)!r} does not exist "
                                   "(give one with --baseline)")
            baseline = chk.read_claims_csv(bpath)  # read now: the run may replace it
        calibration.load()  # schema check of data/calibration.json, before any job
        stale = calibration.verify()
    except HfpcError as exc:  # bad --figure / --backend / --out / calibration.json: say why, no traceback
        return _err(exc)
    for conv, why in stale.items():
        print(f"WARNING: {calibration.CAL_FILE} is stale for the {conv!r} convention: {why}", file=sys.stderr)
    chk.sigterm_as_interrupt()

    if a.seeds > 1:  # which jobs repeat (declared seed streams) and which run once

        sto = [j for j in todo if scenarios.registry()[j[0]].seeds]
        print(f"seeds: {len(sto)} stochastic job(s) x {a.seeds} seeds; {len(todo) - len(sto)} deterministic job(s) "
              "run once")

    try:
        s = run_all(out, a.figure, requested, a.jobs, progress=not a.quiet, robot=robot,
                    baseline=None if robot is not None else (baseline if baseline is not None else compare),
                    baseline_name=str(a.baseline or committed),
                    seedset=None if a.seeds == 1 else SeedSet(a.seeds), force=a.force)
    except KeyboardInterrupt:
        print("interrupted: nothing written (the temporary folder was removed)", file=sys.stderr)
        return 130
    except HfpcError as exc:
        return _err(exc)
    chk.make_world_readable(out)
    print(f"wrote {out}/ : {s['counts']}")
    for e in s["errors"]:
        print("ERROR in", e[0], "\n", e[1], file=sys.stderr)
    if s.get("compared_with"):
        print(s["compared_with"]["line"] + (f" (listed in {out / 'CHANGES.csv'})" if s["changes"] else ""))
    print(f"wall time {s['wall']:.1f} s (jobs={a.jobs}); numba compilation {s.get('compile', 0.0):.1f} s "
          "(summed over the jobs; 0 when every kernel came from the cache)")
    print(f"next: read {out / 'REPORT.md'} (verdicts and causes); every number is in {out / 'claims.csv'}")
    if s["errors"]:
        return 2
    if a.check:
        return _check(a, out, s, requested, todo, baseline, stale)
    return 0


def _robot(a):
    """The --robot block: a RobotSpec (validated, nothing simulated) or None; prints what is skipped."""
    if a.robot is None and a.tool_frame is None and a.task_scale is None and not robot_options.given(a):
        return None
    if a.robot is None or a.tool_frame is None:
        raise chk.CliError("--robot PATH and --tool-frame NAME go together (--task-scale, --lock, "
                           "--regularise-inertia and --robot-profile need both)")
    if a.check:
        raise chk.CliError("--check compares with the project arm's verdicts; it does not apply to --robot")
    if a.out in (None, "results") or Path(a.out).resolve() == chk.REPO_RESULTS.resolve():
        raise chk.CliError("a --robot run does not write results/ (the project arm's results): pass --out DIR")
    # why: heavy (numba kernels, pinocchio), loaded by this command only: `--help` stays fast
    from paper_repro.pipeline import robot_skipped

    spec = robot_options.load_from_args(a)
    print(f"robot: {spec.label()}; {spec.placement_text()}")
    for job, why in robot_skipped(a.figure, chk.check_backends(a.backend), spec):
        print(f"skipped on this robot: {job}: {why}")
    return spec


def _run_reading(a) -> int:
    """``run --reading ID|best|literal [--sweep DIR]``: --out defaults to results/best; results/ itself is refused."""
    # why: heavy (numba kernels, pinocchio), loaded by this command only: `--help` stays fast
    from paper_repro.sweep.best_run import run_reading

    try:
        out = chk.check_out_dir("results/best" if a.out in (None, "results") else a.out)
        if out.resolve() == chk.REPO_RESULTS.resolve():
            raise chk.CliError("--reading writes a run under one sweep reading; it never replaces the literal "
                               "results/ (give another --out; the default is results/best)")
        if a.check:
            raise chk.CliError("--check compares with the literal run's verdicts; it does not apply to --reading")
        if a.robot or a.tool_frame or a.task_scale is not None:
            raise chk.CliError("--reading runs the project arm under one sweep reading; --robot/--tool-frame/"
                               "--task-scale do not combine with it here (use python -m paper_repro sweep --robot "
                               "for readings on your arm)")
        if out.is_dir() and any(out.iterdir()) and not (out / "reading.json").is_file() and not a.force:
            raise chk.CliError(f"--out {str(out)!r} is a non-empty folder that is not a --reading run (no "
                               "reading.json); it would be replaced whole: give another --out, or --force")
        requested = chk.check_backends(a.backend)
        if a.profile:  # --profile is honoured under a reading too (ENGINE@PROFILE plants); a typo is refused
            requested, notes = expand(requested, parse_profiles(a.profile))
            for n in notes:
                print(f"note: {n}")
        chk.sigterm_as_interrupt()
        s = run_reading(out, a.reading, a.sweep, a.figure, requested, a.jobs, progress=not a.quiet, force=a.force)
    except KeyboardInterrupt:
        print("interrupted: nothing written (the temporary folder was removed)", file=sys.stderr)
        return 130
    except HfpcError as exc:
        return _err(exc)
    chk.make_world_readable(out)
    info = s["reading"]
    print(f"wrote {out}/ under reading {info['reading_id']} ({info['deviations'] or 'literal'}): {s['counts']}")
    for r in info["applicability"]:
        if not r["applied"]:
            print(f"NOT APPLIED: {r['axis']}={r['option']} on {r['job']}: {r['reason']}", file=sys.stderr)
    for e in s["errors"]:
        print("ERROR in", e[0], "\n", e[1], file=sys.stderr)
    return 2 if s["errors"] else 0


def held_to_expect(rows, baseline) -> list[dict]:
    """The ``rows`` that the ``expect`` column judges: ``expect`` records the baseline's verdicts, over its
    seeds when it ran ``run --seeds N``; a row this run judged on another seed count is held to the
    baseline's first-seed verdict instead (the diff compares those, :mod:`paper_repro.diff`), not to a
    verdict over seeds this run did not run."""
    first = {(r["claim_id"], r["backend"], r.get("variant", "")): r for r in (baseline or [])}

    def comparable(r):
        b = first.get((r["claim_id"], r["backend"], r.get("variant", "")))
        return b is None or seed_count(b) == seed_count(r) or not b.get("first_seed_verdict")

    return [r for r in rows if comparable(r)]


def _check(a, out, s, requested, todo, baseline, stale) -> int:
    rows = chk.read_claims_csv(out / "claims.csv")
    fails = []
    for r in held_to_expect(s["unexpected"], baseline):
        fails.append(f"{r['claim_id']} on {r['backend']}: expected {r['expected']}, got {r['verdict']} "
                     f"(measured {r['measured']}, paper {r['paper_value']})")
    fails += [f"requested plant {b} produced no row" for b in chk.missing_plants(requested, rows)]
    fails += [f"{c}: registered simulable claim of a scenario that ran, but no row"
              for c in chk.missing_claim_rows(rows, todo)]
    fails += [_check_line(c) for c in failures(s["changes"])]  # paper_repro diff against the baseline
    fails += [f"calibration.json is stale ({conv})" for conv in stale]
    for f in fails:
        print(f"CHECK FAILED: {f}", file=sys.stderr)
    if fails:
        print(f"{len(fails)} check failure(s) against {a.baseline or chk.REPO_RESULTS / 'claims.csv'}",
              file=sys.stderr)
        return 1
    seeds = [c for c in s["changes"] if c.what == "provenance" and c.key == SEED_KEY]
    print("check passed: same rows, " + ("first-seed verdicts" if seeds else "verdicts") + " and values (within "
          f"the regression tolerance) as {a.baseline or chk.REPO_RESULTS / 'claims.csv'}"
          + "".join(f" (baseline ran {c.a} seed(s), this run {c.b}: {c.detail})" for c in seeds))
    return 0


def _check_line(c) -> str:
    """One --check failure from a ``paper_repro.diff.Change`` (claim/plant/variant key)."""
    cid, _, rest = c.key.partition("/")
    be, _, var = rest.partition("/")
    where = f"{cid} on {be} ({var or 'primary'})"
    if c.what == "verdict":
        return f"{where}: verdict {c.a} in the baseline, now {c.b} ({c.detail})"
    if c.what == "only-in-a":
        return f"{where}: in the baseline, but this run produced no row"
    if c.what == "only-in-b":
        return f"{where}: a row this run produced that the baseline lacks ({c.b})"
    return f"{where}: {c.what} changed beyond the regression tolerance: {c.detail}"


def _list(a) -> int:
    # why: heavy (numba kernels, pinocchio), loaded by this command only: `--help` stays fast
    from paper_repro.pipeline import plan

    for c in load_claims():
        print(f"{c.claim_id:40s} {c.kind:14s} {c.scenario:10s} {c.backends:13s} paper={c.paper_value:g} {c.unit}"
              f"  tol={c.tolerance}  role={c.role}  expect={c.expect}")
    print("\njobs:", ", ".join("/".join(j) for j in plan()))
    return 0


def _report(a) -> int:
    # why: heavy (numba kernels, pinocchio), loaded by this command only: `--help` stays fast
    from paper_repro import report

    try:
        out = chk.check_report_dir(a.out)
        report.rewrite(out)
    except (HfpcError, OSError, ValueError, KeyError) as exc:
        return _err(exc)
    print(f"rewrote {out}/REPORT.md")
    return 0


def _calibrate(a) -> int:
    # why: heavy (numba kernels, pinocchio), loaded by this command only: `--help` stays fast
    from paper_repro import calibration

    t0 = time.perf_counter()
    n = 1
    for v in calibration.GRID.values():
        n *= len(v)
    n *= len(calibration.CONVENTIONS)
    bar = None
    if not a.quiet:
        from tqdm import tqdm

        bar = tqdm(total=n, desc="calibrate", unit="point")
    try:
        cal = calibration.calibrate(progress=(lambda: bar.update(1)) if bar else None)
    finally:
        if bar:
            bar.close()
    if a.dry_run:
        try:
            old = calibration.load()
        except HfpcError as exc:
            print(f"the cached file is unusable: {exc}", file=sys.stderr)
            return 1
        same = old["conventions"] == cal["conventions"]
        print("recomputed calibration", "matches" if same else "DIFFERS FROM", "the cached file")
        return 0 if same else 1
    calibration.save(cal)
    print(f"wrote {calibration.CAL_FILE} in {time.perf_counter() - t0:.1f} s")
    for k, v in cal["conventions"].items():
        print(k, v)
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m paper_repro", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run the reproduction and write the results folder",
                       description="Run the reproduction and replace --out atomically. A subset run (--figure, "
                                   "--backend, or fewer installed plants) refuses to replace a folder holding "
                                   "results of jobs it does not run, unless --force: write it to another --out. "
                                   "After the run, read OUT/REPORT.md.")
    r.add_argument("--figure", nargs="+", action="extend",
                   help="figure ids, repeatable (fig3 fig5 fig7 fig8 fig9 fig10 fig15...)")
    r.add_argument("--backend", nargs="+", action="extend",
                   help="6-DOF backends, repeatable (default: every installed one); an unknown or "
                        "uninstalled one is an error")
    r.add_argument("--out", default=None,
                   help="results folder to write (default: results, or results-run/ when this run cannot recompute "
                        "everything results/ holds); replaced atomically when the run ends. An explicit --out "
                        "holding results of jobs this run does not run is refused unless --force")
    r.add_argument("--force", action="store_true",
                   help="replace --out even if it holds results of plants/figures this run does not run")
    r.add_argument("--jobs", type=_jobs, default=1, help="worker processes, an integer >= 1 (default: 1)")
    r.add_argument("--seeds", type=positive_int("--seeds"), default=1, metavar="N",
                   help="run every stochastic job under the first N seeds of the declared seed set "
                        "(paper_repro/seeds.py); verdicts over seeds: reproduced >= 90 %%, deviates <= 10 %%, "
                        "fragile otherwise; traces of the first seed only, every seed's values in seeds.csv "
                        "(default: 1)")
    r.add_argument("--check", action="store_true",
                   help="exit 1 if any verdict differs from the baseline (either direction), a requested plant "
                        "or a registered simulable claim produced no row, or a claim expected to reproduce "
                        "does not")
    r.add_argument("--baseline", default=None,
                   help="claims.csv to compare with under --check (default: the repository's results/claims.csv)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--robot", metavar="PATH", help="run on your own arm (a URDF): Figs. 8-9, the Fig. 10 "
                   "press and grinding, home poses by IK; the other figures are skipped and listed (docs/ROBOT.md)")
    r.add_argument("--tool-frame", metavar="NAME", help="the tool frame of --robot (e.g. tool0)")
    r.add_argument("--task-scale", type=float, metavar="S", help="scale of the task placement on --robot "
                   "(default: the ratio of the robot's reach to the project arm's)")
    robot_options.add_arguments(r)
    r.add_argument("--reading", help="run every scenario under one sweep reading: a reading id of the sweep's "
                                     "readings.csv, 'best' (the calibrated best reading) or 'literal'; --out "
                                     "defaults to results/best")  # issue 8 item 10
    r.add_argument("--sweep", default=str(Path(__file__).resolve().parents[1] / "results"),
                   help="folder holding the sweep output (SWEEP/sweep/meta.json, readings.csv) for --reading "
                        "(default: the repository's results)")
    r.add_argument("--profile", nargs="+", action="extend", metavar="NAME[,NAME]",
                   help="engine profiles to run the 6-DOF plants under: normalised (default), native, defaults "
                        "(docs/BACKENDS.md); each engine runs once per profile as ENGINE@PROFILE; the reference "
                        "plant has only normalised")
    sub.add_parser("list", help="list the claims and the jobs")
    rp = sub.add_parser("report", help="rewrite REPORT.md from an existing results folder")
    rp.add_argument("--out", default="results", help="existing results folder (default: results)")
    c = sub.add_parser("calibrate", help="recompute data/calibration.json")
    c.add_argument("--dry-run", action="store_true", help="recompute and compare, do not write")
    c.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_sweep(sub)
    _add_profiles(sub)
    d = sub.add_parser("diff", help="compare two results folders row by row (exit 1 when anything differs)")
    d.add_argument("a")
    d.add_argument("b")
    d.add_argument("--csv", metavar="FILE")
    d.add_argument("--sweep", action="store_true", help="compare the sweep tables (claims_by_reading, robust)")
    a = p.parse_args(argv)
    if a.cmd == "diff":
        return _diff([a.a, a.b, *(["--csv", a.csv] if a.csv else []), *(["--sweep"] if a.sweep else [])])
    if a.cmd in ("sweep", "profiles"):
        return a.func(a)
    return {"run": _run, "list": _list, "report": _report, "calibrate": _calibrate}[a.cmd](a)


def _jobs(text):
    return positive_jobs(text)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
