"""Metrics on signals whose values are known in closed form."""
from __future__ import annotations

import math

import numpy as np
import pytest

from core import metrics
from core.errors import InvalidParameter

t = np.linspace(0.0, 5.0, 50001)  # dt = 1e-4: closed-form values below hold to ~1e-4


def second_order_step(zeta=0.3, wn=10.0, final=15.0):
    wd = wn * math.sqrt(1 - zeta**2)
    phi = math.acos(zeta)
    return final * (1 - np.exp(-zeta * wn * t) / math.sqrt(1 - zeta**2) * np.sin(wd * t + phi))


def test_overshoot_of_second_order_step():
    zeta = 0.3
    y = second_order_step(zeta)
    expected = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))  # 37.2 %
    assert metrics.overshoot_pct(t, y, 15.0) == pytest.approx(expected, abs=1e-3)
    assert metrics.peak(t, y) == pytest.approx(15 * (1 + expected / 100), abs=1e-4)


def test_settling_time_first_order():
    tau = 0.2
    y = 10 * (1 - np.exp(-t / tau))
    # |y - 10| <= 0.2 <=> exp(-t/tau) <= 0.02 <=> t >= tau ln 50
    assert metrics.settling_time(t, y, 10.0) == pytest.approx(tau * math.log(50), abs=2e-4)
    # measured from an event at 0.1 s
    assert metrics.settling_time(t, y, 10.0, t_event=0.1) == pytest.approx(tau * math.log(50) - 0.1, abs=2e-4)


def test_settling_time_inf_when_never_settles():
    y = np.sin(2 * np.pi * t)
    assert metrics.settling_time(t, y, 0.5) == math.inf


def test_steady_state_error_and_rms():
    y = 15.0 + 0.27 + 0 * t
    assert metrics.steady_state_error(t, y, 15.0) == pytest.approx(0.27, abs=1e-12)
    e = np.sin(2 * np.pi * t)
    assert metrics.rms_error(t, e) == pytest.approx(1 / math.sqrt(2), abs=1e-4)
    assert metrics.max_abs_error(t, e) == pytest.approx(1.0, abs=1e-6)


def test_chattering_index_separates_switching_from_smooth():
    smooth = np.sin(2 * np.pi * t)
    switching = smooth + 0.5 * np.sign(np.sin(2 * np.pi * 2000 * t + 0.1))
    ci_s = metrics.chattering_index(t, smooth)
    ci_w = metrics.chattering_index(t, switching)
    assert ci_s < 1e-5  # (2 pi)^2 dt^2 * mean|sin| ~ 2.5e-7
    assert ci_w > 0.1


def test_time_to_reach():
    e = np.exp(-t)
    assert metrics.time_to_reach(t, e, 1e-2) == pytest.approx(math.log(100), abs=2e-4)


def test_bad_inputs():
    with pytest.raises(InvalidParameter, match="band"):
        metrics.settling_time(t, t, 1.0, band=0.0)
    with pytest.raises(InvalidParameter, match="x"):
        metrics.peak(t, t[:-1])
    with pytest.raises(InvalidParameter, match="target"):
        metrics.overshoot_pct(t, t, 0.0, initial=0.0)
