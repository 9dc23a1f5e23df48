"""Sweep benchmark: ``python -m paper_repro.sweep.bench [--readings N] [--default-out DIR]``.

Prints readings per minute of the 1-DOF Fig. 10 job on a LocalCluster with 1 and with 2
worker processes (fresh caches, numba warmed first), their ratio (target >= 1.8 on two
free cores), the default sweep's wall time (from ``DIR/sweep/meta.json`` of a finished
default sweep, if given), and the estimated wall time of a 200-reading random design on 2
workers: the distinct runs that design needs (its readings projected on each job, as the
engine computes them) times the measured mean run time of each job (from the default
sweep's cache, else from this benchmark), divided by 2 workers times the measured
parallel efficiency.  Timings on a shared machine are noisy: read them as such.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from paper_repro import calibration
from paper_repro.sweep import engine
from paper_repro.sweep.executor import DaskExecutor
from paper_repro.sweep.run import design_readings
from paper_repro.sweep.space import load_space

__all__ = ["main"]


def _rate(n_workers: int, tasks, cal) -> tuple[float, float]:
    ex = DaskExecutor(jobs=n_workers)
    try:
        ex.prepare(_worker_ready)  # worker start-up (imports, numba cache loads) is not part of the rate
        with tempfile.TemporaryDirectory(prefix="sweep-bench-") as d:
            t0 = time.perf_counter()
            _, stats = engine.compute(tasks, Path(d), ex, cal, progress=False)
            wall = time.perf_counter() - t0
    finally:
        ex.close()
    if stats["errors"]:
        raise RuntimeError(stats["errors"][0][2])
    return 60.0 * len(tasks) / wall, wall


def _worker_ready() -> None:
    engine.warm(["fig10/force1d"])


def _job_costs(default_out: Path | None) -> dict:
    costs: dict = {}
    if default_out is None:
        return costs
    for p in (default_out / "sweep" / "cache").glob("*/*/*.json"):
        res = json.loads(p.read_text())
        costs.setdefault(res.get("job"), []).append(float(res["seconds"]))
    return {j: sum(v) / len(v) for j, v in costs.items() if j}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m paper_repro.sweep.bench", description=__doc__)
    ap.add_argument("--readings", type=int, default=8, help="readings of the 1-DOF job per measurement")
    ap.add_argument("--default-out", type=Path, help="folder of a finished default sweep (for its wall time)")
    a = ap.parse_args(argv)
    space = load_space()
    cal = calibration.load()
    job = "fig10/force1d"
    # full-length runs only (readings that diverge stop early and would inflate the rate)
    axes = ("event_shape", "avic_eta", "target_inertia", "avic_start", "avic_input", "fig10_sensor", "fig10_servo",
            "xd_entry", "contact_clamp")
    rs = [r for _, r in design_readings(space, "factorial", axes=list(axes[:4]))]
    per, _ = engine.plan_tasks(space, rs, [job])
    tasks = list({t.key: t for d in per.values() for t in d.values()}.values())[:a.readings]
    engine.warm([job])
    print("sweep benchmark (shared machine: timings are noisy)")
    r1, w1 = _rate(1, tasks, cal)
    r2, w2 = _rate(2, tasks, cal)
    print(f"  {job}: {len(tasks)} readings; 1 worker {r1:.1f} readings/min ({w1:.1f} s), "
          f"2 workers {r2:.1f} readings/min ({w2:.1f} s); ratio {r2 / r1:.2f} (target >= 1.8)")
    meta = None
    if a.default_out and (a.default_out / "sweep" / "meta.json").exists():
        meta = json.loads((a.default_out / "sweep" / "meta.json").read_text())
        fresh = [h for h in meta.get("history", [meta]) if h["cached"] == 0] or [meta]
        h = fresh[-1]
        print(f"  default sweep (from scratch): {h['n_readings']} readings, {h['tasks']} runs, {h['workers']} workers, "
              f"wall {h['seconds_total']:.0f} s ({h['seconds_total'] / 60:.1f} min)"
              + ("" if h["cached"] == 0 else " [resumed run: no from-scratch timing recorded]"))
    costs = _job_costs(a.default_out)
    now = w1 / len(tasks)  # seconds per 1-DOF run on one worker, measured just now
    if job in costs:  # rescale the sweep's measured run times to the machine's load of this benchmark
        scale = now / costs[job]
        print(f"  run times of the default sweep rescaled by {scale:.2f} (its 1-DOF run: {costs[job]:.1f} s, "
              f"now {now:.1f} s)")
        costs = {j: c * scale for j, c in costs.items()}
    costs.setdefault(job, now)
    rand = [r for _, r in design_readings(space, "random", n=200, seed=0)]
    jobs = engine.jobs_for(("force1d", "reference"))
    per, _ = engine.plan_tasks(space, rand, jobs)
    distinct: dict = {}
    for d in per.values():
        for t in d.values():
            distinct.setdefault(t.job, set()).add(t.key)
    eff = min(1.0, (r2 / r1) / 2.0)
    serial = 0.0
    for j, keys in sorted(distinct.items()):
        c = costs.get(j)
        if c is None:
            print(f"  {j}: {len(keys)} runs, no measured run time (run a default sweep and pass --default-out)")
            continue
        serial += len(keys) * c
        print(f"  {j}: {len(keys)} distinct runs x {c:.1f} s")
    print(f"  200-reading random design, 2 workers: about {serial / (2 * eff) / 60:.1f} min "
          f"(serial {serial / 60:.1f} min, parallel efficiency {eff:.2f} as measured above)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
