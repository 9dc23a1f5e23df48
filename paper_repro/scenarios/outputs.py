"""The declared outputs of a scenario (``@SUITE.add(outputs=Outputs(...))``): its traces (with their storage
stride), figures and REPORT.md sections.  Kept apart from :mod:`paper_repro.manifest` (which checks a
results folder against the registry) so that the registry can import it without a cycle."""
from __future__ import annotations

import fnmatch
import re
from dataclasses import dataclass

from core.errors import InvalidParameter

__all__ = ["Trace", "Outputs", "NONE"]


@dataclass(frozen=True)
class Trace:
    """One promised trace: a name template and its storage stride (every ``every``-th computed sample)."""

    name: str
    every: int = 1
    on: str = "any"  # jobs it applies to: any, 6dof (not model/force1d), engines (6dof but the reference), or a plant
    optional: bool = False  # declared (a trace the scenario may write, e.g. under a sweep reading), not promised

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise InvalidParameter("Trace.name", self.name, "a non-empty name template")
        if isinstance(self.every, bool) or not isinstance(self.every, int) or self.every < 1:
            raise InvalidParameter("Trace.every", self.every, "an integer >= 1 (store every n-th sample)")

    def applies(self, backend: str) -> bool:
        plant = backend.partition("@")[0]
        six = plant not in ("model", "force1d")
        return {"any": True, "6dof": six, "engines": six and plant != "reference"}.get(self.on, plant == self.on)

    def pattern(self, backend: str, part: str) -> str:
        """The glob of the trace file stem of job (backend, part); any other ``{field}`` matches anything."""
        return re.sub(r"\{\w+\}", "*", self.name.replace("{backend}", backend).replace("{part}", part))


@dataclass(frozen=True)
class Outputs:
    """What one scenario promises (see the module docstring)."""

    traces: tuple[Trace, ...] = ()
    figures: tuple[str, ...] = ()
    tables: tuple[str, ...] = ()
    sections: tuple[str, ...] = ()
    claims_per_plant: bool = True

    def __post_init__(self):
        tr = tuple(Trace(t) if isinstance(t, str) else t for t in self.traces)
        if not all(isinstance(t, Trace) for t in tr):
            raise InvalidParameter("Outputs.traces", self.traces, "Trace entries or name templates")
        object.__setattr__(self, "traces", tr)
        for f in ("figures", "tables", "sections"):
            v = tuple(getattr(self, f))
            if not all(isinstance(x, str) and x for x in v):
                raise InvalidParameter(f"Outputs.{f}", v, "a tuple of non-empty names")
            object.__setattr__(self, f, v)

    def matches(self, trace: str) -> bool:
        """Is ``trace`` (a trace name, no suffix) one of the declared traces (``{...}``: any text)?"""
        return any(fnmatch.fnmatchcase(trace, re.sub(r"\{\w+\}", "*", t.name)) for t in self.traces)


NONE = Outputs(claims_per_plant=False)  # a scenario that has not declared its outputs
