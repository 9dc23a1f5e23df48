"""The scenario registry (dm_control's ``@SUITE.add``): one decorator carries the whole scenario.

Each scenario module registers itself with a decorator on its ``run`` function::

    @SUITE.add(figures={"fig3": draw_fig3}, jobs=jobs, claims=CLAIMS, cost=0.3)
    def run(backend, part, ctx: RunContext) -> Result: ...

Everything another module needs to know about a scenario is declared here, next to it, and
every table of the suite is derived from :data:`SUITE` (no side table keyed by module names):

* ``figures``: ``{png id: builder}``; ``builder(c)`` draws ``figures/<id>.png`` from a
  :class:`paper_repro.figures.FigureContext` (or returns None); a tuple of ids declares
  figures without a drawing.  ``selected_by``: the ids ``run --figures`` selects the scenario by
  (default: the figure ids);
* ``jobs(backends6) -> [(backend, part)]`` and ``cost`` (seconds per job, or ``{part: seconds}``);
* ``claims``: every claim id its ``run`` measures (checked against ``claims.csv`` at import:
  an unknown id raises :class:`UnknownClaim`);
* ``sweep``: ``{job id: SweepJob(plant, part, cost)}``, the jobs of the reconstruction sweep,
  and ``reading``: ``fn(reading, cal, backend, part) -> (part, RunContext)``, how a sweep reading
  becomes this scenario's typed context (None: the scenario takes no reading);
* ``robot``: :class:`RobotParts` (which parts run on another arm, the home pose to solve
  before any simulation), or None (the scenario does not run on another arm);
* ``windows`` (``{name: (t0, t1)}``) and ``events`` (``{name: t}``): the named time windows and
  event times the figures and reports shade (read from the spec, not from module constants);
* ``outputs``: :class:`Outputs`, the traces, figures and report sections the scenario writes
  (the manifest of a results folder);
* ``seeds``: the random streams of :mod:`paper_repro.seeds` its jobs consume (``()``: deterministic,
  run once under ``run --seeds N``; a job that consumes an undeclared stream fails).

The pipeline plans from :func:`paper_repro.scenarios.registry`; after a run, a declared claim
that got no measurement, or a measured claim the scenario did not declare, is an error of the
run (see ``paper_repro.pipeline.coverage_errors``).
"""
from __future__ import annotations

import difflib
import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from core.errors import InvalidParameter
from paper_repro.registry import RegistryError, load_claims
from paper_repro.seeds import STREAMS

__all__ = ["SUITE", "Suite", "ScenarioSpec", "SweepJob", "RobotParts", "Outputs", "Trace", "UnknownClaim",
           "known_claim_ids", "check_claim_id"]


class UnknownClaim(RegistryError):
    """A claim id that ``paper_repro/claims.csv`` does not define."""


@functools.lru_cache(maxsize=1)
def known_claim_ids() -> frozenset[str]:
    return frozenset(c.claim_id for c in load_claims())


def check_claim_id(claim_id: str, where: str) -> None:
    if claim_id not in known_claim_ids():
        close = difflib.get_close_matches(str(claim_id), sorted(known_claim_ids()), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise UnknownClaim(f"{where}: claim id {claim_id!r} is not in paper_repro/claims.csv{hint}")


def _positive(name, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
        raise InvalidParameter(name, v, "a positive number of seconds")
    return float(v)


@dataclass(frozen=True)
class SweepJob:
    """One job of the reconstruction sweep: the scenario on ``plant`` (part ``part``; None: the part the
    scenario's ``reading`` chooses), ``cost`` seconds on one core (slowest jobs start first).
    ``measured_by``: the space.toml axes that only move how this job's runs are measured (windows, not the
    simulation): the sweep runs the readings that differ only in them in one group, whose runs the scenario
    shares (``paper_repro.shared_runs.once(..., seeded=True)`` under its context with those fields literal)."""

    plant: str
    part: str | None = None
    cost: float = 1.0
    measured_by: tuple = ()

    def __post_init__(self) -> None:
        if not isinstance(self.plant, str) or not self.plant:
            raise InvalidParameter("plant", self.plant, "a plant name ('force1d', 'reference', 'model', ...)")
        if self.part is not None and (not isinstance(self.part, str) or not self.part):
            raise InvalidParameter("part", self.part, "None or a part name")
        object.__setattr__(self, "cost", _positive("cost", self.cost))
        if not isinstance(self.measured_by, tuple) or not all(isinstance(a, str) and a for a in self.measured_by):
            raise InvalidParameter("measured_by", self.measured_by, "a tuple of space.toml axis names")


@dataclass(frozen=True)
class RobotParts:
    """How a scenario runs on another arm (``--robot``): ``parts`` (None: every 6-DOF part) and ``home``,
    ``fn(robot_spec, model) -> q``, the start pose the scenario solves, checked before any simulation.
    ``full_pose``: the task is a full 6-D tool pose (the hybrid controller's task frame), so it does not
    run on an arm with fewer than 6 joints (issue 24).  ``placement``: the scenario's placement group (e.g.
    ``"tracking"``, ``"contact"``): a robot profile's ``[placement.GROUP]`` gives the task placement of every
    scenario declaring that group (``paper_repro/robot_options.py``); None: the robot's one placement."""

    home: Callable
    parts: tuple[str, ...] | None = None
    full_pose: bool = False
    placement: str | None = None

    def __post_init__(self) -> None:
        if not callable(self.home):
            raise InvalidParameter("home", self.home, "a function (robot spec, model) -> joint angles")
        if self.parts is not None:
            parts = tuple(self.parts)
            if not parts or not all(isinstance(p, str) and p for p in parts):
                raise InvalidParameter("parts", self.parts, "None or a non-empty tuple of part names")
            object.__setattr__(self, "parts", parts)
        if self.placement is not None and (not isinstance(self.placement, str) or not self.placement.isidentifier()):
            raise InvalidParameter("placement", self.placement, "None or a group name (an identifier)")

    def runs(self, part) -> bool:
        return self.parts is None or part is None or part in self.parts


# what a scenario promises to write (traces with their storage stride, figures, tables, report sections):
# one definition, in paper_repro.manifest, which checks a results folder against it before the swap
from paper_repro.scenarios.outputs import Outputs, Trace  # noqa: E402


def _windows(name, w) -> Mapping:
    out = {}
    for k, v in dict(w or {}).items():
        try:
            t0, t1 = (float(x) for x in v)
        except (TypeError, ValueError):
            raise InvalidParameter(f"{name}[{k!r}]", v, "a pair (t0, t1) of times in s") from None
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise InvalidParameter(f"{name}[{k!r}]", v, "finite times with t0 < t1")
        out[str(k)] = (t0, t1)
    return MappingProxyType(out)


def _events(ev) -> Mapping:
    out = {}
    for k, v in dict(ev or {}).items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InvalidParameter(f"events[{k!r}]", v, "a finite time in s")
        out[str(k)] = float(v)
    return MappingProxyType(out)


@dataclass(frozen=True)
class ScenarioSpec:
    name: str  # module name, e.g. "fig10"
    figures: tuple[str, ...]  # the ids ``run --figures`` selects it by
    jobs: Callable[[list[str]], list[tuple[str, str]]]
    run: Callable
    claims: frozenset[str]
    cost: Mapping[str, float] | float
    builders: Mapping[str, Callable] = field(default_factory=dict)  # png id -> builder(c)
    sweep: Mapping[str, SweepJob] = field(default_factory=dict)
    reading: Callable | None = None
    robot: RobotParts | None = None
    windows: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    events: Mapping[str, float] = field(default_factory=dict)
    outputs: Outputs = field(default_factory=Outputs)
    seeds: tuple[str, ...] = ()  # the paper_repro.seeds streams its jobs consume (() : deterministic)
    #: {part: {axis: option}}: the declared non-literal options of space.toml the main run takes
    main_run_options: Mapping[str, Mapping[str, str]] = field(default_factory=dict)

    def cost_of(self, part: str) -> float:
        if isinstance(self.cost, Mapping):
            if part not in self.cost:
                raise RegistryError(f"scenario {self.name!r}: no cost for part {part!r} (costs: {dict(self.cost)})")
            return self.cost[part]
        return self.cost

    def window(self, name: str) -> tuple[float, float]:
        if name not in self.windows:
            raise RegistryError(f"scenario {self.name!r} declares no window {name!r} (windows: {sorted(self.windows)})")
        return self.windows[name]

    def event(self, name: str) -> float:
        if name not in self.events:
            raise RegistryError(f"scenario {self.name!r} declares no event {name!r} (events: {sorted(self.events)})")
        return self.events[name]


class Suite:
    """Ordered ``name -> ScenarioSpec`` filled by :meth:`add` as the scenario modules are imported."""

    def __init__(self) -> None:
        self._specs: dict[str, ScenarioSpec] = {}

    def add(self, *, figures, jobs, claims, cost, selected_by=None, sweep=None, reading=None, robot=None,
            windows=None, events=None, outputs=None, seeds=(), main_run_options=None) -> Callable:
        builders = dict(figures) if isinstance(figures, Mapping) else {f: None for f in tuple(figures)}
        if not builders or not all(isinstance(f, str) and f for f in builders):
            raise InvalidParameter("figures", figures, "a non-empty tuple of figure ids or {figure id: builder}")
        if not all(b is None or callable(b) for b in builders.values()):
            raise InvalidParameter("figures", figures, "builders that are functions c -> matplotlib figure | None")
        ids = tuple(builders) if selected_by is None else tuple(selected_by)
        if not ids or not all(isinstance(f, str) and f for f in ids):
            raise InvalidParameter("selected_by", selected_by, "a non-empty tuple of figure ids")
        if not callable(jobs):
            raise InvalidParameter("jobs", jobs, "a function backends6 -> [(backend, part)]")
        costs = cost.values() if isinstance(cost, Mapping) else (cost,)
        for c in costs:
            _positive("cost", c)
        sweep = dict(sweep or {})
        if not all(isinstance(j, str) and "/" in j and isinstance(s, SweepJob) for j, s in sweep.items()):
            raise InvalidParameter("sweep", sweep, "{'scenario/plant' job id: SweepJob(...)}")
        if reading is not None and not callable(reading):
            raise InvalidParameter("reading", reading, "None or fn(reading, cal, backend, part) -> (part, RunContext)")
        if robot is not None and not isinstance(robot, RobotParts):
            raise InvalidParameter("robot", robot, "None or a RobotParts")
        outputs = Outputs() if outputs is None else outputs

        seeds = tuple(seeds)
        if not all(x in STREAMS for x in seeds):
            raise InvalidParameter("seeds", seeds, f"a tuple of streams among {STREAMS}")
        if not isinstance(outputs, Outputs):
            raise InvalidParameter("outputs", outputs, "an Outputs")
        wins, evs = _windows("windows", windows), _events(events)
        mro = dict(main_run_options or {})
        if not all(isinstance(p, str) and isinstance(o, Mapping) and all(isinstance(k, str) and isinstance(v, str)
                                                                         for k, v in o.items())
                   for p, o in mro.items()):
            raise InvalidParameter("main_run_options", main_run_options, "{part: {axis: option}} of strings")
        mro = MappingProxyType({p: MappingProxyType(dict(o)) for p, o in mro.items()})
        claims = tuple(claims)

        def deco(run: Callable) -> Callable:
            name = run.__module__.rsplit(".", 1)[-1]
            for cid in claims:
                check_claim_id(cid, f"scenario {name!r}")
            if name in self._specs and self._specs[name].run is not run:
                raise RegistryError(f"scenario {name!r} registered twice")
            for job in sweep:
                for other in self._specs.values():
                    if other.name != name and job in other.sweep:
                        raise RegistryError(f"sweep job {job!r} declared by {other.name!r} and {name!r}")
            self._specs[name] = ScenarioSpec(
                name, ids, jobs, run, frozenset(claims),
                MappingProxyType(dict(cost)) if isinstance(cost, Mapping) else cost,
                MappingProxyType({k: b for k, b in builders.items() if b is not None}), MappingProxyType(sweep),
                reading, robot, wins, evs, outputs, seeds, mro)
            return run

        return deco

    def remove(self, name: str) -> None:
        """Unregister a scenario (tests that add a toy scenario)."""
        self._specs.pop(name, None)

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

    # ------------------------------------------------------------------ tables derived from the registrations
    def builders(self) -> list[tuple[str, Callable, ScenarioSpec]]:
        """[(png id, builder, spec)] of every declared figure, in scenario order."""
        return [(fid, b, s) for s in self.values() for fid, b in s.builders.items()]

    def sweep_jobs(self) -> dict[str, tuple[str, SweepJob]]:
        """{job id: (scenario, SweepJob)} of every declared sweep job."""
        return {job: (s.name, sj) for s in self.values() for job, sj in s.sweep.items()}

    def job_parts(self) -> dict[str, tuple[str, str, str | None]]:
        """{job: (scenario, plant, part of the full run)} of every declared sweep job."""
        return {job: (name, sj.plant, sj.part) for job, (name, sj) in self.sweep_jobs().items()}

    def on_robot(self, name: str, backend: str, part, dof: int = 6) -> bool:
        """Does job (scenario ``name``, ``backend``, ``part``) run on another arm (``--robot``) of ``dof`` joints?"""
        spec = self._specs.get(name)
        return (backend not in ("force1d", "model") and spec is not None and spec.robot is not None
                and spec.robot.runs(part) and not (spec.robot.full_pose and dof < 6))


SUITE = Suite()
