"""The F/T sensor's measurement range (issue 15 item 7): saturation of the force channels.

The paper's sensor has "a typical measurement range of +-200 N" (Sec. 5); the sensor model
(:class:`core.plant_models.SensorParams`, ``force_range``) saturates each measured force
component there, in the readable twin (:class:`ForceSensor`) and the compiled plant step alike.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import backends
from core.errors import InvalidParameter
from core.force.contact import InclinedPlane
from core.hybrid import GrindingTask, HybridController
from core.model import RobotModel
from core.params import DOBParams, NFTSMCParams
from core.plant_models import ForceSensor, SensorParams
from core.runner import run_closed_loop
from paper_repro.scenarios.common import force_controller


def test_default_range_is_the_papers_200_N():
    assert SensorParams().force_range == 200.0
    assert SensorParams.ideal().force_range == 200.0  # 'ideal' = noise-free, unquantised, undelayed


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, "200", True, None])
def test_bad_range_is_a_typed_error(bad):
    with pytest.raises(InvalidParameter, match="force_range"):
        SensorParams(force_range=bad)


def test_readable_sensor_clips_force_channels_only():
    s = ForceSensor(SensorParams(resolution=0.05, force_range=200.0), 6)
    out = s.sample(np.array([250.0, -300.0, 199.98, 500.0, -500.0, 1.0])).copy()
    assert out[0] == 200.0 and out[1] == -200.0
    assert out[2] == pytest.approx(200.0)  # quantised to 0.05 first: 199.98 -> 200.0, within range
    assert list(out[3:]) == [500.0, -500.0, 1.0]  # torques: no range stated, not saturated
    s = ForceSensor(SensorParams(resolution=0.0, force_range=math.inf), 6)
    assert s.sample(np.array([1e4, 0, 0, 0, 0, 0]))[0] == 1e4


def _press(sensor, f_d, T=0.6, k_e=3500.0):
    """AIC pressing a horizontal plane on the reference plant (the Fig. 10 press set-up, shorter)."""
    dt = 1e-3
    centre = np.array([0.50, 0.11, 0.20])
    surf = InclinedPlane(centre, 0.0, "y")
    task = GrindingTask.press(surf, centre, f_d=f_d, duration=T, standoff=0.0)
    model = RobotModel()
    ctrl = HybridController(model, task, force_controller("aic", dt, "inverse"), NFTSMCParams.paper_fig8(),
                            DOBParams(), dt=dt)
    with backends.make("reference", dt=dt, contact=backends.Contact(surf, k_e, 0.0), sensor=sensor) as plant:
        return run_closed_loop(plant, ctrl, T, task.initial_configuration(model))


def test_compiled_plant_saturates_the_measured_force():
    """A 60 N press with a 40 N range: the true force passes 40 N, the measured one never does."""
    df = _press(SensorParams(noise_std=0.0, resolution=0.0, force_range=40.0), 60.0)
    f_true = df[["fx_true", "fy_true", "fz_true"]].to_numpy()
    f_meas = df[["fx", "fy", "fz"]].to_numpy()
    assert np.max(np.abs(f_true)) > 40.0
    assert np.max(np.abs(f_meas)) <= 40.0
    assert np.any(np.abs(f_meas) == 40.0)


def test_default_runs_are_bitwise_unchanged_below_the_range():
    """The default 200 N range leaves a run whose forces stay below it bit-identical to the same run
    without any range (so the committed scenarios, all below 40 N, are unchanged)."""
    kw = dict(noise_std=0.05, resolution=0.05, delay_steps=1, seed=3)
    a = _press(SensorParams(**kw), 25.0)
    b = _press(SensorParams(**kw, force_range=math.inf), 25.0)
    assert float(np.max(np.abs(a[["fx_true", "fy_true", "fz_true"]].to_numpy()))) < 200.0
    assert a.equals(b)
