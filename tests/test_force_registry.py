"""The force-law registry (core/force/registry.py): a law registered in one file runs in the compiled
1-DOF loop, the fused hybrid kernel and the sweep, with no other file edited; and the AVIC learning
rate has one unit (per second) from space.toml to the kernel."""
from __future__ import annotations

import math
from decimal import Decimal

import numpy as np
import pytest
from numba import njit

import backends
from backends.reference.force1d import ForcePlant1D, run_force_1d
from backends.reference.force1d_kernel import law_of
from core.errors import InvalidParameter
from core.force import registry
from core.force.contact import Plane
from core.force.controllers import LAWS, make_force_controller
from core.force.impedance import semi_implicit_step
from core.force.law import H_DT, KernelForceLaw, adaptive_begin, commit, force_layout
from core.force.params import ContactParams, EstimatorParams, RNNParams
from core.force.rnn_kernels import step_rates
from core.hybrid import GrindingTask, HybridController
from core.model import RobotModel
from core.params import DOBParams, NFTSMCParams
from core.runner import run_closed_loop
from paper_repro import calibration
from paper_repro.sweep.apply import PER_STEP_MOMENTUM, TS_PAPER, ForceSetup, force_setup
from paper_repro.sweep.space import load_space

# ----------------------------------------------------------------------------- a toy law, one "file"
TOY = force_layout("toy", (("k", 1), ("b", 1)))
T_K, T_B = TOY.offsets("k", "b")


@njit(cache=True)
def toy_step(buf, f_meas, x_m, xd_m, f_d):
    """AIC's estimator and reference with a unit-mass impedance of its own (k, b)."""
    ok, contact, bh, kh, th, e_f, x_d, df, e, ed = adaptive_begin(buf, f_meas, x_m, xd_m, f_d)
    if not ok:
        return math.nan
    e1, ed1 = semi_implicit_step(e, ed, df, 1.0, buf[T_B], buf[T_K], buf[H_DT])
    return commit(buf, x_d, e1, ed1, bh, kh, th, e_f, buf[T_K], buf[T_B], 1.0, df, contact)


class ToyLaw(KernelForceLaw):
    kind = "toy_registry_law"
    layout = TOY
    compiled_step = toy_step

    def __init__(self, dt, estimator=None, rnn=None):
        self.dt = float(dt)
        self.estimator = EstimatorParams() if estimator is None else estimator
        self.rnn = rnn
        self.reset(math.nan, math.nan)

    def _fill(self, v):
        ep = self.estimator
        v.gamma_b[0], v.gamma_k[0], v.gamma_t[0] = ep.gammas
        v.k_min[0], v.threshold[0] = ep.k_min, ep.contact_threshold
        v.b_hat[0], v.k_hat[0], v.theta_hat[0] = ep.b_e0, ep.k_e0, ep.theta0
        v.k[0], v.b[0] = 150.0, 70.0


@pytest.fixture()
def toy():
    registry.register(ToyLaw, sweep={"avic_loss": {"toy_loss": None}})
    yield ToyLaw
    registry.unregister(ToyLaw.kind)


DT = 2e-4
PLANT = ForcePlant1D(contact=ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055), x0=0.05)


def test_registered_law_is_in_laws_and_runs_in_the_compiled_1dof_loop(toy):
    assert LAWS[toy.kind] is toy and isinstance(make_force_controller(toy.kind, DT), toy)
    assert law_of(toy(DT)) is not None  # the compiled loop's own copy for this law
    a = run_force_1d(toy(DT), PLANT, 15.0, 0.3, DT, compiled=True)
    b = run_force_1d(toy(DT), PLANT, 15.0, 0.3, DT, compiled=False)
    assert a.equals(b) and a.f_e.max() > 5.0


def test_unregistered_law_runs_through_the_readable_loop(toy):
    registry.unregister(toy.kind)
    assert law_of(toy(DT)) is None and toy.kind not in LAWS
    registry.register(toy, sweep={"avic_loss": {"toy_loss": None}})


def test_registered_law_runs_fused_in_the_hybrid_kernel(toy):
    model = RobotModel()
    plane = Plane([0.5, 0.11, 0.20], [0.0, 0.0, -1.0])

    def run(staged):
        task = GrindingTask.press(plane, [0.5, 0.11, 0.20], f_d=15.0, duration=0.3)
        ctrl = HybridController(model, task, toy(1e-3), NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5),
                                DOBParams(Y=20.0), dt=1e-3)
        fused = ctrl.fused
        ctrl.fused = not staged and fused
        plant = backends.make("reference", dt=1e-3, contact=backends.Contact(plane, k_e=3500.0))
        return run_closed_loop(plant, ctrl, 0.3, task.initial_configuration(model)), fused

    fused_run, fused = run(staged=False)
    staged_run, _ = run(staged=True)
    assert fused and fused_run.equals(staged_run) and fused_run.f_n.max() > 1.0


def test_registered_law_is_a_sweep_option(toy):
    assert registry.sweep_options("avic_loss")["toy_loss"] == (toy.kind, None)
    setup = force_setup(load_space().literal(), calibration.load())
    ctrl = ForceSetup(**{**setup.__dict__, "loss": "toy_loss"})("avic", DT, setup.conv)
    assert type(ctrl) is toy and ctrl.estimator.k_e0 == setup.k_e0
    with pytest.raises(InvalidParameter, match="toy_loss"):
        ForceSetup(**{**setup.__dict__, "loss": "no_such_loss"})


def test_a_kind_or_option_is_registered_once(toy):
    class Other(ToyLaw):
        pass

    with pytest.raises(InvalidParameter, match="taken"):
        registry.register(Other)
    Other.kind = "toy_other"
    with pytest.raises(InvalidParameter, match="toy_loss"):
        registry.register(Other, sweep={"avic_loss": {"toy_loss": None}})
    assert registry.register(toy) is toy  # the same class again: no-op


# ----------------------------------------------------------------------------- one unit per parameter
def test_avic_rate_is_per_second_from_space_to_kernel_and_bitwise_the_former_per_step_values():
    space = load_space()
    lit = space.literal()
    assert float(lit["avic_eta"]) == RNNParams().eta  # the default, in one unit
    cal = calibration.load()
    for opt, former_step in (("0.05", 1e-5), ("0.5", 1e-4), ("5", 1e-3)):
        r = lit.replace(avic_eta=opt)
        rnn = force_setup(r, cal)("avic", TS_PAPER, lit["gain57"]).rnn
        assert rnn.eta == float(opt) and rnn.rate_basis == "per_second"
        # the kernel's per-step rate at 0.2 ms: the same float64 as the former per-step option
        assert step_rates(rnn, TS_PAPER)[0] == former_step
        # and the former chain (per-step option -> Decimal division -> per second) gave the same eta
        assert float(Decimal(repr(former_step)) / Decimal(repr(TS_PAPER))) == rnn.eta
        ps = force_setup(r.replace(rate_unit="per_step"), cal)("avic", TS_PAPER, lit["gain57"]).rnn
        assert (ps.eta, ps.momentum, ps.rate_basis) == (former_step, PER_STEP_MOMENTUM, "per_step")
    assert RNNParams().momentum == TS_PAPER / math.log(1.0 / PER_STEP_MOMENTUM)  # the former conversion, bitwise
    assert np.isclose(math.exp(-TS_PAPER / RNNParams().momentum), PER_STEP_MOMENTUM, rtol=1e-15)


def test_every_built_in_law_names_an_importable_readable_twin():
    for kind in ("basic", "aic", "avic", "avic_lookahead", "avic_rtrl", "avic_refmodel", "avic_dampmap", "avic_net"):
        twin = registry.twin_class(kind)
        assert twin is not None and twin.__name__.endswith("Twin"), kind
