"""Shared fixtures.

Backend-parametrised tests run on every *installed* backend.  A backend whose
simulator is missing is skipped, except when the environment variable
``HFPC_REQUIRE_BACKENDS`` names it (comma-separated, or ``all``): then the
missing simulator is a failure (each tox backend environment sets it).
"""
from __future__ import annotations

import os

import numpy as np
import pytest

import backends


def _required() -> set[str]:
    raw = os.environ.get("HFPC_REQUIRE_BACKENDS", "").strip()
    if not raw:
        return set()
    if raw == "all":
        return set(backends.registered())
    return {x.strip() for x in raw.split(",") if x.strip()}


def _selected() -> list[str]:
    raw = os.environ.get("HFPC_BACKENDS", "").strip()
    return [x.strip() for x in raw.split(",") if x.strip()] if raw else backends.registered()


BACKEND_NAMES = _selected()


@pytest.fixture(params=BACKEND_NAMES)
def backend_name(request) -> str:
    name = request.param
    if name not in backends.available():
        if name in _required():
            pytest.fail(f"backend {name!r} is required here (HFPC_REQUIRE_BACKENDS) but not installed")
        pytest.skip(f"simulator for backend {name!r} not installed")
    return name


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20260212)
