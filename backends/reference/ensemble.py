"""Ensembles in one call (issue 25 item 2): N seeds of one run as N lanes.

* :func:`run_force_1d_ensemble`: N sensor seeds (and/or N controllers of one built-in law that
  differ only in numbers) of :func:`backends.reference.force1d.run_force_1d` as N lanes of ONE
  compiled call, parallel across lanes on the available cores (numba ``prange``); each lane draws
  its noise from its own ``default_rng(seed)``, so lane i is bitwise the single run with seed i.
* :func:`run_ensemble`: any per-seed run (e.g. a 6-DOF ``run_closed_loop`` on the reference plant,
  whose whole loop is one compiled call that releases the GIL, ``core.compiled_loop``) on a pool of
  threads, results in seed order.  The engine's per-step callback takes the GIL back, so the
  speed-up is below the core count (``python -m paper_repro.bench`` prints it).
"""
from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd
from numba import prange

from backends.reference.force1d import COLUMNS, STATS, _checked, _compiled_inputs, run_force_1d
from backends.reference.force1d_kernel import law_of, loop_kernel
from core._validate import check_int
from core.errors import InvalidParameter, SimulationDiverged
from core.force.registry import entry_of, specialise

__all__ = ["run_force_1d_ensemble", "run_ensemble", "default_workers", "idle_workers"]


def default_workers() -> int:
    """Cores this process may use (``os.sched_getaffinity``), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def idle_workers() -> int:
    """The usable cores that the 1-minute load average leaves idle, counting the caller's own core as idle (at
    least 1).  On a machine shared with other work, lanes on a busy core only add thread overhead: measured by
    ``python -m paper_repro.bench --targets`` at load 8-9 on 2 cores, 20 1-DOF lanes took 0.73 x (20 x one seed)
    in ``prange`` against 0.48 x serially, and 20 reference-plant seeds on 2 threads 1.41 x."""
    cores = default_workers()
    try:
        load = os.getloadavg()[0]
    except OSError:  # pragma: no cover - no load average
        return cores
    return max(1, min(cores, cores + 1 - int(load + 0.5)))


#: in each law's copy of the lane kernels, that law's compiled 1-DOF loop (force1d_kernel.loop_kernel)
_FORCE_LOOP = None


def _lanes_parallel(cbufs, sidx, outs, env, fd, noises, res, delay, hists, servo, x0, v0, clamp, dt, status):
    for i in prange(cbufs.shape[0]):
        st, k, x, v = _FORCE_LOOP(cbufs[i], sidx, outs[i], env, fd, noises[i], res, delay, hists[i], servo,
                               x0, v0, clamp, dt)
        status[i, 0] = st
        status[i, 1] = k


def _lanes_serial(cbufs, sidx, outs, env, fd, noises, res, delay, hists, servo, x0, v0, clamp, dt, status):
    for i in range(cbufs.shape[0]):
        st, k, x, v = _FORCE_LOOP(cbufs[i], sidx, outs[i], env, fd, noises[i], res, delay, hists[i], servo,
                               x0, v0, clamp, dt)
        status[i, 0] = st
        status[i, 1] = k


def _seeds(seeds) -> list[int]:
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Sequence) or len(seeds) == 0:
        raise InvalidParameter("seeds", seeds, "a non-empty sequence of integer seeds >= 0")
    return [check_int("seeds", s, lo=0) for s in seeds]


def run_force_1d_ensemble(controllers, plant, f_d_schedule, T: float, dt: float, seeds, *,
                          parallel: bool | None = None) -> list[pd.DataFrame]:
    """``run_force_1d`` for each seed of ``seeds`` (the plant's sensor seed), as lanes of one compiled call.

    ``controllers``: one controller (every lane starts from its reset state) or a sequence of
    ``len(seeds)`` controllers of the same built-in law (N readings that differ only in numbers).
    Returns one DataFrame per lane, in order, each bitwise equal to
    ``run_force_1d(controller_i, replace(plant, sensor=replace(plant.sensor, seed=seed_i)), ...)``.
    A controller without a compiled law runs the lanes one by one through ``run_force_1d``.
    ``parallel=True`` runs the lanes in ``prange``, ``False`` in one serial compiled loop, None (default) in
    ``prange`` only when :func:`idle_workers` finds an idle core for it.  The lanes are the same bit for bit
    either way.
    """
    seeds = _seeds(seeds)
    N = len(seeds)
    if parallel is None:
        parallel = N > 1 and idle_workers() > 1
    many = isinstance(controllers, (list, tuple))
    ctrls = list(controllers) if many else [controllers] * N
    if len(ctrls) != N:
        raise InvalidParameter("controllers", len(ctrls), f"one controller or {N} (one per seed)")
    lanes = [dataclasses.replace(plant, sensor=dataclasses.replace(plant.sensor, seed=s)) for s in seeds]
    T, dt, fd_fun, n = _checked(ctrls[0], plant, f_d_schedule, T, dt)
    laws = [law_of(c) for c in ctrls]
    if any(w is None for w in laws) or len({w[0] for w in laws}) != 1 or (many and len(set(map(id, ctrls))) != N):
        return [run_force_1d(c, p, f_d_schedule, T, dt) for c, p in zip(ctrls, lanes)]
    for c in ctrls:
        _checked(c, plant, f_d_schedule, T, dt)
    _, _, sidx = laws[0]
    law = entry_of(ctrls[0])
    env, fd, servo = _compiled_inputs(plant, f_d_schedule, fd_fun, n, dt)
    x, v = float(plant.x0), float(plant.v0)
    cbufs = np.empty((N, laws[0][1].size))
    for i, c in enumerate(ctrls):
        if i == 0 or many:
            c.reset(x, v)
        cbufs[i] = c.buffer
    sens = plant.sensor
    noises = np.zeros((N, n))
    if sens.noise_std > 0:
        for i, s in enumerate(seeds):
            noises[i] = np.random.default_rng(s).normal(0.0, sens.noise_std, n)
    outs = np.empty((N, n, len(COLUMNS)))
    status = np.zeros((N, 2), dtype=np.int64)
    STATS["steps"] += N * n
    run = specialise(_lanes_parallel if parallel else _lanes_serial, law, step=loop_kernel(law), name="_FORCE_LOOP",
                     **({"parallel": True} if parallel else {}))
    run(cbufs, sidx, outs, env, fd, noises, float(sens.resolution), int(sens.delay_steps), np.zeros((N, n)),
        servo, x, v, bool(plant.clamp), dt, status)
    for i, c in enumerate(ctrls):  # each controller's state is its lane's final state
        if many or i == 0:
            c.buffer[:] = cbufs[i]
    for i in range(N):
        st, k = int(status[i, 0]), int(status[i, 1])
        if st == 1:
            raise SimulationDiverged(f"seed {seeds[i]}: force controller: non-finite command", t=k * dt)
        if st == 2:
            raise SimulationDiverged(f"seed {seeds[i]}: 1-DOF force plant state", t=k * dt + dt)
    return [pd.DataFrame(outs[i], columns=list(COLUMNS)) for i in range(N)]


def run_ensemble(run: Callable[[int], object], seeds, *, workers: int | None = None) -> list:
    """``[run(seed) for seed in seeds]`` on ``workers`` threads (default: the usable cores), in seed order.

    For runs whose loop is one compiled call that releases the GIL (the reference plant's
    ``run_closed_loop``, the 1-DOF loop): ``run`` builds its own plant and controller per seed.
    ``workers`` None: :func:`idle_workers` (1 on a machine whose cores are busy: the lanes run one by one).
    An exception of any lane is raised after every lane finished.
    """
    seeds = _seeds(seeds)
    if not callable(run):
        raise InvalidParameter("run", run, "a callable run(seed)")
    w = idle_workers() if workers is None else check_int("workers", workers, lo=1)
    if w == 1 or len(seeds) == 1:
        return [run(s) for s in seeds]
    with ThreadPoolExecutor(max_workers=min(w, len(seeds))) as pool:
        futs = [pool.submit(run, s) for s in seeds]
        return [f.result() for f in futs]
