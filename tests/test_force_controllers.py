"""Force controllers (basic impedance, AIC, AVIC) on the 1-DOF reference force plant."""
from __future__ import annotations

import math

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
from core.errors import SimulationDiverged
from core.force.controllers import (
    AICController,
    AVICController,
    BasicImpedanceController,
    make_force_controller,
)
from core.force.paper.twin import PaperLawTwin
from core.force.params import ContactParams, ImpedanceParams
from core.metrics import steady_state_error
from paper_repro.scenarios.fig10_1d import fig10_scenario

DT = 2e-4


@pytest.fixture(scope="module")
def scen_a_runs():
    sc = fig10_scenario("a")
    return sc, {k: sc.run(k) for k in ("aic", "avic")}


def test_aic_and_avic_reach_fd_on_scenario_a(scen_a_runs):
    sc, runs = scen_a_runs
    m_aic, m_avic = ({"ss_error": steady_state_error(runs[k]["t"], runs[k]["f_e"], 15.0, window=0.2)}
                     for k in ("aic", "avic"))
    # AIC with the literal gains gamma = 1/lambda keeps a residual of a few tenths of a newton (section 7)
    assert m_aic["ss_error"] < 0.5
    # AVIC lowers K_d (route (46)) and removes most of it
    assert m_avic["ss_error"] < 0.1
    assert m_avic["ss_error"] < m_aic["ss_error"]
    for df in runs.values():
        assert list(df.columns) == list(COLUMNS) and df.columns[0] == "t"
        assert len(df) == int(round(sc.T / sc.dt))
        assert np.all(np.isfinite(df.to_numpy()))
        assert df["f_e"].max() < 2 * 15.0  # no violent impact from the touching start
    assert runs["aic"]["K_d"].nunique() == 1 and runs["avic"]["K_d"].nunique() > 100


@pytest.mark.parametrize("kind", ["basic", "aic", "avic"])
def test_kernel_trace_equals_readable_reference(kind):
    sc = fig10_scenario("b", t_event=0.15, ramp=0.1, T=0.35)
    df_k = sc.run(controller=make_force_controller(kind, DT, estimator=sc.estimator))
    df_r = sc.run(controller=PaperLawTwin(kind, DT, estimator=sc.estimator))
    for col in COLUMNS:
        a, b = df_k[col].to_numpy(), df_r[col].to_numpy()
        scale = max(1.0, float(np.max(np.abs(b))))
        # 1750 closed-loop steps; differences are summation-order rounding only (relative 1e-12 of the column)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * scale, err_msg=col)
    if kind == "avic":
        assert df_k["K_d"].std() > 1.0  # the network really adapted inside the compared window


def test_bitwise_determinism_and_seed_dependence():
    sc = fig10_scenario("c", t_event=0.2, ramp=0.1, T=0.5)
    sensor = SensorModel(noise_std=0.1, resolution=0.05, delay_steps=1, seed=3)
    servo = ServoModel("servo", bandwidth_hz=40.0, damping=0.7, load_mass=5.0)
    runs = [sc.run("avic", servo=servo, sensor=sensor).to_numpy() for _ in range(2)]
    assert np.array_equal(runs[0], runs[1])
    other = sc.run("avic", servo=servo, sensor=SensorModel(noise_std=0.1, resolution=0.05, delay_steps=1, seed=4))
    assert not np.array_equal(runs[0], other.to_numpy())


def test_basic_impedance_steady_state_matches_eq45():
    ip = ImpedanceParams(m=1.0, b=60.0, k=100.0)
    x_d = 0.056
    plant = ForcePlant1D(ContactParams(3500.0, 0.0, 0.055))
    df = run_force_1d(BasicImpedanceController(DT, ip, x_d=x_d), plant, 15.0, 3.0, DT)
    pred = ip.k * (3500.0 * (x_d - 0.055) - 15.0) / (ip.k + 3500.0)  # (45)
    # closed-loop poles -30 +- 52j and the slow free-space phase are long gone after 3 s; semi-implicit
    # Euler has the exact equilibrium of (40), so only rounding remains
    assert df["f_e"].iloc[-1] - 15.0 == pytest.approx(pred, abs=1e-6)
    assert df["x_d"].nunique() == 1


def test_sensor_quantisation_and_delay():
    plant = ForcePlant1D(ContactParams(), sensor=SensorModel(resolution=0.05, delay_steps=1))
    df = run_force_1d(AICController(DT), plant, 15.0, 0.3, DT)
    q = df["f_meas"].to_numpy() / 0.05
    np.testing.assert_allclose(q, np.round(q), atol=1e-9)  # multiples of 0.05 N
    fe = df["f_e"].to_numpy()
    np.testing.assert_allclose(df["f_meas"].to_numpy()[1:], 0.05 * np.floor(fe[:-1] / 0.05 + 0.5), atol=1e-12)


def test_environment_ramp_and_step():
    ev = (EnvironmentEvent(0.1, 0.2, k_e=5500.0), EnvironmentEvent(0.5, 0.0, x_e=0.065))
    pl = ForcePlant1D(ContactParams(3500.0, 0.0, 0.055), events=ev)
    assert pl.environment(0.05) == (3500.0, 0.0, 0.055)
    assert pl.environment(0.2)[0] == pytest.approx(4500.0, abs=1e-9)
    assert pl.environment(0.49) == (5500.0, 0.0, 0.055)
    assert pl.environment(0.5)[2] == 0.065
    r = Ramp(15.0, ((1.0, 0.5, 30.0),))
    assert (r(0.99), r(1.25), r(2.0)) == (15.0, 22.5, 30.0)


def test_servo_tracks_and_lags():
    sc = fig10_scenario("a", T=1.0)
    ideal = sc.run("aic")
    servo = sc.run("aic", servo=ServoModel("servo", bandwidth_hz=50.0, damping=0.7))
    # a 50 Hz servo is much faster than the ~10 Hz force loop: same steady force within 5 mN
    assert abs(ideal["f_e"].iloc[-1] - servo["f_e"].iloc[-1]) < 5e-3
    assert not np.array_equal(ideal["x_m"].to_numpy(), servo["x_m"].to_numpy())
    np.testing.assert_array_equal(ideal["x_m"].to_numpy()[1:], ideal["x_c"].to_numpy()[:-1])  # ideal: x_m = x_c


def test_non_finite_force_raises_simulation_diverged():
    for c in (AICController(DT), AVICController(DT)):
        c.reset(0.055, 0.0)
        c.step(1.0, 0.0553, 0.0, 15.0)
        with pytest.raises(SimulationDiverged):
            c.step(math.nan, 0.0553, 0.0, 15.0)


def test_unstable_loop_raises_instead_of_nan():
    # m = 1e-3 kg on k_e = 1e6 N/m: dt * sqrt(k_e / m) = 6 > 2 -> the discrete loop explodes
    ip = ImpedanceParams(m=1e-3, b=0.0, k=0.0)
    plant = ForcePlant1D(ContactParams(1e6, 0.0, 0.055), clamp=False)
    with pytest.raises(SimulationDiverged):
        run_force_1d(AICController(DT, ip), plant, 15.0, 2.0, DT)


def test_reset_restores_initial_state():
    c = AVICController(DT)
    c.reset(0.055, 0.0)
    th0 = c.theta
    for _ in range(500):
        c.step(20.0, 0.06, 0.0, 15.0)
    assert not np.array_equal(c.theta, th0) and c.k_e_hat != 3000.0
    c.reset(0.055, 0.0)
    np.testing.assert_array_equal(c.theta, th0)
    assert (c.k_e_hat, c.K_d, c.B_d) == (3000.0, 100.0, 60.0)
    sig = c.signals
    assert set(sig) >= {"x_d", "e", "K_d", "B_d", "k_e_hat", "x_e_hat", "b_e_hat"}
