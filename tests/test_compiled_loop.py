"""The whole closed loop as one compiled call (core.compiled_loop) against the per-step loop.

The compiled loop runs the same floating-point operations in the same order as
``run_closed_loop(..., compiled=False)`` (the same compiled hybrid step, the same compiled
plant step, the engine through the same Python method), so the two logs must agree
BITWISE: every column, every row, with noise, resolution, delay, friction, ramped joint and
wrench disturbances, a scenario event changing the contact, a non-plane surface and a
``log_every`` > 1.
"""
import numpy as np
import pytest

import backends
from core.errors import InvalidParameter, SimulationDiverged
from core.force.contact import SplineSurface
from core.force.controllers import make_force_controller
from core.hybrid import GrindingTask, HybridController
from core.model import RobotModel
from core.params import DOBParams, NFTSMCParams
from core.plant_models import FrictionParams, SensorParams
from core.runner import Disturbance, run_closed_loop

T = 0.4


@pytest.fixture(scope="module")
def setup():
    model = RobotModel()
    task = GrindingTask.spoke(f_d=25.0, t_approach=0.1)
    return model, task, task.initial_configuration(model)


def _ctrl(model, task, law="avic"):
    return HybridController(model, task, make_force_controller(law, 1e-3),
                            NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5), DOBParams(Y=20.0))


def _plant(surface, k_e=3500.0):
    return backends.make("reference", dt=1e-3, contact=backends.Contact(surface, k_e=k_e),
                         sensor=SensorParams(noise_std=0.05, resolution=0.05, delay_steps=2, seed=3),
                         friction=FrictionParams.ur5_like())


def _both(setup, surface=None, law="avic", **kw):
    model, task, q0 = setup
    out = []
    for compiled in (False, True):
        plant = _plant(task.surface if surface is None else surface)
        df = run_closed_loop(plant, _ctrl(model, task, law), T, q0, compiled=compiled, **kw)
        out.append((df, plant))
    return out


def _equal(a, b):
    assert list(a.columns) == list(b.columns)
    np.testing.assert_array_equal(a.to_numpy(), b.to_numpy())


DIST = [Disturbance(0.15, 0.1, wrench=[0, 0, 10.0, 0, 0, 0.5], ramp=0.02),
        Disturbance(0.2, 0.15, tau=[1.0, 0, -0.5, 0, 0, 0.1])]


@pytest.mark.parametrize("law", ["basic", "aic", "avic"])
def test_bitwise_with_disturbances(setup, law):
    (a, pa), (b, pb) = _both(setup, law=law, disturbances=DIST, log_every=3)
    _equal(a, b)
    assert pa.t == pb.t
    np.testing.assert_array_equal(pa.state().q, pb.state().q)
    np.testing.assert_array_equal(pa.tool_wrench(), pb.tool_wrench())
    assert float(a["fz_true"].abs().max()) > 1.0  # the run reached contact


def test_bitwise_with_event_and_spline(setup):
    """A contact change from on_step (k_e stiffens) on a spline height field (NEED_CONTACT path)."""
    _, task, _ = setup
    n, p0 = task.surface._n, task.surface.point
    x = p0[0] + np.linspace(-0.3, 0.3, 13)
    y = p0[1] + np.linspace(-0.3, 0.3, 13)
    X, Y = np.meshgrid(x, y, indexing="ij")
    surf = SplineSurface(x, y, p0[2] - (n[0] * (X - p0[0]) + n[1] * (Y - p0[1])) / n[2])
    seen = []

    def on_step(k, t, pl):
        seen.append(k)
        if k == 200:
            pl.contact = backends.Contact(surf, k_e=5000.0)

    (a, _), (b, _) = _both(setup, surface=surf, on_step=on_step)
    _equal(a, b)
    assert seen == list(range(int(round(T / 1e-3)))) * 2


def test_exception_in_event_propagates(setup):
    model, task, q0 = setup

    def boom(k, t, pl):
        if k == 5:
            raise KeyError("event")

    with pytest.raises(KeyError):
        run_closed_loop(_plant(task.surface), _ctrl(model, task), T, q0, on_step=boom, compiled=True)


def test_divergence_is_raised_the_same(setup):
    model, task, q0 = setup
    msgs = []
    for compiled in (False, True):
        plant = backends.make("reference", dt=1e-3, contact=backends.Contact(task.surface), qd_max=0.05)
        with pytest.raises(SimulationDiverged) as e:
            run_closed_loop(plant, _ctrl(model, task), T, q0, compiled=compiled)
        msgs.append((type(e.value), str(e.value)))
    assert msgs[0] == msgs[1]


def test_compiled_true_needs_a_fused_controller(setup):
    model, task, q0 = setup
    ctrl = HybridController(model, task, make_force_controller("avic", 1e-3),
                            NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5), DOBParams(Y=20.0),
                            mode="joint_literal")
    with pytest.raises(InvalidParameter, match="compiled"):
        run_closed_loop(_plant(task.surface), ctrl, T, q0, compiled=True)
    with pytest.raises(InvalidParameter, match="compiled"):
        run_closed_loop(_plant(task.surface), _ctrl(model, task), T, q0, compiled="yes")
