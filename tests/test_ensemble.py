"""Ensembles (backends.reference.ensemble): every lane is bitwise the single run of its seed."""
import dataclasses

import numpy as np
import pytest

import backends
from backends.reference.ensemble import run_ensemble, run_force_1d_ensemble
from backends.reference.force1d import EnvironmentEvent, ForcePlant1D, Ramp, SensorModel, ServoModel, run_force_1d
from core.errors import InvalidParameter
from core.force.controllers import make_force_controller
from core.force.paper.twin import PaperLawTwin
from core.force.params import ContactParams

DT = 1e-3
SEEDS = [3, 11, 0, 42, 7]


def _plant():
    return ForcePlant1D(contact=ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055),
                        events=(EnvironmentEvent(0.2, 0.05, x_e=0.056),), servo=ServoModel("servo"),
                        sensor=SensorModel(noise_std=0.1, resolution=0.05, delay_steps=1, seed=1))


def _single(ctrl, plant, seed, fd, T=0.4):
    p = dataclasses.replace(plant, sensor=dataclasses.replace(plant.sensor, seed=seed))
    return run_force_1d(ctrl, p, fd, T, DT).to_numpy()


@pytest.mark.parametrize("parallel", [True, False])
@pytest.mark.parametrize("kind", ["aic", "avic"])
def test_lanes_are_the_single_runs(kind, parallel):
    plant, fd = _plant(), Ramp(15.0, ((0.25, 0.05, 20.0),))
    frames = run_force_1d_ensemble(make_force_controller(kind, DT), plant, fd, 0.4, DT, SEEDS, parallel=parallel)
    assert len(frames) == len(SEEDS)
    for s, f in zip(SEEDS, frames):
        np.testing.assert_array_equal(f.to_numpy(), _single(make_force_controller(kind, DT), plant, s, fd))
    assert not np.array_equal(frames[0]["f_meas"], frames[1]["f_meas"])  # the seeds differ


def test_lanes_of_readings_that_differ_in_numbers():
    from core.force.params import ImpedanceParams

    plant = _plant()
    ctrls = [make_force_controller("aic", DT, impedance=ImpedanceParams(b=b)) for b in (50.0, 80.0, 120.0)]
    frames = run_force_1d_ensemble(ctrls, plant, 15.0, 0.3, DT, [1, 1, 1])
    for b, f in zip((50.0, 80.0, 120.0), frames):
        ref = _single(make_force_controller("aic", DT, impedance=ImpedanceParams(b=b)), plant, 1, 15.0, T=0.3)
        np.testing.assert_array_equal(f.to_numpy(), ref)
    assert not np.array_equal(frames[0]["x_c"], frames[2]["x_c"])


def test_other_controllers_run_one_by_one():
    plant = _plant()
    frames = run_force_1d_ensemble(PaperLawTwin("aic", DT), plant, 15.0, 0.2, DT, [2, 5])
    for s, f in zip((2, 5), frames):
        p = dataclasses.replace(plant, sensor=dataclasses.replace(plant.sensor, seed=s))
        np.testing.assert_array_equal(f.to_numpy(),
                                      run_force_1d(PaperLawTwin("aic", DT), p, 15.0, 0.2, DT).to_numpy())


def test_bad_seeds():
    for bad in ([], "12", [1.5], [-1], 3):
        with pytest.raises(InvalidParameter):
            run_force_1d_ensemble(make_force_controller("aic", DT), _plant(), 15.0, 0.2, DT, bad)
    with pytest.raises(InvalidParameter):
        run_force_1d_ensemble([make_force_controller("aic", DT)] * 2, _plant(), 15.0, 0.2, DT, [1, 2, 3])


def test_threaded_ensemble_of_the_6dof_loop():
    """run_ensemble over the compiled reference loop: each lane is its seed's serial run."""
    from core.force.controllers import make_force_controller as mk
    from core.hybrid import GrindingTask, HybridController
    from core.model import RobotModel
    from core.params import DOBParams, NFTSMCParams
    from core.plant_models import SensorParams
    from core.runner import run_closed_loop

    model = RobotModel()
    task = GrindingTask.spoke(f_d=25.0, t_approach=0.1)
    q0 = task.initial_configuration(model)

    def one(seed):
        plant = backends.make("reference", dt=1e-3, contact=backends.Contact(task.surface),
                              sensor=SensorParams(noise_std=0.05, resolution=0.05, delay_steps=1, seed=seed))
        ctrl = HybridController(model, task, mk("avic", 1e-3), NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5),
                                DOBParams(Y=20.0))
        return run_closed_loop(plant, ctrl, 0.3, q0).to_numpy()

    seeds = [4, 9, 4]
    got = run_ensemble(one, seeds, workers=2)
    for s, g in zip(seeds, got):
        np.testing.assert_array_equal(g, one(s))
    np.testing.assert_array_equal(got[0], got[2])
    assert not np.array_equal(got[0], got[1])
    with pytest.raises(InvalidParameter):
        run_ensemble(one, [1], workers=0)


def test_idle_workers_follow_the_load(monkeypatch):
    """The ensembles' default lanes: every usable core on an idle machine, one when the load fills the cores."""
    from backends.reference import ensemble

    monkeypatch.setattr(ensemble, "default_workers", lambda: 2)
    monkeypatch.setattr(ensemble.os, "getloadavg", lambda: (0.3, 0.0, 0.0))
    assert ensemble.idle_workers() == 2
    monkeypatch.setattr(ensemble.os, "getloadavg", lambda: (1.4, 0.0, 0.0))  # the caller's own core
    assert ensemble.idle_workers() == 2
    monkeypatch.setattr(ensemble.os, "getloadavg", lambda: (2.0, 0.0, 0.0))
    assert ensemble.idle_workers() == 1
    monkeypatch.setattr(ensemble.os, "getloadavg", lambda: (9.0, 0.0, 0.0))
    assert ensemble.idle_workers() == 1
