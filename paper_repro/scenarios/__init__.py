"""Scenarios: one module per figure group, each registering itself in :data:`SUITE`.

A scenario module decorates its ``run(backend, part, ctx: RunContext) -> Result`` with
``@SUITE.add(figures=..., jobs=..., claims=..., cost=..., sweep=..., reading=..., robot=...,
windows=..., events=..., outputs=...)`` (see :mod:`paper_repro.scenarios.suite`; the context is
:mod:`paper_repro.scenarios.context`).  :func:`registry` imports every module of this package (so
a new scenario is one new file) and returns the filled suite; every table of the suite (figures,
sweep jobs, ``--robot`` plan) is derived from it.
"""
from __future__ import annotations

import importlib
import pkgutil

from paper_repro.scenarios.suite import SUITE, ScenarioSpec, Suite, UnknownClaim

__all__ = ["SUITE", "Suite", "ScenarioSpec", "UnknownClaim", "registry", "module"]


def module(name: str):
    return importlib.import_module(f"paper_repro.scenarios.{name}")


def registry() -> Suite:
    """Every registered scenario, in module-name order (imports the scenario modules once)."""
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if not info.name.startswith("_"):
            module(info.name)
    return SUITE


def all_modules():
    return [module(name) for name in registry()]


def __getattr__(name: str):
    if name == "MODULES":  # the registered scenario names (kept for older callers)
        return tuple(registry())
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
