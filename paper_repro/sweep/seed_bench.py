"""``python -m paper_repro.sweep.seed_bench [--seeds N] [--jobs J ...]``: what a seed ensemble costs per sweep task.

For each job, under the literal reading: the N seeds run as N separate tasks (``engine.run_task``, every
sub-run computed) and as one task (``engine.run_seeds``, the seed-independent sub-runs once,
:mod:`paper_repro.shared_runs`), after one untimed warm-up run.  Prints the CPU seconds of each (process
time: less sensitive than wall time to a loaded machine) and their ratio, from one run; the rows of both
are compared (bitwise, ``conclusion.latency`` aside: it is wall-clock).
"""
from __future__ import annotations

import argparse
import time

from paper_repro import calibration
from paper_repro.sweep import engine
from paper_repro.sweep.space import load_space

JOBS = ("fig10/force1d", "fig10/reference", "grinding/reference")
WALL_CLOCK = {"conclusion.latency"}


def _rows(res):
    return [(r["claim_id"], r["measured"]) for r in res["rows"] if r["claim_id"] not in WALL_CLOCK]


def bench(job: str, n: int, cal, space) -> dict:
    items = space.projection(space.literal(), job).items
    engine.run_task(job, items, cal)  # warm-up (kernels loaded, tasks built)
    c = time.process_time()
    alone = {s: engine.run_task(job, items, cal, seed=s) for s in range(n)}
    c_alone = time.process_time() - c
    c = time.process_time()
    grouped = engine.run_seeds(job, items, cal, None, tuple(range(n)))
    c_grouped = time.process_time() - c
    same = all(_rows(alone[s]) == _rows(grouped[s]) for s in range(n))
    return {"job": job, "seeds": n, "separate_cpu_s": c_alone, "grouped_cpu_s": c_grouped,
            "ratio": c_grouped / c_alone, "bitwise": same}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m paper_repro.sweep.seed_bench", description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--jobs", nargs="+", default=list(JOBS))
    a = ap.parse_args(argv)
    cal, space = calibration.load(), load_space()
    for job in a.jobs:
        r = bench(job, a.seeds, cal, space)
        print(f"{r['job']:20s} {r['seeds']} seeds: separate {r['separate_cpu_s']:.2f} s CPU, one task "
              f"{r['grouped_cpu_s']:.2f} s CPU, ratio {r['ratio']:.2f}, rows bitwise: {r['bitwise']}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
