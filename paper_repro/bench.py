"""``python -m paper_repro.bench [--figure F ...] [--backend B ...] [--json FILE] [--no-startup]``.

Runs the reproduction's jobs one after the other in this process (as ``run --jobs 1``
does) and reports, per job: wall time, time spent writing its traces, simulated steps
(``core.runner.run_closed_loop`` and ``run_force_1d``) and steps per second; then the
totals, the trace-writing share of the run (target <= 5 %) and, unless
``--no-startup``, the start-up of ``python -m paper_repro list`` (median of 3 fresh
processes) and the slowest imports of ``-X importtime``.  Traces go to a temporary
folder that is removed afterwards; nothing under ``results/`` is touched.  Numbers
from a loaded machine are indicative only.
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from backends.reference import force1d
from core import runner
from core._io import write_json
from paper_repro import calibration, scenarios
from paper_repro.measure import evaluate, trace_file, write_trace
from paper_repro.pipeline import plan
from paper_repro.scenarios.context import RunContext

__all__ = ["bench_jobs", "startup", "main"]

TARGETS = {"trace_share_pct": 5.0, "run_reference_jobs1_s": 12.0, "run_all_jobs2_s": 15.0}


def bench_jobs(figures=None, backend_names=None) -> list[dict]:
    cal = calibration.load()
    out = []
    tmp = Path(tempfile.mkdtemp(prefix="paper_repro-bench-"))
    try:
        for mod, be, part in plan(figures, backend_names):
            s0 = runner.STATS["steps"], force1d.STATS["steps"]
            t0 = time.perf_counter()
            res = scenarios.registry()[mod].run(be, part, RunContext(cal=cal))
            t1 = time.perf_counter()
            stored = {name: write_trace(df, tmp / trace_file(name)) for name, df in res.traces.items()}
            t2 = time.perf_counter()
            for m in res.measurements:
                evaluate(stored[m.trace], m)
            t3 = time.perf_counter()
            steps6 = runner.STATS["steps"] - s0[0]
            steps1 = force1d.STATS["steps"] - s0[1]
            out.append({"job": f"{mod}/{be}/{part}", "seconds": t3 - t0, "simulate_s": t1 - t0,
                        "trace_write_s": t2 - t1, "measure_s": t3 - t2, "steps_6dof": steps6, "steps_1dof": steps1,
                        "steps_per_s": (steps6 + steps1) / (t1 - t0) if t1 > t0 else 0.0,
                        "trace_bytes": sum(f.stat().st_size for f in tmp.iterdir())})
            for f in tmp.iterdir():
                f.unlink()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def startup(repeat: int = 3) -> dict:
    """Median wall time of ``python -m paper_repro list`` and the slowest imports of one run of it."""
    cwd = Path(__file__).resolve().parent.parent
    times = []
    for _ in range(repeat):
        a = time.perf_counter()
        subprocess.run([sys.executable, "-m", "paper_repro", "list"], cwd=cwd, check=True, capture_output=True)
        times.append(time.perf_counter() - a)
    p = subprocess.run([sys.executable, "-X", "importtime", "-m", "paper_repro", "list"], cwd=cwd, check=True,
                       capture_output=True, text=True)
    rows = []
    for line in p.stderr.splitlines():
        parts = line.split("|")
        if len(parts) == 3 and parts[1].strip().isdigit():
            rows.append((int(parts[1]), parts[2].rstrip()))
    top = sorted(rows, reverse=True)[:12]
    times.sort()
    return {"list_s": times[len(times) // 2], "list_runs_s": times,
            "slowest_imports_cumulative_us": [[us, name] for us, name in top],
            "imported": {m: any(n.strip() == m for _, n in rows) for m in ("torch", "mujoco", "pybullet", "dartpy")}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m paper_repro.bench")
    ap.add_argument("--figure", action="append", help="figure id (repeatable; default: all)")
    ap.add_argument("--backend", action="append", help="backend name (repeatable; default: all installed)")
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--no-startup", action="store_true", help="skip the start-up measurement")
    args = ap.parse_args(argv)
    a = time.perf_counter()
    jobs = bench_jobs(args.figure, args.backend)
    wall = time.perf_counter() - a
    print(f"{'job':34s} {'wall s':>7s} {'sim s':>7s} {'trace s':>8s} {'steps':>8s} {'steps/s':>9s} {'trace kB':>9s}")
    for j in jobs:
        print(f"{j['job']:34s} {j['seconds']:7.2f} {j['simulate_s']:7.2f} {j['trace_write_s']:8.3f} "
              f"{j['steps_6dof'] + j['steps_1dof']:8d} {j['steps_per_s']:9.0f} {j['trace_bytes'] / 1e3:9.0f}")
    tw = sum(j["trace_write_s"] for j in jobs)
    share = 100.0 * tw / wall if wall > 0 else 0.0
    size = sum(j["trace_bytes"] for j in jobs)
    print(f"total {wall:.1f} s for {len(jobs)} jobs (serial, in-process); trace writing {tw:.2f} s = {share:.1f} % "
          f"(target <= {TARGETS['trace_share_pct']:g} %); traces {size / 1e6:.1f} MB")
    res = {"jobs": jobs, "wall_s": wall, "trace_write_s": tw, "trace_share_pct": share, "trace_bytes": size,
           "targets": TARGETS, "note": "a shared, loaded machine unless stated"}
    if not args.no_startup:
        st = startup()
        res["startup"] = st
        print(f"start-up: python -m paper_repro list {st['list_s']:.2f} s (median of 3); imported at start-up: "
              + ", ".join(f"{m}={'yes' if v else 'no'}" for m, v in st["imported"].items()))
        for us, name in st["slowest_imports_cumulative_us"][:8]:
            print(f"  {us / 1e3:8.1f} ms  {name.strip()}")
    if args.json:
        write_json(args.json, res)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
