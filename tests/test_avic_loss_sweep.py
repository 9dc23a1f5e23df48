"""The sweep's avic_loss / avic_outputs=damping_map options select the AVIC loss force laws (issue 8)."""
from __future__ import annotations

import pytest

from core.errors import InvalidParameter
from core.force.controllers import AVICController
from core.force.variants.dampmap import AVICDampingMap
from core.force.variants.lookahead import AVICLookahead
from core.force.variants.refmodel import AVICRefModel
from core.force.variants.rtrl import AVICRTRL
from paper_repro import calibration
from paper_repro.sweep.apply import TS_PAPER, force_setup
from paper_repro.sweep.space import load_space

SPACE = load_space()


@pytest.mark.parametrize("loss, cls, tau", [("one_step", AVICController, None), ("lookahead_10ms", AVICLookahead, 0.01),
                                            ("lookahead_20ms", AVICLookahead, 0.02), ("full_gradient", AVICRTRL, None),
                                            ("reference_model", AVICRefModel, None)])
def test_avic_loss_option_selects_its_law(loss, cls, tau):
    cal = calibration.load()
    r = SPACE.literal().replace(avic_loss=loss)
    assert SPACE.not_run(r, "fig10/force1d") == [] and SPACE.not_run(r, "fig10/reference") == []
    setup = force_setup(r, cal)
    ctrl = setup("avic", TS_PAPER, setup.conv)
    lit = force_setup(SPACE.literal(), cal)("avic", TS_PAPER, setup.conv)
    # only the law moves (repr: the params hold numpy arrays, which == cannot compare)
    assert type(ctrl) is cls and repr(ctrl.rnn) == repr(lit.rnn) and repr(ctrl.estimator) == repr(lit.estimator)
    if tau is not None:
        assert ctrl.law.tau == tau
    if cls is AVICRefModel:
        assert (ctrl.law.zeta_m, ctrl.law.omega_m) == (1.0, 30.0)
    assert type(setup("aic", TS_PAPER, setup.conv)).__name__ == "AICController"  # AIC untouched


def test_damping_map_option_selects_its_law_and_refuses_other_losses():
    cal = calibration.load()
    r = SPACE.literal().replace(avic_outputs="damping_map", avic_eta="0.5")
    assert SPACE.not_run(r, "fig10/force1d") == []
    setup = force_setup(r, cal)
    ctrl = setup("avic", TS_PAPER, setup.conv)
    assert type(ctrl) is AVICDampingMap and ctrl.rnn.eta == 0.5  # the reading's avic_eta, per second as given
    assert ctrl.views().map_b0[0] == ctrl.rnn.B_d0 == setup.b
    with pytest.raises(InvalidParameter, match="loss"):
        force_setup(r.replace(avic_loss="full_gradient"), cal)
    for opt in ("increments", "damping_only"):  # avic-net's options: runnable, another law
        assert SPACE.not_run(SPACE.literal().replace(avic_outputs=opt), "fig10/force1d") == []
