"""The ``sweep`` sub-command of ``python -m paper_repro`` (the parser block and its handler).

Every option is used or refused: ``--axes`` with ``--design default`` and an empty ``--backend`` are
refused; ``--out`` must be a folder (checked before any run); the design size and a time estimate
are printed before any run, and a design above the declared caps is refused unless ``--force``
(``paper_repro.sweep.run.MAX_READINGS``/``MAX_RUNS``).  Ctrl-C or SIGTERM stops with one line: the
runs finished so far are in the cache, and the same command resumes.
"""
from __future__ import annotations

import sys

from core.errors import HfpcError, InvalidParameter
from paper_repro import robot_options
from paper_repro._cli_checks import REPO_RESULTS, CliError, positive_int, sigterm_as_interrupt
from paper_repro.diff import diff_sweeps, failures, summary_line, table
from paper_repro.executor import WORKER_TIMEOUT
from paper_repro.sweep.search import DEFAULT_SAMPLER, SAMPLERS

__all__ = ["add_parser", "main"]


def _list(text: str | None) -> list[str] | None:
    if text is None:
        return None
    return [x.strip() for x in text.split(",") if x.strip()]


def add_parser(sub) -> None:
    s = sub.add_parser("sweep", help="sweep the declared reconstruction space (paper_repro/space.toml) on dask")
    s.add_argument("--design", default="default", choices=("default", "oat", "factorial", "random"),
                   help="default = oat over every axis + the AVIC factorial (takes no --axes)")
    s.add_argument("--axes", help="comma-separated axes (oat: only these; factorial: these; random: sample these)")
    s.add_argument("--n", type=int, default=20, help="readings of the random design")
    s.add_argument("--seed", type=int, default=0, help="seed of the random design (an integer >= 0)")
    s.add_argument("--seeds", type=positive_int("--seeds"), default=1, metavar="N",
                   help="run every stochastic job of every reading under the first N seeds of the declared seed set "
                        "(paper_repro/seeds.py); a reading's verdict is the verdict over its seeds (default: 1)")
    s.add_argument("--backend", default="force1d,reference", help="plants, comma-separated: force1d, reference")
    s.add_argument("--jobs", type=int, default=2, help="LocalCluster worker processes (no --scheduler)")
    s.add_argument("--scheduler", help="address of a running dask scheduler, e.g. tcp://host:8786")
    s.add_argument("--worker-timeout", type=float, default=WORKER_TIMEOUT, metavar="S",
                   help=f"seconds to wait for a dask worker (at the start, or when every worker has left); "
                        f"default {WORKER_TIMEOUT:g}")
    s.add_argument("--serial", action="store_true", help="run in this process, no dask (debugging)")
    s.add_argument("--out", default="/tmp/sweep-results", help="output folder (the sweep writes OUT/sweep/)")
    s.add_argument("--force", action="store_true", help="run a design above the caps, and replace a sweep folder "
                   "holding readings this design does not have")
    s.add_argument("--exploratory", action="store_true",
                   help="allow a results/ folder with uncommitted space.toml / calibration_set.toml (marked)")
    s.add_argument("--fig10-only", action="store_true", help="skip the literal-only jobs (Figs. 3, 5, 7, 8-9, 15-18)")
    s.add_argument("--optuna-readings", type=int, default=None, metavar="N",
                   help="new readings the optuna study may run on the calibration objective (default design: 24; "
                   "other designs: 0 = no study)")
    s.add_argument("--optuna-seconds", type=float, default=240.0, metavar="S", help="wall-time budget of the study")
    s.add_argument("--optuna-sampler", choices=SAMPLERS, default=DEFAULT_SAMPLER,
                   help=f"the study's sampler: tpe (TPESampler) or gp (GPSampler); default {DEFAULT_SAMPLER} "
                   "(paper_repro/sweep/search.py says why)")
    s.add_argument("--quiet", action="store_true")
    s.add_argument("--robot", metavar="PATH", help="sweep on your own arm (a URDF; as `run --robot`): "
                   "the Figs. 8-9, press and grinding jobs on the reference plant; the others are skipped and listed")
    s.add_argument("--tool-frame", metavar="NAME", help="the tool frame of --robot")
    s.add_argument("--task-scale", type=float, metavar="S",
                   help="task placement scale on --robot (default: reach ratio)")
    robot_options.add_arguments(s)  # --lock, --lock-outside-chain, --regularise-inertia, --tool-rpy, --robot-profile
    s.add_argument("--check", action="store_true", help="after the sweep, compare claims_by_reading.csv and "
                   "robust.csv with the baseline's row by row (python -m paper_repro diff --sweep); exit 1 on a change")
    s.add_argument("--baseline", default=None, help="folder holding the baseline sweep/ for --check (default: the "
                   "repository's results)")
    s.set_defaults(func=main)


def _baseline_copy(a):
    """The baseline sweep tables, copied before the sweep runs (it may replace them)."""
    import shutil
    import tempfile
    from pathlib import Path

    src = Path(a.baseline) if a.baseline else REPO_RESULTS
    src = src / "sweep" if (src / "sweep").is_dir() else src
    from paper_repro.sweep import tables  # why: pandas loads only for --check, not for `--help`

    if not tables.exists(src, "robust") or not tables.exists(src, "claims_by_reading"):
        raise CliError(f"--check needs a baseline sweep: {str(src)!r} holds no robust.csv / claims_by_reading.csv")
    dst = Path(tempfile.mkdtemp(prefix="hfpc-sweep-baseline-")) / "sweep"
    dst.mkdir()
    for name in ("claims_by_reading", "robust"):
        p = tables.path_of(src, name)
        shutil.copy2(p, dst / p.name)
    return dst.parent, str(src)


def main(a) -> int:
    # why: `python -m paper_repro --help` builds this parser; the sweep (dask, numba) loads only to run
    from paper_repro.sweep.run import PLANTS, run_sweep

    try:
        robot = None
        plants = _list(a.backend)
        if not plants:
            raise InvalidParameter("backend", a.backend, "one or more of " + ", ".join(PLANTS) + " (comma-separated)")
        if a.axes is not None and not _list(a.axes):
            raise InvalidParameter("axes", a.axes, "comma-separated axis names of paper_repro/space.toml")
        if a.robot is not None or a.tool_frame is not None or a.task_scale is not None or robot_options.given(a):

            if a.robot is None or a.tool_frame is None:
                raise CliError("--robot PATH and --tool-frame NAME go together (--task-scale needs both)")
            robot = robot_options.load_from_args(a)
            print(f"robot: {robot.label()}; {robot.placement_text()}")
        sigterm_as_interrupt()
        base = _baseline_copy(a) if getattr(a, "check", False) else None
        meta = run_sweep(a.out, design=a.design, axes=_list(a.axes), n=a.n, seed=a.seed, seeds=a.seeds,
                         plants=tuple(plants), jobs=a.jobs, scheduler=a.scheduler,
                         executor="serial" if a.serial else "dask", exploratory=a.exploratory,
                         progress=not a.quiet, with_literal_only=not a.fig10_only, robot=robot,
                         optuna_readings=(24 if a.design == "default" else 0) if a.optuna_readings is None
                         else a.optuna_readings, optuna_seconds=a.optuna_seconds,
                         optuna_sampler=a.optuna_sampler, force=a.force,
                         worker_timeout=a.worker_timeout, announce=print)
    except KeyboardInterrupt:
        print(f"interrupted: {a.out}/sweep/ is unchanged; the runs finished so far are cached in {a.out}/sweep/cache/ "
              "and the same command resumes from them", file=sys.stderr)
        return 130
    except HfpcError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for w, why in sorted(meta.get("refused_workers", {}).items()):
        print(f"refused dask worker {w}: {why}")
    for job, why in meta.get("skipped_on_robot", []):
        print(f"skipped on this robot: {job}: {why}")
    pre = meta["preregistration"]
    print(f"wrote {a.out}/sweep/ : {meta['n_readings']} readings, {meta['tasks']} runs "
          f"({meta['cached']} cached), {meta['workers']} worker(s), {meta['seconds_total']:.1f} s"
          + (" [EXPLORATORY]" if meta["exploratory"] else ""))
    print(f"space.toml blob {pre['space_toml']['blob']}, calibration_set.toml blob {pre['calibration_set']['blob']}")
    print(f"best reading {meta['best']}: {meta['best_deviations'] or 'literal'}")
    srch = meta.get("search", {})
    if srch.get("optuna"):
        o, db = srch["optuna"], srch.get("design_best") or {}
        sb = o.get("study_best") or {}
        print(f"optuna: {o['n_evaluated']} new readings ({o['n_pruned']} pruned, {o.get('n_warm', 0)} warm-start) in "
              f"{o['seconds']:.0f} s, best new {(o['best'] or {}).get('objective')} vs one-at-a-time/factorial best "
              f"{db.get('objective')}" + (" (the study's best trial is a warm-start, designed reading)"
                                          if sb.get("warm_start") else ""))
    for job, rid, err in meta["errors"]:
        print(f"ERROR in {job} under reading {rid}:\n{err}", file=sys.stderr)
    if meta["errors"]:
        return 2
    if base is not None:
        import shutil

        changes = diff_sweeps(base[0], a.out)
        shutil.rmtree(base[0], ignore_errors=True)
        for line in table(changes):
            print(line)
        print(summary_line(changes, base[1], a.out))
        return 1 if failures(changes) else 0
    return 0
