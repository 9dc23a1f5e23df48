"""The typed context of one scenario job: :class:`RunContext` (replaces the untyped ``ctx`` dict).

A scenario's ``run(backend, part, ctx)`` gets one frozen :class:`RunContext`:

* ``cal``: the calibration (``paper_repro.calibration.load()``), None: load it;
* ``robot``: a ``--robot`` run's :class:`paper_repro.robot_task.RobotSpec`, None: the project arm;
* ``force_controller``: a force-law factory ``(kind, dt, convention) -> controller`` (a sweep
  reading's, :class:`paper_repro.sweep.apply.ForceSetup`), None: the calibrated defaults;
* ``plant_options``: keyword options of the 1-DOF plant (servo, sensor, clamp);
* ``seeds``: :class:`Seeds`, every random seed a scenario uses (defaults: the seeds of the
  committed results);
* ``reading``: the scenario's own typed reading (a frozen dataclass declared next to the
  scenario, e.g. ``fig10.Fig10Reading``), None: the literal reading.

An unknown field is a ``TypeError`` (dataclasses do this); :meth:`RunContext.replace` builds a
changed copy.  A dict is not accepted: :func:`as_context` says so.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from core.errors import InvalidParameter

__all__ = ["RunContext", "Seeds", "as_context"]


@dataclass(frozen=True)
class Seeds:
    """Every random seed of a scenario job (defaults: those of the committed traces)."""

    rnn: int = 0  # RNNParams.seed of the AVIC network (initial weights)
    sensor: int = 7  # the grinding runs' F/T sensor noise (SensorParams.seed)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise InvalidParameter(f"seeds.{f.name}", v, "an integer >= 0")


@dataclass(frozen=True)
class RunContext:
    cal: Mapping | None = None
    robot: object | None = None
    force_controller: Callable | None = None
    plant_options: Mapping = field(default_factory=dict)
    seeds: Seeds = field(default_factory=Seeds)
    reading: object | None = None

    def __post_init__(self) -> None:
        if self.force_controller is not None and not callable(self.force_controller):
            raise InvalidParameter("force_controller", self.force_controller, "None or (kind, dt, conv) -> controller")
        if not isinstance(self.plant_options, Mapping):
            raise InvalidParameter("plant_options", self.plant_options, "a mapping of ForcePlant1D options")
        if not isinstance(self.seeds, Seeds):
            raise InvalidParameter("seeds", self.seeds, "a paper_repro.scenarios.context.Seeds")

    def replace(self, **changes) -> RunContext:
        return dataclasses.replace(self, **changes)

    def reading_of(self, cls):
        """This context's reading as a ``cls`` (the scenario's reading type); ``cls()`` (literal) if None."""
        if self.reading is None:
            return cls()
        if not isinstance(self.reading, cls):
            raise InvalidParameter("ctx.reading", type(self.reading).__name__, f"None or a {cls.__name__}")
        return self.reading


def as_context(ctx) -> RunContext:
    """``ctx`` itself, or ``RunContext()`` for None; anything else (a dict) is a TypeError."""
    if ctx is None:
        return RunContext()
    if not isinstance(ctx, RunContext):
        raise TypeError(f"a scenario context must be a RunContext, not {type(ctx).__name__}")
    return ctx
