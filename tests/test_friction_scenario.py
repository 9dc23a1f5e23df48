"""The friction scenario's nominal runs are the Figs. 8-9 and grinding runs (so the mismatch is the only change).

Bitwise: the same plant, controller, disturbances and step order.  If this fails after a change to
``paper_repro/scenarios/fig8_9.py`` or ``grinding.py``, ``paper_repro/scenarios/friction.py`` must
follow it (it mirrors their set-up with the plant friction as the one difference).
"""
from __future__ import annotations

import numpy as np

from paper_repro.scenarios import fig8_9 as f89
from paper_repro.scenarios import friction as fr
from paper_repro.scenarios import grinding as gr
from paper_repro.scenarios.context import RunContext


def test_nominal_fig8_9_runs_are_the_fig8_9_scenario_runs():
    trace = f89.run("reference", "fig8_9", RunContext()).traces["fig8_9_reference"]
    for ctrl, _ in fr.F89_CTRLS:
        got = fr.fig8_9_emax(fr.run_fig8_9("reference", ctrl, "nominal"))
        np.testing.assert_array_equal(got, trace[f"emax_{ctrl}"].to_numpy(),
                                      err_msg=f"friction.run_fig8_9({ctrl!r}) no longer mirrors the fig8_9 scenario")


def test_nominal_grinding_run_is_the_grinding_scenario_avic_run():
    got = fr.run_grinding("reference", "nominal")
    ref, _ = gr._run("reference", "avic", gr.T_LONG, RunContext())
    cols = ["t"] + [f"q{j}" for j in range(1, 7)] + [f"e{j}" for j in range(1, 7)] + ["f_n"]
    np.testing.assert_array_equal(got[cols].to_numpy(), ref[cols].to_numpy(),
                                  err_msg="friction.run_grinding no longer mirrors grinding._run (AVIC)")


def test_unmodelled_torque_is_the_difference_of_the_two_models():
    from core.plant_models import FrictionParams, StribeckFriction, friction_torque, stribeck_torque

    t = np.array([0.0, 10.0, 40.0])
    qd = np.array([[0.0] * 6, [0.05, -0.1, 0.2, 0.0, 1.0, -0.02], [0.3] * 6])
    got = fr.unmodelled_torque(t, qd)
    for k in range(3):
        d = stribeck_torque(qd[k], t[k], StribeckFriction.mismatch_ur5()) - friction_torque(qd[k],
                                                                                         FrictionParams.ur5_like())
        assert got[k] == np.max(np.abs(d))
    assert got[0] == 0.0 and got[1] > 0.1
