"""The declared space: evidence quoted from the paper, claims registered, readings hashable and
stable, designs deterministic; the reading -> scenario mapping; the stiffness-entry wrapper."""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from backends.reference.force1d import ForcePlant1D, Ramp, run_force_1d
from core.errors import InvalidParameter
from core.force.controllers import make_force_controller
from core.force.params import ImpedanceParams
from paper_repro import calibration
from paper_repro.registry import load_claims
from paper_repro.sweep.apply import TS_PAPER, force_setup
from paper_repro.sweep.laws import StiffnessEntry
from paper_repro.sweep.space import AVIC_AXES, Reading, factorial, load_space, oat, random_design

PAPER = Path("/work/shared/paper/wei2026-hub-spoke-grinding.txt")
SPACE = load_space()


def _norm(s: str) -> str:
    return re.sub(r"\s+", " ", s).strip()


@pytest.mark.skipif(not PAPER.exists(), reason="paper text not on this machine")
def test_every_quote_occurs_in_the_paper():
    text = _norm(PAPER.read_text())
    missing = [(a.name, o, q) for a in SPACE.axes for o, _, q, _ in a.evidence if _norm(q) not in text]
    assert missing == []


def test_axes_options_literal_and_claims():
    assert len(SPACE.axes) >= 15
    ids = {c.claim_id for c in load_claims()}
    for a in SPACE.axes:
        assert 2 <= len(a.options) <= 5 and a.literal in a.options
        assert {o for o, *_ in a.evidence} == set(a.options)
        assert a.claims and set(a.claims) <= ids, a.name
    # the ambiguities the issue lists are all declared
    for name in ("avic_loss", "avic_eta", "avic_input", "activation", "avic_outputs", "avic_start", "xd_entry",
                 "target_inertia", "gain57", "regressor_units", "event_shape", "conv13", "smc_baseline",
                 "fig8_metric", "fig8_trajectory", "nftsmc_fig8", "dob_gain", "grinding_disturbance"):
        SPACE.axis(name)


def test_calibration_set_is_small_and_registered():
    claims = load_claims()
    validate = {c.claim_id for c in claims if c.simulable and c.role == "validate"}
    assert {c for c, _ in SPACE.calibration} <= validate  # rows drawn from validation rows (calset.py)
    assert len(SPACE.calibration) <= 0.2 * 2 * len(validate)


def test_reading_is_frozen_hashable_and_stable():
    lit = SPACE.literal()
    same = Reading.of(dict(reversed(list(lit.as_dict().items()))))
    assert same == lit and hash(same) == hash(lit) and same.rid == lit.rid
    with pytest.raises(AttributeError):
        lit.items = ()
    other = lit.replace(gain57="direct")
    assert other.rid != lit.rid and SPACE.deviations(other) == {"gain57": "direct"}
    with pytest.raises(InvalidParameter, match="gain57"):
        SPACE.check(lit.replace(gain57="nonsense"))


def test_designs():
    o = oat(SPACE)
    assert o[0] == SPACE.literal()
    assert len(o) == 1 + sum(len(a.options) - 1 for a in SPACE.axes)
    assert all(len(SPACE.deviations(r)) == 1 for r in o[1:])
    f = factorial(SPACE, AVIC_AXES)
    assert len(f) == int(np.prod([len(SPACE.axis(a).options) for a in AVIC_AXES])) == len(set(f))
    r1, r2 = random_design(SPACE, 15, 3), random_design(SPACE, 15, 3)
    assert r1 == r2 and len(set(r1)) == 15 and r1 != random_design(SPACE, 15, 4)
    for r in r1:  # random samples only options that run on at least one job of their axis
        for k, v in SPACE.deviations(r).items():
            a = SPACE.axis(k)
            assert any(a.runnable(v, j) for j in a.jobs)


def test_unimplemented_options_are_declared_not_run():
    # one option declared not runnable (on a copy of the space: the committed one may have none left)
    import dataclasses

    ax = SPACE.axis("avic_loss")
    opt, why = ax.options[1], "declared, not run (test)"
    space = dataclasses.replace(SPACE, axes=tuple(
        dataclasses.replace(a, not_implemented=((opt, why),)) if a.name == ax.name else a for a in SPACE.axes))
    (blk,) = space.not_run(space.literal().replace(**{ax.name: opt}), ax.jobs[0])
    assert blk == (ax.name, opt, why)
    assert SPACE.not_run(SPACE.literal().replace(**{ax.name: opt}), ax.jobs[0]) == []
    assert SPACE.not_run(SPACE.literal().replace(xd_entry="stiffness"), "fig10/force1d") == []
    assert SPACE.not_run(SPACE.literal().replace(xd_entry="stiffness"), "fig10/reference")


def test_mapping_of_parameters():
    cal = calibration.load()
    c = cal["conventions"]["inverse"]
    s = force_setup(SPACE.literal().replace(target_inertia="4", regressor_units="mm", avic_eta="1e-3",
                                            rate_unit="per_second", avic_start="zeta_floor"), cal)
    assert s.m == 4.0 and s.b == pytest.approx(2.0 * c["b"]) and s.k == c["k"]
    assert s.lambdas == pytest.approx((0.74e-6, 4.26e-6, 7.79))
    from core.force.rnn_kernels import step_rates

    avic = s("avic", 1e-3, "inverse")
    assert avic.rnn.rate_basis == "per_second" and avic.rnn.damping_floor == "closed_loop"
    assert avic.rnn.floor_reference == "absolute"  # zeta_floor
    eta_step, mom_step = step_rates(avic.rnn, 1e-3)
    assert eta_step == pytest.approx(1e-3 * 1e-3 / TS_PAPER) and mom_step == pytest.approx(0.05 ** 5)
    eta_step, mom_step = step_rates(s("avic", TS_PAPER, "inverse").rnn, TS_PAPER)
    assert eta_step == pytest.approx(1e-3) and mom_step == pytest.approx(0.05)  # = per step at 0.2 ms
    lit = force_setup(SPACE.literal(), cal)
    r = lit("avic", TS_PAPER, "inverse").rnn  # the main run's RNNParams defaults (identical initial impedance)
    assert (r.damping_floor, r.floor_reference, r.rate_basis) == ("closed_loop", "initial", "per_second")
    old = force_setup(SPACE.literal().replace(avic_start="impedance_floor", rate_unit="per_step"), cal)
    r = old("avic", TS_PAPER, "inverse").rnn
    assert (r.damping_floor, r.floor_reference, r.rate_basis, r.eta) == ("impedance", "absolute", "per_step", 1e-5)
    with pytest.raises(ValueError, match="convention"):
        lit("aic", TS_PAPER, "direct")
    from paper_repro.scenarios import fig10

    part, ctx = fig10.sweep_reading(SPACE.literal().replace(event_shape="ramp_0.05", gain57="direct"), cal,
                                    "force1d", None)
    assert part == "direct" and ctx.reading.shapes == ("ramp",) and ctx.reading.ramp == 0.05
    part, ctx = fig10.sweep_reading(SPACE.literal(), cal, "reference", None)
    assert part == "press" and ctx.reading.press_ramp == 0.0


def test_stiffness_entry_equals_feedthrough_for_constant_xd():
    dt, xd = TS_PAPER, 0.0595
    imp = ImpedanceParams(m=1.0, b=45.0, k=100.0)
    runs = []
    for wrap in (False, True):
        c = make_force_controller("basic", dt, impedance=imp, x_d=xd)
        df = run_force_1d(StiffnessEntry(c) if wrap else c, ForcePlant1D(), 15.0, 0.5, dt)
        runs.append(df["f_e"].to_numpy())
    assert np.max(np.abs(runs[0] - runs[1])) < 1e-9  # rounding only (same equation for constant x_d)


def test_stiffness_entry_filters_an_fd_step():
    cal = calibration.load()
    dt = TS_PAPER
    peaks = []
    for entry in ("feedthrough", "stiffness"):
        make = force_setup(SPACE.literal().replace(xd_entry=entry), cal)
        df = run_force_1d(make("aic", dt, "inverse"), ForcePlant1D(), Ramp(15.0, ((0.5, 0.0, 30.0),)), 1.2, dt)
        f, t = df["f_e"].to_numpy(), df["t"].to_numpy()
        peaks.append(float(np.max(f[t > 0.5])))
    # feedthrough passes the x_d step straight to x_c (about 30 N, no overshoot); through the
    # stiffness term the same step overshoots (the shape Fig. 10d shows)
    assert peaks[0] < 31.0 < peaks[1]
    assert all(math.isfinite(p) for p in peaks)


def test_position_loop_readings_reach_fig8_and_the_press(monkeypatch):
    from paper_repro.scenarios import fig8_9, fig10

    def fig8_ctx(r, cal):
        return fig8_9.sweep_reading(r, cal, "reference", "fig8_9")[1]

    seen = []
    real = fig8_9._controller

    def spy(name, model, ctx=None, *ref_dob):
        c = real(name, model, ctx, *ref_dob)
        seen.append((name, c))
        return c

    monkeypatch.setattr(fig8_9, "_controller", spy)
    monkeypatch.setattr(fig8_9, "T", 0.003)
    r = SPACE.literal().replace(smc_baseline="slope", conv13="reciprocal", nftsmc_fig8="m1_n1_h0.1")
    fig8_9.run("reference", "fig8_9", fig8_ctx(r, calibration.load()))
    params = {name: c.params for name, c in seen}
    assert np.allclose(params["smc"].c, 6.0) and np.allclose(params["smc"].h, 0.5)
    assert params["nftsmc"].convention == "reciprocal" and np.allclose(params["nftsmc"].h, 0.1)
    lit = fig8_ctx(SPACE.literal(), {}).reading
    assert lit.nftsmc == {} and lit.smc == {"c": 5.0, "h": 6.0}
    _, ctx = fig10.sweep_reading(r, calibration.load(), "reference", None)
    assert ctx.reading.nftsmc == {"convention": "reciprocal", "m": 1.0, "n": 1.0, "h": 0.1}


def test_incompatible_combinations_are_declared_not_run_and_match_force_setup():
    """Every [[incompatible]] pair of space.toml is listed as not run, and exactly those AVIC
    readings of the default factorial are the ones ForceSetup refuses (so the declaration and
    the laws cannot drift apart)."""
    from core.errors import InvalidParameter
    from paper_repro.sweep.space import AVIC_AXES, factorial

    cal = calibration.load()
    assert SPACE.incompatible
    axes = tuple(dict.fromkeys(AVIC_AXES + ("activation", "avic_outputs")))
    n_blocked = 0
    for r in factorial(SPACE, axes):
        blocked = [b for b in SPACE.not_run(r, "fig10/force1d") if "+" in b[0]]
        try:
            force_setup(r, cal)
            refused = False
        except InvalidParameter:
            refused = True
        assert refused == bool(blocked), (r.as_dict(), blocked)
        n_blocked += refused
    assert n_blocked > 0
