"""Compile on a second core while a ``--jobs 1`` run starts (issue 21 item 2).

A cold ``run --jobs 1`` compiles every numba kernel family in turn, in the one process that
runs the jobs: first the 6-DOF family (the fused hybrid step, the plant step, the whole-loop
kernel: the slowest jobs run first), later the 1-DOF loop (``run_force_1d``: one kernel with
every built-in force law).  :func:`start` launches ONE helper process that runs a tiny
``run_force_1d`` per family member while the main process works on the 6-DOF jobs, so the two
families compile on two cores; numba's on-disk cache hands the result to the main process.
Warm (the kernel's cache index exists), no helper is started.

Races: numba writes each cache file to a temporary name and renames it, so two processes
compiling one kernel at once cost a duplicate compilation, never a corrupt cache; the helper
compiles only what the main process needs later.  A failing helper changes nothing but time
(its output is discarded); it is never waited for longer than :data:`WAIT_S` at the end.
"""
from __future__ import annotations

import os
import subprocess
import sys

from backends.reference.force1d import ForcePlant1D, SensorModel, run_force_1d
from backends.reference.force1d_kernel import run_loop
from core.force.controllers import make_force_controller
from core.force.params import ContactParams

__all__ = ["start", "finish", "warm_force1d", "WAIT_S"]

WAIT_S = 5.0


def warm_force1d() -> None:
    """Compile (or load) the 1-DOF loop kernel: one short run per built-in law family."""
    plant = ForcePlant1D(contact=ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055),
                         sensor=SensorModel(noise_std=0.05, resolution=0.05, delay_steps=1, seed=0))
    for kind in ("basic", "aic", "avic"):
        run_force_1d(make_force_controller(kind, 1e-3), plant, 15.0, 0.005, 1e-3)


def _cached() -> bool:
    """The 1-DOF loop kernel has an on-disk cache index (compiled before; a stale one is recompiled as usual)."""
    try:
        return os.path.exists(run_loop._cache._cache_file._index_path)
    except AttributeError:  # another numba's internals: assume cold
        return False


def start(todo) -> subprocess.Popen | None:
    """The helper process when the planned jobs include 1-DOF ones (``todo``: (module, backend, part, ...)) and
    the 1-DOF kernel is not in the cache yet (a warm run starts no process)."""
    if os.environ.get("HFPC_NO_PRECOMPILE") or not any(j[1] == "force1d" for j in todo) or _cached():
        return None
    try:
        return subprocess.Popen([sys.executable, "-c", "from paper_repro.precompile import warm_force1d; "
                                 "warm_force1d()"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except OSError:
        return None


def finish(proc: subprocess.Popen | None) -> None:
    """Reap the helper (terminated if it is still running after :data:`WAIT_S`)."""
    if proc is None:
        return
    try:
        proc.wait(timeout=WAIT_S)
    except subprocess.TimeoutExpired:
        proc.terminate()
        proc.wait()
