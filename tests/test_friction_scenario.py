"""The friction scenario's nominal runs are the Figs. 8-9 and grinding runs (so the mismatch is the only change).

Bitwise: the same plant, controller, disturbances and step order.  If this fails after a change to
``paper_repro/scenarios/fig8_9.py`` or ``grinding.py``, ``paper_repro/scenarios/friction.py`` must
follow it (it mirrors their set-up with the plant friction as the one difference).
"""
from __future__ import annotations

import numpy as np

import backends
from core.model import RobotModel
from core.runner import Disturbance, run_closed_loop
from paper_repro.scenarios import fig8_9 as f89
from paper_repro.scenarios import friction as fr
from paper_repro.scenarios import grinding as gr


def test_nominal_fig8_9_run_is_the_fig8_9_scenario_run():
    from core.plant_models import FrictionParams

    got = fr.run_fig8_9("reference", "nftsmc", "nominal")
    with backends.make("reference", dt=f89.DT, friction=FrictionParams.ur5_like()) as plant:
        ref = run_closed_loop(plant, f89._controller("nftsmc", RobotModel()), f89.T, f89.reference(0.0)[0] + f89.OFFSET,
                              disturbances=[Disturbance(f89.T_DIST, f89.D_DIST, tau=f89.TAU_DIST)])
    np.testing.assert_array_equal(got.to_numpy(), ref.to_numpy(),
                                  err_msg="friction.run_fig8_9 no longer mirrors the fig8_9 scenario's run")


def test_nominal_grinding_run_is_the_grinding_scenario_avic_run():
    got = fr.run_grinding("reference", "nominal")
    ref, _ = gr._run("reference", "avic", gr.T_LONG, {})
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
