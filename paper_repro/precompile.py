"""Compile on a second core while a ``--jobs 1`` run starts (issue 21 item 2).

A cold ``run --jobs 1`` compiles every numba kernel family in turn, in the one process that runs
the jobs.  Measured on a fresh ``NUMBA_CACHE_DIR`` (reference plant only, load 0.5-3): 94 s of
compilation in a 129 s run, of it the whole-loop kernel of the first force law (basic) 61 s, which
compiles the shared stages on the way (the model terms in ``measure`` 18 s, ``command`` 8 s, the joint
laws' ``joint_dispatch`` 10 s, the plant step 7 s), then 9-10 s for each further law's own copy
(aic, avic), 7 s for the plant's contact kinematics, and the 1-DOF loop.

:func:`start` launches ONE helper process (``python -c 'paper_repro.precompile.warm(...)'``) that
compiles, while the main process works through its first job, what the main process needs LATER, in
the order it needs it, so that the main process finds each kernel in numba's on-disk cache when it
gets there instead of compiling it:

1. the 6-DOF stages the first whole-loop kernel reaches after ``measure`` and ``command``: the joint
   laws' ``joint_dispatch`` (compiled for the exact argument types the fused step passes), then the plant
   step ``pre_engine`` / ``post_engine`` (after the main process cached the contact kinematics they
   call, so that nothing is compiled twice);
2. the whole-loop kernels of the further laws (``aic``, ``avic``: a three-step run each, once the main
   process cached ``measure`` and ``command``).  (A first version also compiled ``command``: on a loaded
   machine it was then late for ``joint_dispatch``, which the main process compiled a second time.)
3. the 1-DOF loop (``run_force_1d``: one kernel per force law), whose jobs run last.

The helper claims each whole-loop kernel while it compiles it (``core.compile_time.claimed``): a main
process that gets there meanwhile waits for the cache entry (``await_claim`` in
``core.compiled_loop.closed_loop_for``) instead of compiling it a second time.

Warm (the cache indexes exist), or when the load average leaves no core idle
(``backends.reference.ensemble.idle_workers``), no helper is started: measured back to back on a fresh
cache at load 1.5-2 on 2 cores, the reference-only cold run took 113 s wall / 115 s CPU with the helper
and 89 s / 88 s without it (the helper competed with the main process for a busy core).

Races: numba writes each cache file to a temporary name and renames it, so two processes compiling
one kernel at once cost a duplicate compilation, never a corrupt cache; the waits (:data:`WAIT_DEP_S`)
keep the helper from compiling what the main process is compiling.  A failing helper changes nothing
but time (its output is discarded); it is never waited for longer than :data:`WAIT_S` at the end.
``HFPC_NO_PRECOMPILE=1`` turns it off.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
from numba import typeof

from backends.bench import readme_setup
from backends.reference.ensemble import idle_workers
from backends.reference.force1d import ForcePlant1D, SensorModel, run_force_1d
from backends.reference.force1d_kernel import loop_kernel
from core import _hybrid_kernel as K
from core.compile_time import claimed
from core.compiled_loop import closed_loop_for
from core.force.controllers import make_force_controller
from core.force.params import ContactParams
from core.force.registry import entry
from core.plant_step import contact_update, post_engine, pre_engine
from core.runner import run_closed_loop

__all__ = ["start", "finish", "warm", "warm_force1d", "warm_6dof", "WAIT_S", "WAIT_DEP_S"]

WAIT_S = 5.0
#: the longest the helper waits for a kernel the main process compiles before compiling on regardless
WAIT_DEP_S = 180.0
#: the 6-DOF whole-loop kernels the helper compiles (the first law's is the main process's own)
LAWS_6DOF = ("aic", "avic")
_NOT_1DOF = ("force1d", "model")


def _index(disp) -> str | None:
    try:
        return disp._cache._cache_file._index_path
    except AttributeError:  # another numba's internals
        return None


def _has_index(disp) -> bool:
    p = _index(disp)
    return p is not None and os.path.exists(p)


def _wait_for(*disps) -> None:
    """Until every dispatcher in ``disps`` has an on-disk cache index (the main process compiled it), at most
    :data:`WAIT_DEP_S`."""
    end = time.monotonic() + WAIT_DEP_S
    while time.monotonic() < end and not all(_has_index(d) for d in disps):
        time.sleep(0.2)


def _compile(disp, *args) -> None:
    """Compile (or load) ``disp`` for the numba types of ``args`` without running it."""
    disp.compile(tuple(typeof(a) for a in args))


def warm_force1d() -> None:
    """Compile (or load) the 1-DOF loop kernel: one short run per built-in law family."""
    plant = ForcePlant1D(contact=ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055),
                         sensor=SensorModel(noise_std=0.05, resolution=0.05, delay_steps=1, seed=0))
    for kind in ("basic", "aic", "avic"):
        run_force_1d(make_force_controller(kind, 1e-3), plant, 15.0, 0.005, 1e-3)


def warm_6dof(laws=LAWS_6DOF) -> None:
    """Compile (or load) the 6-DOF stages and the whole-loop kernels of ``laws`` (see the module doc)."""
    plant, ctrl, q0, _, _ = readme_setup("reference")
    try:
        n = plant.dof
        q, qd, _ = plant._views()
        HS, B, W = ctrl._HS, ctrl._B, ctrl._W
        v, m = HS[:n], B[:n * n].reshape((n, n))  # the fused step's field views: C-contiguous 1-D / 2-D float64
        _compile(K.joint_dispatch, 0, W, ctrl._C, q, qd, v, v, v, m, v, 0.0, 0)
        _wait_for(contact_update)
        tau = np.zeros(n)
        _compile(pre_engine, plant._fb, plant._off, tau, q, qd, np.zeros((2, 2)), plant._log_off)
        _compile(post_engine, plant._fb, plant._off, q, qd)
        _wait_for(K.measure, K.command)
        for kind in laws:
            c = type(ctrl)(ctrl.model, ctrl.task, make_force_controller(kind, plant.dt), ctrl.nftsmc, ctrl.dob_params)
            with claimed(closed_loop_for(entry(kind))):  # the main process waits for it instead of compiling it too
                run_closed_loop(plant, c, 3 * plant.dt, q0)
    finally:
        plant.close()


def warm(six: bool = True, one: bool = True) -> None:
    """The helper's work: the 6-DOF family first (its jobs run first), then the 1-DOF loop."""
    if six:
        warm_6dof()
    if one:
        warm_force1d()


def _cached() -> bool:
    """The paper laws' 1-DOF loop kernels have on-disk cache indexes (compiled before; a stale one is recompiled as
    usual)."""
    try:
        return all(os.path.exists(loop_kernel(entry(k))._cache._cache_file._index_path)
                   for k in ("basic", "aic", "avic"))
    except AttributeError:  # another numba's internals: assume cold
        return False


def _cached6() -> bool:
    """The whole-loop kernels the helper would compile have on-disk cache indexes."""
    return all(_has_index(closed_loop_for(entry(k))) for k in LAWS_6DOF)


def start(todo) -> subprocess.Popen | None:
    """The helper process when the planned jobs (``todo``: (module, backend, part, ...)) need a kernel family that
    is not in the cache yet (6-DOF jobs and a cold whole-loop kernel, 1-DOF jobs and a cold 1-DOF loop kernel) and a
    core is idle (a warm run, or one on a busy machine, starts no process)."""
    if os.environ.get("HFPC_NO_PRECOMPILE") or idle_workers() < 2:  # no idle core: the helper would only compete
        return None
    six = any(j[1] not in _NOT_1DOF for j in todo) and not _cached6()
    one = any(j[1] == "force1d" for j in todo) and not _cached()
    if not (six or one):
        return None
    try:
        return subprocess.Popen([sys.executable, "-c", "from paper_repro.precompile import warm; "
                                 f"warm(six={six}, one={one})"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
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
