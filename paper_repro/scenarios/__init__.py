"""Scenarios: one module per figure group.  Each exposes ``FIGURES`` (figure ids it
produces), ``jobs(backends6) -> list[(backend, part)]`` and
``run(backend, part, ctx) -> Result``."""
from __future__ import annotations

import importlib

MODULES = ("fig3", "fig5", "fig7", "fig10", "fig8_9", "grinding")


def module(name: str):
    return importlib.import_module(f"paper_repro.scenarios.{name}")


def all_modules():
    return [module(m) for m in MODULES]
