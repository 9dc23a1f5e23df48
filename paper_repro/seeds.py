"""The declared seed set: every random input of a run takes its seed from here (issue 19 item 1).

A run draws random numbers in two places, each a named *stream*:

* ``network``: the initial weights of the AVIC network (``RNNParams.seed``, ``core.force.rnn_init``);
* ``sensor``: the F/T sensor noise of the grinding runs (``SensorParams.seed``).

Nothing else in a scenario is random (closed forms, ideal sensors, fixed trajectories), and every
other generator in the code (the PD check of ``core.model``, the IK restarts of ``robot_task``, the
sweep's random design) is fixed and not an input of a claim.

Seed ``i`` of a :class:`SeedSet` (committed base seed :data:`BASE`, ``n`` seeds):

* ``i = 0``: the seeds the suite always used (:data:`FIRST_SEEDS`: network 0, grinding sensor 7),
  so the first seed's traces are the committed ones bit for bit;
* ``i >= 1``: ``numpy.random.SeedSequence(BASE, spawn_key=(i, k)).generate_state(1)[0]`` (a uint32),
  with ``k`` the stream's position in :data:`STREAMS` -- the ``(i, k)``-th child of
  ``SeedSequence(BASE).spawn``, so the seeds are independent across streams and indices and
  do not depend on ``n``.

A scenario declares the streams it consumes (``@SUITE.add(seeds=...)``); :func:`seed` records every
stream a job asks for, and the pipeline fails a job that consumed a stream its scenario does not
declare (so the declaration cannot go stale).  A job whose scenario declares no stream is
deterministic: ``run --seeds N`` runs it once and says so (``n_seeds = 1``, ``seeds = deterministic``).

The verdict over seeds (:func:`ensemble_verdict`) is declared here, before any run:
``reproduced`` when at least 90 % of the seeds reproduce, ``deviates`` when at most 10 % do,
``fragile`` otherwise (docs/RECONSTRUCTION.md, "Verdict rule").
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.errors import InvalidParameter

__all__ = ["BASE", "STREAMS", "FIRST_SEEDS", "SeedSet", "Draw", "FIRST", "seed", "consumed",
           "reset_consumed", "restore_consumed", "ensemble_verdict", "summary", "REPRODUCED_AT", "DEVIATES_AT"]

BASE = 20260419  # the committed base seed of the declared seed set (any fixed integer; never tuned)
STREAMS = ("network", "sensor")
FIRST_SEEDS = {"network": 0, "sensor": 7}  # seed index 0: what the suite used before seeds were inputs
REPRODUCED_AT = 0.9  # >= this fraction of seeds reproduce -> reproduced
DEVIATES_AT = 0.1    # <= this fraction -> deviates; in between: fragile

_CONSUMED: set[str] = set()  # streams asked for since the last reset_consumed() (one job per process at a time)


def _stream(stream: str) -> int:
    if stream not in STREAMS:
        raise InvalidParameter("stream", stream, f"one of {STREAMS}")
    return STREAMS.index(stream)


@dataclass(frozen=True)
class Draw:
    """The seeds of one run: index ``index`` of the seed set with base ``base``."""

    index: int = 0
    base: int = BASE

    def __post_init__(self):
        for name in ("index", "base"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
                raise InvalidParameter(name, v, "a non-negative integer")

    def seed(self, stream: str) -> int:
        k = _stream(stream)
        if self.index == 0:
            return FIRST_SEEDS[stream]
        return int(np.random.SeedSequence(self.base, spawn_key=(self.index, k)).generate_state(1)[0])

    def as_dict(self) -> dict:
        return {s: self.seed(s) for s in STREAMS}

    def context_seeds(self):
        """This draw as the RunContext's :class:`~paper_repro.scenarios.context.Seeds`."""
        # why: paper_repro.scenarios' __init__ imports suite, which imports this module (a cycle at import time)
        from paper_repro.scenarios.context import Seeds

        return Seeds(rnn=self.seed("network"), sensor=self.seed("sensor"))


FIRST = Draw(0)


@dataclass(frozen=True)
class SeedSet:
    """``n`` seeds from the base seed ``base`` (``run --seeds N``, ``sweep --seeds N``)."""

    n: int = 1
    base: int = BASE

    def __post_init__(self):
        if isinstance(self.n, bool) or not isinstance(self.n, (int, np.integer)) or self.n < 1:
            raise InvalidParameter("seeds", self.n, "an integer >= 1")
        Draw(0, self.base)

    def draws(self) -> list[Draw]:
        return [Draw(i, self.base) for i in range(self.n)]


def seed(ctx, stream: str) -> int:
    """The seed of ``stream`` of the job described by ``ctx`` (a RunContext: ``ctx.seeds``), recorded as
    consumed by this job (the pipeline fails a job that consumes a stream its scenario does not declare)."""
    _stream(stream)
    s = ctx.seeds
    v = s.rnn if stream == "network" else s.sensor
    _CONSUMED.add(stream)
    return int(v)


def reset_consumed() -> None:
    _CONSUMED.clear()


def consumed() -> tuple[str, ...]:
    return tuple(sorted(_CONSUMED))


def restore_consumed(streams) -> None:
    """Mark ``streams`` (a :func:`consumed` tuple taken earlier) as consumed again (paper_repro.shared_runs)."""
    for s in streams:
        _stream(s)  # an unknown name is InvalidParameter
        _CONSUMED.add(s)


def ensemble_verdict(verdicts) -> str:
    """The declared rule over the per-seed verdicts of one claim row (see the module doc)."""
    vs = list(verdicts)
    if not vs:
        return "deviates"
    if all(v == "not-simulable" for v in vs):
        return "not-simulable"
    frac = sum(v == "reproduced" for v in vs) / len(vs)
    if frac >= REPRODUCED_AT:
        return "reproduced"
    if frac <= DEVIATES_AT:
        return "deviates"
    return "fragile"


def _q(vals, q):
    return float(np.quantile(vals, q)) if vals else math.nan


def summary(values, verdicts) -> dict:
    """n_seeds, seed_fraction (of seeds that reproduce), median and 5-95 % range of the measured values."""
    vs = list(verdicts)
    fin = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    return {"n_seeds": len(vs), "seed_fraction": (sum(v == "reproduced" for v in vs) / len(vs)) if vs else math.nan,
            "median": _q(fin, 0.5), "p05": _q(fin, 0.05), "p95": _q(fin, 0.95),
            "verdict": ensemble_verdict(vs)}
