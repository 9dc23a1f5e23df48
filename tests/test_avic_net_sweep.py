"""The sweep's AVIC network readings (axes activation, avic_input, avic_outputs) map to the variant laws."""
from __future__ import annotations

import pytest

from core.errors import InvalidParameter
from core.force.controllers import AVICController
from core.force.variants.net import AVICNetController
from paper_repro import calibration
from paper_repro.sweep.apply import TS_PAPER, force_setup
from paper_repro.sweep.space import load_space

SPACE = load_space()
MINE = {"activation": ("gauss_amplitude", "cauchy", "rising"), "avic_input": ("e_edot", "Kd_Bd"),
        "avic_outputs": ("increments", "damping_only")}


@pytest.mark.parametrize("axis, option", [(a, o) for a, opts in MINE.items() for o in opts])
def test_reading_runs_the_variant_law(axis, option):
    cal = calibration.load()
    r = SPACE.literal().replace(**{axis: option})
    for job in SPACE.axis(axis).jobs:
        assert SPACE.not_run(r, job) == []  # runnable on the 1-DOF plant and the press
    s = force_setup(r, cal)
    fc = s("avic", TS_PAPER, "inverse")
    assert isinstance(fc, AVICNetController)
    act, inp, out = fc.kind.split("/")[1:]
    assert {"activation": act, "avic_input": inp, "avic_outputs": out}[axis] == option
    assert fc.rnn.n_in == (2 if inp != "dF" else 1) and fc.rnn.K_d0 == s.k and fc.rnn.B_d0 == s.b
    assert s("aic", TS_PAPER, "inverse").kind == "aic"  # AIC is unchanged by these axes


@pytest.mark.parametrize("avic_input", ["dF", "dF_dFdot"])
def test_literal_network_is_todays_avic(avic_input):
    s = force_setup(SPACE.literal().replace(avic_input=avic_input), calibration.load())
    fc = s("avic", TS_PAPER, "inverse")
    assert type(fc) is AVICController and fc.rnn.n_in == {"dF": 1, "dF_dFdot": 2}[avic_input]


_NETS = ({"activation": "cauchy"}, {"avic_input": "e_edot"}, {"avic_outputs": "increments"})
_LOSSES = ({"avic_loss": "lookahead_20ms"}, {"avic_outputs": "damping_map"})


@pytest.mark.parametrize("loss, net", [(lo, ne) for lo in _LOSSES for ne in _NETS if not set(lo) & set(ne)])
def test_loss_law_with_a_network_variant_is_refused(loss, net):
    """No declared law has both a loss reading and a network variant: the pair raises (the
    sweep records the reading as not runnable) instead of dropping one of the two options."""
    r = SPACE.literal().replace(**loss, **net)
    with pytest.raises(InvalidParameter, match="no declared law has both"):
        force_setup(r, calibration.load())
