"""Seed-independent sub-runs computed once per seed ensemble (issues 19/20: the cost of ``--seeds N``).

A stochastic job draws from its seed streams in some of its sub-runs only: in Fig. 10 each case runs
AIC and AVIC, and only AVIC reads the ``network`` stream (AIC has no network; the 1-DOF plant and the
press have ideal sensors).  When the N seeds of one job under one reading run in one process
(``sweep --seeds N``: :func:`paper_repro.sweep.engine.run_seeds`; ``run --seeds N``: the pipeline's
seed group), the seeds differ only in the seed set, so such a sub-run gives the same result under every
seed: it is computed for the first seed and reused for the others.

* :func:`scope`: a context manager around the N runs of one job (the same job, reading, calibration
  and robot; only ``ctx.seeds`` differs);
* :func:`once`: ``once(ctx, key, fn)`` inside a scope computes ``fn()`` the first time ``key`` is asked
  for and returns copies of that result afterwards; outside a scope it is ``fn()``.
* ``once(ctx, key, fn, seeded=True)``: a sub-run that does draw from seed streams, shared across the
  readings of one group that differ only in *measurement-only* axes (``measurement_only`` in space.toml:
  ``recovery_window``, which only moves the windows the grinding claims are measured over).  The memo is
  keyed by ``key`` and the seeds, the hit check compares the whole context (seeds included), so ``ctx``
  must be the context the sub-run actually reads (the scenario passes its reading with the
  measurement-only fields at their literal values, and runs the sub-run under that same context); a hit
  marks the streams the first computation consumed as consumed again.

Checks, so that a reuse cannot be wrong silently: ``fn`` must consume no seed stream
(:mod:`paper_repro.seeds` records every stream a run asks for: a sub-run that asks for one raises
``RuntimeError`` naming it), and a hit under a context that differs in anything but its seeds raises
too.  Results are bitwise those of separate runs of each seed (``paper_repro/tests/test_shared_runs.py``).
"""
from __future__ import annotations

import contextlib
import copy
import dataclasses

from paper_repro import seeds as sd
from paper_repro.scenarios.context import Seeds

__all__ = ["scope", "once", "stats"]

_MEMO: dict | None = None  # key -> (ctx without its seeds, result) while a scope is open
_STATS = {"computed": 0, "reused": 0}


_SEEDED_KEY = object()  # tags the memo keys of seeded sub-runs: (_SEEDED_KEY, key, seeds)
_SEEDED = False  # the open scope also shares seeded sub-runs (a group of readings; see scope)


@contextlib.contextmanager
def scope(seeded: bool = False):
    """Sub-runs asked for through :func:`once` inside are computed once (see the module doc).  ``seeded``:
    also those asked for with ``once(..., seeded=True)`` (a sweep group of several readings that differ only
    in measurement-only axes); otherwise those are plain calls, so a scope over the seeds of one reading
    holds no copy of them.  Seeded results are kept for the seeds of the latest one asked for only (a group
    runs its members seed by seed)."""
    global _MEMO, _SEEDED
    prev = _MEMO, _SEEDED
    _MEMO, _SEEDED = {}, bool(seeded)
    try:
        yield
    finally:
        _MEMO, _SEEDED = prev


def stats() -> dict:
    """{computed, reused}: sub-runs computed / reused through :func:`once` in this process."""
    return dict(_STATS)


def _copy(v):
    return copy.deepcopy(v)  # numpy arrays and DataFrames: a reuse never shares mutable state with the first


def _same(a, b) -> bool:
    """The two contexts (seeds cleared) hold the same inputs: field by field, the same object or equal."""
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if x is y:
            continue
        try:
            if not bool(x == y):
                return False
        except (TypeError, ValueError):  # e.g. arrays inside: not comparable as one truth value
            return False
    return True


def once(ctx, key, fn, seeded: bool = False):
    """``fn()``, computed once per :func:`scope` for ``key``; ``fn`` must not draw from a seed stream unless
    ``seeded`` (then it is computed once per key and seeds, see the module doc)."""
    if _MEMO is None or (seeded and not _SEEDED):
        return fn()
    base = ctx if seeded else ctx.replace(seeds=Seeds())
    mkey = (_SEEDED_KEY, key, ctx.seeds) if seeded else key
    hit = _MEMO.get(mkey)
    if hit is not None:
        if not _same(hit[0], base):
            raise RuntimeError(f"shared sub-run {key!r}: asked for under another context than the first one's "
                               "(a scope holds ONE job under one reading, or readings that differ in "
                               "measurement-only axes only, with the sub-run's context normalised)")
        _STATS["reused"] += 1
        sd.restore_consumed(hit[2])
        return _copy(hit[1])
    before = sd.consumed()
    sd.reset_consumed()
    try:
        out = fn()
        used = sd.consumed()
    finally:
        sd.restore_consumed(before)
    if used and not seeded:
        raise RuntimeError(f"shared sub-run {key!r} consumed the seed stream(s) {list(used)}: it depends on the "
                           "seed and cannot be shared across seeds")
    if seeded:  # the results of other seeds are not asked for again: their copies go
        for k in [k for k in _MEMO if isinstance(k, tuple) and k[:1] == (_SEEDED_KEY,) and k[2] != ctx.seeds]:
            del _MEMO[k]
    sd.restore_consumed(used)
    _STATS["computed"] += 1
    _MEMO[mkey] = (base, _copy(out), used)
    return out
