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


@contextlib.contextmanager
def scope():
    """Sub-runs asked for through :func:`once` inside are computed once (see the module doc)."""
    global _MEMO
    prev, _MEMO = _MEMO, {}
    try:
        yield
    finally:
        _MEMO = prev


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


def once(ctx, key, fn):
    """``fn()``, computed once per :func:`scope` for ``key``; ``fn`` must not draw from a seed stream."""
    if _MEMO is None:
        return fn()
    base = ctx.replace(seeds=Seeds())
    hit = _MEMO.get(key)
    if hit is not None:
        if not _same(hit[0], base):
            raise RuntimeError(f"shared sub-run {key!r}: asked for under another context than the first seed's "
                               "(a scope holds the seeds of ONE job under one reading)")
        _STATS["reused"] += 1
        return _copy(hit[1])
    before = sd.consumed()
    sd.reset_consumed()
    try:
        out = fn()
        used = sd.consumed()
    finally:
        sd.restore_consumed(before)
    if used:
        raise RuntimeError(f"shared sub-run {key!r} consumed the seed stream(s) {list(used)}: it depends on the "
                           "seed and cannot be shared across seeds")
    _STATS["computed"] += 1
    _MEMO[key] = (base, _copy(out))
    return out
