"""The compiled 1-DOF loop (backends.reference.force1d_kernel) is bitwise the readable loop."""
import numpy as np
import pytest

from backends.reference.force1d import (
    COLUMNS,
    EnvironmentEvent,
    ForcePlant1D,
    Ramp,
    SensorModel,
    ServoModel,
    run_force_1d,
)
from core.errors import InvalidParameter, SimulationDiverged
from core.force.controllers import make_force_controller
from core.force.paper.twin import PaperLawTwin
from core.force.params import ContactParams

CASES = [
    dict(kind="avic", events=(EnvironmentEvent(0.3, 0.0, k_e=5500.0),), fd=15.0, servo=ServoModel(),
         sensor=SensorModel()),
    dict(kind="aic", events=(EnvironmentEvent(0.2, 0.1, x_e=0.056),), fd=Ramp(15.0, ((0.3, 0.05, 20.0),)),
         servo=ServoModel("servo", load_mass=2.0), sensor=SensorModel(noise_std=0.05, resolution=0.05, delay_steps=2,
                                                                       seed=4)),
    dict(kind="basic", events=(EnvironmentEvent(0.25, 0.0, b_e=20.0),), fd=lambda t: 10.0 + 5.0 * (t > 0.2),
         servo=ServoModel("servo"), sensor=SensorModel(noise_std=0.1, resolution=0.0, delay_steps=1, seed=1)),
]


@pytest.mark.parametrize("case", CASES, ids=[c["kind"] for c in CASES])
def test_compiled_loop_is_bitwise_the_python_loop(case):
    dt = 2e-4
    plant = ForcePlant1D(contact=ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055), events=case["events"],
                         servo=case["servo"], sensor=case["sensor"])
    frames = [run_force_1d(make_force_controller(case["kind"], dt), plant, case["fd"], 0.5, dt, compiled=c)
              for c in (True, False)]
    a, b = (f.to_numpy() for f in frames)
    assert list(frames[0].columns) == list(COLUMNS)
    assert np.array_equal(a, b)
    assert np.max(a[:, COLUMNS.index("f_e")]) > 1.0  # the loop did press


def test_other_controllers_take_the_python_loop():
    dt = 1e-3
    plant = ForcePlant1D(contact=ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055))
    a = run_force_1d(PaperLawTwin("aic", dt), plant, 15.0, 0.2, dt)
    b = run_force_1d(make_force_controller("aic", dt), plant, 15.0, 0.2, dt)
    assert np.max(np.abs(a.to_numpy() - b.to_numpy())) < 1e-9  # the twin controllers agree (test_force_controllers)


def test_controller_dt_mismatch_is_rejected():
    plant = ForcePlant1D()
    with pytest.raises(InvalidParameter, match="controller.dt"):
        run_force_1d(make_force_controller("avic", 2e-4), plant, 15.0, 0.1, 1e-3)
    with pytest.raises(InvalidParameter, match="controller"):
        run_force_1d(None, plant, 15.0, 0.1, 1e-3)


def test_divergence_is_raised_from_the_compiled_loop():
    plant = ForcePlant1D(contact=ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055), servo=ServoModel("servo"), v0=1e308)
    with pytest.raises(SimulationDiverged):
        run_force_1d(make_force_controller("aic", 1e-3), plant, 15.0, 0.1, 1e-3)
