"""core.process.spindle (speed -> spindle-vibration frequency) and core.process.signals (grinding claim metrics)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from core.errors import InvalidParameter
from core.process import ProcessDisturbance, Spindle
from core.process.profile import PROFILE_METRICS
from core.process.signals import half_p2p_domain, highpass, highpass_rms, rms_domain


def test_spindle_frequency_is_harmonic_times_rpm_over_60():
    assert Spindle().frequency == pytest.approx(10_000 / 60, rel=1e-15)
    assert Spindle(rpm=6000, harmonic=2).frequency == pytest.approx(200.0, rel=1e-15)
    d = Spindle(rpm=9000, force=0.3, phase=0.5).disturbance(waviness_amplitude=1e-5)
    assert isinstance(d, ProcessDisturbance)
    assert (d.spindle_frequency, d.spindle_force, d.phase, d.waviness_amplitude) == (150.0, 0.3, 0.5, 1e-5)
    assert d.active and not Spindle().disturbance().active  # force 0 = no vibration
    t = np.array([0.0, 1.5e-3, 0.0042])
    np.testing.assert_allclose(d.spindle(t), 0.3 * np.sin(2 * math.pi * 150.0 * t + 0.5), rtol=0, atol=1e-15)


@pytest.mark.parametrize("kw, name", [({"rpm": 0.0}, "rpm"), ({"rpm": 10_001.0}, "rpm"), ({"rpm": "fast"}, "rpm"),
                                      ({"force": -0.1}, "force"), ({"force": 51.0}, "force"),
                                      ({"harmonic": 0}, "harmonic"), ({"harmonic": 3}, "harmonic"),
                                      ({"harmonic": 1.5}, "harmonic"), ({"power": 400.0}, "power"),
                                      ({"power": 900.0}, "power")])
def test_spindle_rejects_bad_input(kw, name):
    with pytest.raises(InvalidParameter, match=name):
        Spindle(**kw)


def test_spindle_refuses_a_second_frequency():
    with pytest.raises(InvalidParameter, match="spindle_frequency"):
        Spindle().disturbance(spindle_frequency=10.0)
    with pytest.raises(TypeError):
        Spindle(speed=100.0)  # unknown keyword


T = np.arange(0, 4.0, 2e-3)  # 500 Hz, the long grinding traces' rate


def test_highpass_rms_of_a_sine_above_and_below_the_cut():
    # 4th-order Butterworth, applied forward and backward: power gain 1 / (1 + (f_c/f)^8)^2.
    mid = [[1.0, 3.0]]  # away from the trace ends (filter start-up)
    above = 0.7 * np.sin(2 * math.pi * 100.0 * T)  # 10 f_c: gain^2 = (1 + 1e-8)^-2
    assert highpass_rms(T, above, 10.0, mid) == pytest.approx(0.7 / math.sqrt(2), rel=1e-6)
    below = 0.7 * np.sin(2 * math.pi * 1.0 * T)  # f_c / 10: amplitude gain 1e-8
    assert highpass_rms(T, below, 10.0, mid) < 1e-6
    assert highpass_rms(T, below + above, 10.0, mid) == pytest.approx(0.7 / math.sqrt(2), rel=1e-6)
    assert PROFILE_METRICS["highpass_rms"] is highpass_rms  # registered for paper_repro.measure


def test_domain_metrics_exclude_intervals():
    x = np.where((T >= 1.0) & (T < 2.0), 5.0, 1.0) * np.sign(np.sin(2 * math.pi * 3.0 * T) + 1e-12)
    assert half_p2p_domain(T, x) == pytest.approx(5.0)
    assert half_p2p_domain(T, x, exclude=[[1.0, 2.0]]) == pytest.approx(1.0)
    assert rms_domain(T, x, t0=0.0, t1=0.99) == pytest.approx(1.0)
    assert rms_domain(T, x, t0=1.0, t1=1.99) == pytest.approx(5.0)


def test_signal_metrics_reject_bad_input():
    x = np.sin(T)
    with pytest.raises(InvalidParameter, match="f_c"):
        highpass(T, x, 300.0)  # above the 250 Hz Nyquist frequency
    with pytest.raises(InvalidParameter, match="t"):
        highpass(np.concatenate([T[:10], T[11:]]), np.delete(x, 10), 10.0)  # non-uniform
    with pytest.raises(InvalidParameter, match="x"):
        highpass(T, np.full(T.size, np.nan), 10.0)
    with pytest.raises(InvalidParameter, match="windows"):
        highpass_rms(T, x, 10.0, [[5.0, 6.0]])  # no sample
    with pytest.raises(InvalidParameter, match="windows"):
        highpass_rms(T, x, 10.0, [[2.0, 1.0]])
    with pytest.raises(InvalidParameter, match="domain"):
        half_p2p_domain(T, x, t0=0.0, t1=1.0, exclude=[[0.0, 1.5]])
    with pytest.raises(InvalidParameter, match="exclude"):
        rms_domain(T, x, exclude=[[1.0]])
