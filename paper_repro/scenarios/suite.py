"""The scenario registry (dm_control's ``@SUITE.add``).

Each scenario module registers itself with a decorator on its ``run`` function::

    @SUITE.add(figures=("fig3",), jobs=jobs, claims=CLAIMS, cost=0.3)
    def run(backend, part, ctx) -> Result: ...

``figures``: the figure ids it produces; ``jobs(backends6) -> [(backend, part)]``;
``claims``: every claim id its ``run`` measures (checked against
``paper_repro/claims.csv`` when the module is imported: an unknown id raises
:class:`UnknownClaim`); ``cost``: the estimated cost of one job (seconds on one
core), a number or a ``{part: seconds}`` map, used to start the slowest jobs first;
``seeds``: the random streams of :mod:`paper_repro.seeds` its jobs consume (``()``: deterministic,
run once under ``run --seeds N``; a job that consumes an undeclared stream fails).
The pipeline plans from :func:`paper_repro.scenarios.registry`; after a run, a
declared claim that got no measurement, or a measured claim the scenario did not
declare, is an error of the run (see ``paper_repro.pipeline.coverage_errors``).
"""
from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from core.errors import InvalidParameter
from paper_repro.registry import RegistryError, load_claims

__all__ = ["SUITE", "Suite", "ScenarioSpec", "UnknownClaim", "known_claim_ids", "check_claim_id"]


class UnknownClaim(RegistryError):
    """A claim id that ``paper_repro/claims.csv`` does not define."""


@functools.lru_cache(maxsize=1)
def known_claim_ids() -> frozenset[str]:
    return frozenset(c.claim_id for c in load_claims())


def check_claim_id(claim_id: str, where: str) -> None:
    if claim_id not in known_claim_ids():
        import difflib

        close = difflib.get_close_matches(str(claim_id), sorted(known_claim_ids()), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise UnknownClaim(f"{where}: claim id {claim_id!r} is not in paper_repro/claims.csv{hint}")


@dataclass(frozen=True)
class ScenarioSpec:
    name: str  # module name, e.g. "fig10"
    figures: tuple[str, ...]
    jobs: Callable[[list[str]], list[tuple[str, str]]]
    run: Callable
    claims: frozenset[str]
    cost: Mapping[str, float] | float
    seeds: tuple[str, ...] = ()  # the paper_repro.seeds streams its jobs consume (() : deterministic)

    def cost_of(self, part: str) -> float:
        if isinstance(self.cost, Mapping):
            if part not in self.cost:
                raise RegistryError(f"scenario {self.name!r}: no cost for part {part!r} (costs: {dict(self.cost)})")
            return self.cost[part]
        return self.cost


class Suite:
    """Ordered ``name -> ScenarioSpec`` filled by :meth:`add` as the scenario modules are imported."""

    def __init__(self) -> None:
        self._specs: dict[str, ScenarioSpec] = {}

    def add(self, *, figures, jobs, claims, cost, seeds=()) -> Callable:
        figures = tuple(figures)
        if not figures or not all(isinstance(f, str) and f for f in figures):
            raise InvalidParameter("figures", figures, "a non-empty tuple of figure ids")
        if not callable(jobs):
            raise InvalidParameter("jobs", jobs, "a function backends6 -> [(backend, part)]")
        costs = cost.values() if isinstance(cost, Mapping) else (cost,)
        if not all(isinstance(c, (int, float)) and c > 0 for c in costs):
            raise InvalidParameter("cost", cost, "a positive number of seconds, or {part: seconds}")
        claims = tuple(claims)
        from paper_repro.seeds import STREAMS

        seeds = tuple(seeds)
        if not all(s in STREAMS for s in seeds):
            raise InvalidParameter("seeds", seeds, f"a tuple of streams among {STREAMS}")

        def deco(run: Callable) -> Callable:
            name = run.__module__.rsplit(".", 1)[-1]
            for cid in claims:
                check_claim_id(cid, f"scenario {name!r}")
            if name in self._specs and self._specs[name].run is not run:
                raise RegistryError(f"scenario {name!r} registered twice")
            self._specs[name] = ScenarioSpec(name, figures, jobs, run, frozenset(claims),
                                             MappingProxyType(dict(cost)) if isinstance(cost, Mapping) else cost, seeds)
            return run

        return deco

    def __getitem__(self, name: str) -> ScenarioSpec:
        return self._specs[name]

    def __contains__(self, name: object) -> bool:
        return name in self._specs

    def __iter__(self):  # name order, whatever order the modules were imported in
        return iter(sorted(self._specs))

    def __len__(self) -> int:
        return len(self._specs)

    def items(self):
        return [(n, self._specs[n]) for n in self]

    def values(self):
        return [self._specs[n] for n in self]


SUITE = Suite()
