"""Every figure of issue 25's Targets table from ONE run (``python -m paper_repro.bench --targets``).

In this one process, one after the other, so that every ratio's two sides come from the same
minute of the machine's load:

* the README example's loop per installed plant (:func:`backends.bench.bench_hybrid`): the
  reference plant's ``loop / (engine + controller)`` (target <= 1.1, the whole loop compiled)
  and each engine plant's (target <= 1.2);
* the adapter cost per plant (:func:`backends.bench.bench_adapter`): ``adapter / raw`` (<= 1.5);
* 20-seed ensembles (:func:`paper_repro.bench.bench_ensembles`): a 1-DOF job and a reference-plant
  job, the ensemble's wall time against 20 x one seed's (<= 0.6 on 2 cores);
* the warm reference-only ``run --jobs 2`` against ``run --jobs 1`` (:func:`run_ratio`), as
  subprocesses back to back: ``--jobs 1``, ``--jobs 2``, ``--jobs 1`` again, the ratio taken against
  the mean of the two ``--jobs 1`` runs (load drift shows as their spread), each with its wall
  time, its CPU time (user + sys, the run and every process it waited for) and the compilation
  seconds it printed (non-zero: the numba cache was not warm, so the ratio is not the warm one).

The 1-minute load average is printed at the start and the end: on a machine shared with other
work the ratios are indicative, and a ratio of parallel to serial wall time cannot be met when
no core is idle.
"""
from __future__ import annotations

import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import backends
from backends import bench as bb

__all__ = ["run_once", "run_ratio", "targets", "print_targets", "TARGETS"]

#: the issue's targets (what -> bound); "ratio" rows are met when measured <= bound
TARGETS = {"reference_loop": 1.1, "engine_loop": 1.2, "adapter_vs_raw": 1.5, "ensemble": 0.6, "run_jobs2_jobs1": 0.6}
_WALL = re.compile(r"wall time ([0-9.]+) s \(jobs=(\d+)\); numba compilation ([0-9.]+) s")


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_once(jobs: int, backend: str = "reference", timeout: float = 1800.0) -> dict:
    """One ``python -m paper_repro run --backend B --jobs J --out TMP`` in a subprocess: wall (measured here and as
    the run printed it), CPU (user + sys of the run and its workers), compilation seconds, load average before."""
    root = Path(__file__).resolve().parent.parent
    tmp = Path(tempfile.mkdtemp(prefix="hfpc-run-ratio-"))
    try:
        cmd = [sys.executable, "-m", "paper_repro", "run", "--backend", backend, "--jobs", str(jobs),
               "--out", str(tmp / "out")]
        load = os.getloadavg()[0]
        c0, a = _children_cpu(), time.perf_counter()
        p = subprocess.run(cmd, cwd=root, capture_output=True, text=True, timeout=timeout)
        wall, cpu = time.perf_counter() - a, _children_cpu() - c0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    m = _WALL.search(p.stdout)
    if p.returncode != 0 or m is None:
        tail = (p.stderr or p.stdout).strip().splitlines()[-5:]
        raise RuntimeError(f"{' '.join(cmd[1:])} exited {p.returncode}: " + " | ".join(tail))
    return {"jobs": jobs, "wall_s": wall, "run_wall_s": float(m.group(1)), "cpu_s": cpu,
            "compile_s": float(m.group(3)), "load_before": load}


def run_ratio(backend: str = "reference") -> dict:
    """``--jobs 1``, ``--jobs 2``, ``--jobs 1`` back to back; ratio = jobs-2 wall / mean of the two jobs-1 walls."""
    runs = [run_once(1, backend), run_once(2, backend), run_once(1, backend)]
    one = (runs[0]["wall_s"] + runs[2]["wall_s"]) / 2
    return {"runs": runs, "jobs1_s": one, "jobs2_s": runs[1]["wall_s"], "ratio": runs[1]["wall_s"] / one,
            "warm": all(r["compile_s"] == 0.0 for r in runs)}


def targets(names=None, n: int = 5000, T: float = 2.0, repeat: int = 3, seeds: int = 20, with_run: bool = True,
            ensembles=None) -> dict:
    """Every figure of the Targets table, measured now (``ensembles``: the ensemble benchmark to call, seeds -> rows;
    passed in by ``paper_repro.bench``)."""
    names = list(names or backends.available())
    res: dict = {"load_start": os.getloadavg(), "hybrid": {}, "adapter": {}}
    for nm in names:
        res["hybrid"][nm] = bb.bench_hybrid(nm, n, T, repeat)
    for nm in names:
        res["adapter"][nm] = bb.bench_adapter(nm, n)
    res["ensembles"] = ensembles(seeds) if ensembles is not None else []
    res["run"] = run_ratio() if with_run else None
    res["load_end"] = os.getloadavg()
    return res


def _row(what: str, figures: str, ratio: float, bound: float) -> str:
    return f"{what:64s} {figures:46s} {ratio:6.2f}  <= {bound:<4g} {'ok' if ratio <= bound else 'MISSED'}"


def print_targets(res: dict) -> None:
    """The Targets table: what, the measured figures, the ratio, the target, ok / MISSED."""
    la, lb = res["load_start"], res["load_end"]
    print(f"issue 25 targets, one run; load average (1/5/15 min) {la[0]:.1f}/{la[1]:.1f}/{la[2]:.1f} at the start, "
          f"{lb[0]:.1f}/{lb[1]:.1f}/{lb[2]:.1f} at the end; {os.cpu_count()} cores")
    print(f"{'what':64s} {'figures':46s} {'ratio':>6s}  target")
    for nm, r in res["hybrid"].items():
        what = f"{nm} loop / (engine + controller)" + (" [whole loop]" if nm == "reference" else "")
        figs = f"loop {r['loop_us']:.2f} us, engine {r['engine_us']:.2f}, ctrl {r['controller_us']:.2f}"
        print(_row(what, figs, r["ratio"], TARGETS["reference_loop" if nm == "reference" else "engine_loop"]))
    for nm, r in res["adapter"].items():
        print(_row(f"{nm} adapter / raw", f"adapter {r['adapter_us']:.2f} us, raw {r['raw_us']:.2f} us",
                   r["adapter_vs_raw"], TARGETS["adapter_vs_raw"]))
    for e in res["ensembles"]:
        print(_row(f"ensemble / ({e['seeds']} x 1 seed): {e['job']} [{e['lanes']}]",
                   f"ensemble {e['ensemble_s']:.3f} s, 1 seed {e['single_s']:.4f} s", e["ratio"],
                   TARGETS["ensemble"]))
    rr = res.get("run")
    if rr:
        a, b, c = rr["runs"]
        figs = f"jobs2 {b['wall_s']:.1f} s, jobs1 {a['wall_s']:.1f}/{c['wall_s']:.1f} s"
        print(_row("warm reference-only run --jobs 2 / --jobs 1", figs, rr["ratio"], TARGETS["run_jobs2_jobs1"]))
        for r in rr["runs"]:
            print(f"    run --jobs {r['jobs']}: wall {r['wall_s']:.1f} s (printed {r['run_wall_s']:.1f} s), "
                  f"CPU user+sys {r['cpu_s']:.1f} s, numba compilation {r['compile_s']:.1f} s, "
                  f"load before {r['load_before']:.1f}")
        if not rr["warm"]:
            print("    (a run compiled kernels: the numba cache was not warm, so this is not the warm ratio)")
