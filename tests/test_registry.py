"""Registry: lazy entries, close-match hints, install hints, option validation."""
from __future__ import annotations

import importlib.util
import subprocess
import sys

import numpy as np
import pytest

import backends
from backends import BackendNotInstalled, UnknownBackend


def test_registered_names():
    assert backends.registered() == ["reference", "mujoco", "pybullet", "dart"]
    assert "reference" in backends.available()


@pytest.mark.parametrize("typo, hint", [("mujuco", "mujoco"), ("pybulet", "pybullet"), ("Dart", "dart"),
                                        ("referance", "reference")])
def test_unknown_name_gets_close_match_hint(typo, hint):
    with pytest.raises(UnknownBackend, match=f"Did you mean '{hint}'"):
        backends.make(typo)


def test_unknown_name_without_close_match_lists_registered():
    with pytest.raises(UnknownBackend, match="Registered: reference, mujoco"):
        backends.make("gazebo")
    assert issubclass(UnknownBackend, ValueError)


def test_missing_simulator_names_the_extra(monkeypatch):
    real = importlib.util.find_spec

    def fake(name, *a, **k):
        return None if name == "mujoco" else real(name, *a, **k)

    monkeypatch.setattr(importlib.util, "find_spec", fake)
    assert "mujoco" not in backends.available()
    with pytest.raises(BackendNotInstalled, match=r"pip install 'hfpc-suite\[mujoco\]'"):
        backends.make("mujoco")
    assert issubclass(BackendNotInstalled, ImportError)


def test_unknown_option_is_a_type_error(backend_name):
    with pytest.raises(TypeError):
        backends.make(backend_name, no_such_option=1)


@pytest.mark.parametrize("dt", [0.0, -1e-3, 0.1, float("nan")])
def test_bad_dt_rejected(backend_name, dt):
    with pytest.raises(ValueError, match="dt"):
        backends.make(backend_name, dt=dt)


def test_bad_contact_rejected(backend_name):
    with pytest.raises(ValueError, match="contact"):
        backends.make(backend_name, contact="plane")


def test_cli_list_prints_every_backend():
    out = subprocess.run([sys.executable, "-m", "backends", "list"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    for name in backends.registered():
        assert name in out.stdout
    assert "pinocchio" in out.stdout


def test_plant_state_is_a_copy(backend_name):
    p = backends.make(backend_name)
    try:
        q0 = np.array([0.0, -1.2, 1.4, -1.8, -1.5708, 0.0])
        p.reset(q0)
        st = p.state()
        st.q[:] = 99.0
        assert np.array_equal(p.state().q, q0)
    finally:
        p.close()
