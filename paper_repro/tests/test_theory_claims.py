"""Issue 15 items 1, 2, 3 and 6: the theory scenario, the two Fig. 10 claims, the Fig. 5 activation curve.

The verdicts themselves come from the run (``python -m paper_repro run``); these tests check that the
recipes compute what their rows say, on signals whose answer is known in closed form, and that the
bounds the scenario compares with are core.theory's.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from core.theory import sliding_time
from paper_repro import scenarios
from paper_repro.measure import METRICS, Measurement, evaluate
from paper_repro.registry import load_claims
from paper_repro.scenarios import _fig10_theory, theory
from paper_repro.scenarios.context import RunContext

NEW = ("theory.reaching_time_35", "theory.sliding_time_37", "theory.observer_finite_time",
       "theory.global_asymptotic", "theory.estimator_asymptotic", "eq52.zero_ss_error",
       "fig10c.avic.ss_unchanged", "fig5.activation.inverse_trend")


def test_new_rows_are_registered_with_a_tolerance_and_name_their_property_test():
    claims = {c.claim_id: c for c in load_claims()}
    for cid in NEW:
        c = claims[cid]  # expect: recorded from the last run (scripts/record_expect.py), a regression record only
        assert c.tolerance != "none" and c.tol_reason
    for cid in NEW[:5]:
        assert "property_tests/test_p0" in claims[cid].note  # the hypothesis campaign that probes it


def test_decay_rate_ratio_tells_exponential_from_finite_time():
    t = np.linspace(0.0, 2.0, 200001)
    f = METRICS["decay_rate_ratio"]
    assert f(t, np.exp(-20.0 * t)) == pytest.approx(1.0, rel=1e-3)  # log-linear: constant rate
    tf = 1.0
    x = np.clip(1.0 - t / tf, 0.0, None) ** 2  # finite time, |x| ~ (t_f - t)^2: 10^(1/2) per decade
    assert f(t, x) > 10.0
    assert math.isnan(f(t, np.exp(-t)))  # never below 1e-12 in the window


def test_first_entry_rank_corr_and_abs_diff():
    t = np.linspace(0.0, 1.0, 1001)
    assert METRICS["first_entry"](t, 1.0 - t, threshold=0.25, offset=0.5) == pytest.approx(0.25)
    assert METRICS["first_entry"](t, 1.0 + t, threshold=0.5) == math.inf
    x = np.linspace(-3.0, 3.0, 601)
    assert METRICS["rank_corr_abs"](x, np.exp(-x * x)) == pytest.approx(-1.0)
    assert METRICS["rank_corr_abs"](x, x * x) == pytest.approx(1.0)
    df = pd.DataFrame({"t": t, "a": np.full_like(t, 0.3), "b": np.full_like(t, -0.5)})
    m = Measurement("fig10c.avic.ss_unchanged", "force1d", "x", ("a", "b"), "steady_state_error",
                    {"target": 0.0, "window": 0.2}, "abs_diff")
    assert evaluate(df, m) == pytest.approx(0.2)


def test_fig10_helper_measures_the_ss_error_of_each_case():
    t = np.round(np.arange(0.0, 3.0 + 1e-9, 1e-3), 12)
    err = {"a": 0.2, "b": 0.1, "c": 0.7, "d": -0.4}
    runs = {}
    for c, e in err.items():
        fd = np.full_like(t, 30.0 if c == "d" else 15.0)
        runs[c] = {"aic": (t, fd + e, pd.DataFrame({"f_d": fd})),
                   "avic": (t, fd + e / 10.0, pd.DataFrame({"f_d": fd}))}
    from paper_repro.scenarios.common import Result

    r = Result()
    _fig10_theory.emit(r, "force1d", "primary", "x", runs, "fig10_1d")
    vals = {m.claim_id: evaluate(r.traces[m.trace], m) for m in r.measurements}
    assert vals["eq52.zero_ss_error"] == pytest.approx(0.7)  # the worst case
    assert vals["fig10c.avic.ss_unchanged"] == pytest.approx(0.05)  # |0.07 - 0.02|
    bad = {c: (t[:-1], *v[1:]) for c, v in runs["b"].items()}
    with pytest.raises(ValueError, match="time axis"):
        _fig10_theory.emit(Result(), "force1d", "primary", "y", {**runs, "b": bad}, "fig10_1d")


@pytest.fixture(scope="module")
def theory_run():
    return scenarios.module("theory").run("model", "theory", RunContext())


def test_theory_scenario_measures_every_claim_against_core_theory(theory_run):
    r = theory_run
    got = {(m.claim_id, m.variant) for m in r.measurements}
    assert got == {(c, "primary") for c in theory.CLAIMS} | {("theory.estimator_asymptotic", "direct")}
    by = {m.claim_id: m for m in r.measurements if m.variant == "primary"}
    assert by["theory.reaching_time_35"].kwargs["offset"] == r.info["reaching"]["bound_36_s"]
    assert by["theory.sliding_time_37"].kwargs["offset"] == sliding_time(1.0, 6.0, 5.0, 3.0, 1.5)
    assert r.info["reaching"]["nu_max"] <= 1.0  # inside P02's discrete-time region
    for m in r.measurements:
        v = evaluate(r.traces[m.trace], m)
        assert math.isfinite(v), m.claim_id
    # the estimator's Lyapunov function (54) never increases (beyond round-off) on either gain convention
    for conv in ("inverse", "direct"):
        assert r.info["estimator"][conv]["max_step_increase_rel"] <= 1e-12


def test_simulated_loop_is_the_compiled_law_stepped_by_hand():
    """The scenario's 1-DOF loop is the compiled NFTSMC law on edd = u: a hand-stepped twin agrees."""
    from core.params import NFTSMCParams
    from core.position._kernels import make_scratch, nftsmc_kernel

    p = NFTSMCParams(**theory.REACH)
    t, e, ed, s = theory.simulate(p, 1.0, -0.5, 1e-4, 0.01)
    E, ED = np.array([1.0]), np.array([-0.5])
    z, M, ss, tau, sc = np.zeros(1), np.ones((1, 1)), np.zeros(1), np.zeros(1), make_scratch(1)
    for k in range(t.size):
        nftsmc_kernel(E, ED, z, M, z, z, np.ascontiguousarray(p.packed()), p.switching_code, ss, tau, sc)
        assert e[k] == E[0] and s[k] == ss[0]
        ED[0] += 1e-4 * tau[0]
        E[0] += 1e-4 * ED[0]


def test_fig5_activation_curve_is_the_network_in_use():
    mod = scenarios.module("fig5_activation")
    r = mod.run("model", "fig5", RunContext())
    df = r.traces["fig5_activation"]
    c = np.asarray(r.info["activation"]["centres"])
    b = np.asarray(r.info["activation"]["widths"])
    x = df["t"].to_numpy()
    for i in range(c.size):
        assert np.allclose(df[f"h_{i}"], np.exp(-(x - c[i]) ** 2 / (2.0 * b[i] ** 2)), rtol=0, atol=1e-15)
    assert df["t"].iloc[0] == -30.0 and df["t"].iloc[-1] == 30.0
    assert mod.FIGURES == ("fig5",) and scenarios.module("fig5_impedance_sweep").FIGURES == ("fig5_impedance_sweep",)
