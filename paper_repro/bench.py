"""``python -m paper_repro.bench [--figure F ...] [--backend B ...] [--json FILE] [--no-startup] [--seeds N]
[--targets] [--run-ratio]``.

``--targets`` prints every figure of issue 25's Targets table from this one run, with the ratios
(:mod:`paper_repro.bench_targets`: the loop ratios and adapter/raw of every plant, the 20-seed
ensembles, the warm reference-only ``run --jobs 2`` / ``--jobs 1`` in subprocesses back to back).
``--run-ratio`` prints only the last of these.

First, per seeded job (a 1-DOF AVIC job and a reference-plant grinding loop), the wall time of
``--seeds`` N seeds run as one ensemble (``backends.reference.ensemble``: lanes of one
``prange`` call for the 1-DOF loop, threads over the compiled whole loop for the reference
plant) against N x the wall time of one seed (target ratio <= 0.6 on 2 cores).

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
import dataclasses
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import backends
from backends.bench import readme_setup
from backends.reference import force1d
from backends.reference.ensemble import default_workers, idle_workers, run_ensemble, run_force_1d_ensemble
from backends.reference.force1d import EnvironmentEvent, ForcePlant1D, SensorModel, run_force_1d
from core import runner
from core._io import write_json
from core.force.controllers import make_force_controller
from core.force.params import ContactParams
from core.plant_models import SensorParams
from core.runner import run_closed_loop
from paper_repro import bench_targets, calibration, scenarios
from paper_repro.measure import evaluate, trace_file, write_trace
from paper_repro.pipeline import plan
from paper_repro.scenarios.context import RunContext

__all__ = ["bench_jobs", "bench_ensembles", "startup", "main"]

TARGETS = {"trace_share_pct": 5.0, "run_reference_jobs1_s": 12.0, "run_all_jobs2_s": 15.0, "ensemble_ratio": 0.6}


def _force1d_job(T: float = 2.0):
    """A seeded 1-DOF job: the Fig. 10 stiffness step (AVIC, 0.2 ms, sensor noise, resolution, delay)."""
    dt = 2e-4
    plant = ForcePlant1D(contact=ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055),
                         events=(EnvironmentEvent(T / 2, 0.0, k_e=5500.0),),
                         sensor=SensorModel(noise_std=0.05, resolution=0.05, delay_steps=1, seed=0))
    return (lambda: make_force_controller("avic", dt)), plant, 15.0, T, dt


def _reference_job(T: float):
    """A seeded reference-plant job: the README grinding loop with the sensor's seed as the lane's seed."""
    def one(seed):
        plant, ctrl, q0, dist, _ = readme_setup("reference")
        plant.close()
        plant = backends.make("reference", dt=1e-3, contact=plant.contact,
                              sensor=SensorParams(noise_std=0.02, resolution=0.05, delay_steps=1, seed=seed))
        return run_closed_loop(plant, ctrl, T, q0, disturbances=dist)
    return one


def bench_ensembles(n: int = 20, T1: float = 2.0, T6: float = 2.0, workers: int | None = None) -> list[dict]:
    """Per seeded job: wall time of N seeds as one ensemble call against N x one seed's wall time."""
    seeds = list(range(n))
    out = []
    make, plant, fd, T, dt = _force1d_job(T1)
    run_force_1d_ensemble(make(), plant, fd, T, dt, seeds[:2], parallel=True)  # compilation / cache load, both
    run_force_1d_ensemble(make(), plant, fd, T, dt, seeds[:2], parallel=False)
    run_force_1d(make(), plant, fd, T, dt)
    a = time.perf_counter()
    run_force_1d(make(), dataclasses.replace(plant, sensor=dataclasses.replace(plant.sensor, seed=1)), fd, T, dt)
    single = time.perf_counter() - a
    auto = "default: prange" if idle_workers() > 1 else "default: serial"  # the API's choice now (idle cores)
    for mode, kw in (("prange", {"parallel": True}), ("serial lanes", {"parallel": False}), (auto, {})):
        a = time.perf_counter()
        run_force_1d_ensemble(make(), plant, fd, T, dt, seeds, **kw)
        ens = time.perf_counter() - a
        out.append({"job": f"force1d AVIC {T:g} s", "lanes": mode, "seeds": n, "single_s": single, "ensemble_s": ens,
                    "ratio": ens / (n * single)})
    one = _reference_job(T6)
    one(0)  # compilation / cache load
    a = time.perf_counter()
    one(1)
    single = time.perf_counter() - a
    ws = [default_workers() if workers is None else workers]
    if workers is None and idle_workers() != ws[0]:
        ws.append(idle_workers())  # the API's default on this machine now
    for w in ws:
        a = time.perf_counter()
        run_ensemble(one, seeds, workers=w)
        ens = time.perf_counter() - a
        out.append({"job": f"reference README loop {T6:g} s", "lanes": f"{w} thread{'s' if w > 1 else ''}",
                    "seeds": n, "single_s": single, "ensemble_s": ens, "ratio": ens / (n * single)})
    return out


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
    ap.add_argument("--seeds", type=int, default=20, help="lanes of the ensemble benchmark (default 20)")
    ap.add_argument("--ensembles-only", action="store_true", help="only the N-seed ensemble table")
    ap.add_argument("--targets", action="store_true",
                    help="every figure of issue 25's Targets table from this one run (includes --run-ratio)")
    ap.add_argument("--run-ratio", action="store_true",
                    help="only the warm reference-only run --jobs 2 / --jobs 1 (subprocesses, back to back)")
    args = ap.parse_args(argv)
    res = {"targets": TARGETS, "note": "a shared, loaded machine unless stated"}
    if args.targets or args.run_ratio:
        if args.run_ratio:
            t = {"load_start": os.getloadavg(), "hybrid": {}, "adapter": {}, "ensembles": [],
                 "run": bench_targets.run_ratio()}
            t["load_end"] = os.getloadavg()
        else:
            t = bench_targets.targets(args.backend, seeds=args.seeds, ensembles=bench_ensembles)
        bench_targets.print_targets(t)
        if args.json:
            write_json(args.json, {**res, "targets": bench_targets.TARGETS, "measured": t})
            print(f"wrote {args.json}")
        return 0
    ens = bench_ensembles(args.seeds)
    res["ensembles"] = ens
    print(f"{'seeded job':30s} {'lanes':>13s} {'seeds':>5s} {'1 seed s':>9s} {'ensemble s':>11s} {'ens/(N x 1)':>12s}"
          f"  target <= {TARGETS['ensemble_ratio']:g}")
    for e in ens:
        print(f"{e['job']:30s} {e['lanes']:>13s} {e['seeds']:5d} {e['single_s']:9.3f} {e['ensemble_s']:11.3f} "
              f"{e['ratio']:12.2f}  {'ok' if e['ratio'] <= TARGETS['ensemble_ratio'] else 'MISSED'}")
    if args.ensembles_only:
        if args.json:
            write_json(args.json, res)
            print(f"wrote {args.json}")
        return 0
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
    res.update({"jobs": jobs, "wall_s": wall, "trace_write_s": tw, "trace_share_pct": share, "trace_bytes": size})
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
