"""Friction (2) and the sensor model."""
from __future__ import annotations

import numpy as np
import pytest

from core.errors import InvalidParameter
from core.model import RobotModel
from core.plant_models import ForceSensor, FrictionParams, SensorParams, friction_torque


def test_friction_formula_and_oddness():
    fp = FrictionParams(f_c=1.0, f_v=0.5, f_o=0.2, eps=0.05, dof=3)
    qd = np.array([-1.0, 0.0, 2.0])
    expected = (1.0 + 0.2) * np.tanh(qd / 0.05) + 0.5 * qd
    np.testing.assert_allclose(friction_torque(qd, fp), expected, rtol=1e-15)
    np.testing.assert_allclose(friction_torque(-qd, fp), -friction_torque(qd, fp), rtol=1e-15)


def test_ur5_like_friction_is_explicitly_stable_at_1khz(rng):
    m = RobotModel()
    fp = FrictionParams.ur5_like()
    worst = np.zeros(6)
    for _ in range(100):
        worst = np.maximum(worst, fp.explicit_stability_margin(np.diag(m.mass(m.random_configuration(rng))), 1e-3))
    assert np.all(worst < 1.0)


def test_sensor_quantises_delays_and_is_reproducible():
    s = ForceSensor(SensorParams(noise_std=0.0, resolution=0.05, delay_steps=1))
    a = s.sample(np.array([1.02, 0, 0, 0, 0, 0])).copy()  # sample() returns an internal buffer
    b = s.sample(np.array([2.0, 0, 0, 0, 0, 0])).copy()
    assert a[0] == 0.0  # one-cycle delay: nothing measured yet
    assert b[0] == pytest.approx(1.0)  # 1.02 quantised to the 0.05 N grid
    n1 = ForceSensor(SensorParams(noise_std=0.1, resolution=0.0, seed=3))
    n2 = ForceSensor(SensorParams(noise_std=0.1, resolution=0.0, seed=3))
    x = [n1.sample(np.zeros(6)).copy() for _ in range(5)]
    y = [n2.sample(np.zeros(6)).copy() for _ in range(5)]
    np.testing.assert_array_equal(np.array(x), np.array(y))
    assert np.std(np.array(x)) > 0.01


@pytest.mark.parametrize("cls, kwargs, name", [
    (FrictionParams, {"f_c": -1.0}, "f_c"),
    (FrictionParams, {"f_v": np.nan}, "f_v"),
    (FrictionParams, {"f_o": [1.0, 2.0]}, "f_o"),
    (FrictionParams, {"eps": 0.0}, "eps"),
    (SensorParams, {"noise_std": -0.1}, "noise_std"),
    (SensorParams, {"resolution": np.inf}, "resolution"),
    (SensorParams, {"delay_steps": -1}, "delay_steps"),
    (SensorParams, {"delay_steps": 1.5}, "delay_steps"),
])
def test_bad_parameters(cls, kwargs, name):
    with pytest.raises(InvalidParameter, match=name):
        cls(**kwargs)


def test_unknown_keyword():
    with pytest.raises(TypeError):
        FrictionParams(fc=1.0)
