"""Property 13: for random configurations every installed backend's own routines give
the same mass matrix M(q) and gravity torque G(q) as the reference (Pinocchio) plant,
to relative 1e-9 (of the largest entry)."""
from __future__ import annotations

import functools
import os

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import budget

import backends

REQUIRED = os.environ.get("HFPC_REQUIRE_BACKENDS", "").strip()
OTHERS = [b for b in backends.registered() if b != "reference"]


@functools.cache
def _plant(name):
    return backends.make(name, dt=1e-3)


def _q():
    ref = _plant("reference")
    lo = np.maximum(ref.model.lower, -np.pi)
    hi = np.minimum(ref.model.upper, np.pi)
    return st.tuples(*[st.floats(float(a), float(b)) for a, b in zip(lo, hi)]).map(np.array)


@pytest.mark.parametrize("name", OTHERS)
@budget(ci=40, dev=200)
@given(q=_q())
def test_mass_and_gravity_agree(name, q):
    """``|M_b(q) - M_ref(q)| <= 1e-9 max|M_ref(q)|`` and the same for ``G``, entrywise,
    for q uniform within the joint limits intersected with [-pi, pi]."""
    if name not in backends.available():
        if REQUIRED == "all" or name in REQUIRED.split(","):
            pytest.fail(f"backend {name!r} required but not installed")
        pytest.skip(f"{name} not installed")
    ref, other = _plant("reference"), _plant(name)
    Mr, Mb = ref.mass_matrix(q), other.mass_matrix(q)
    Gr, Gb = ref.gravity(q), other.gravity(q)
    assert np.max(np.abs(Mb - Mr)) <= 1e-9 * np.max(np.abs(Mr)), np.max(np.abs(Mb - Mr))
    assert np.max(np.abs(Gb - Gr)) <= 1e-9 * max(np.max(np.abs(Gr)), 1e-9), np.max(np.abs(Gb - Gr))
