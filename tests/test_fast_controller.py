"""The compiled joint controller equals the readable DOB-NFTSMC controller."""
from __future__ import annotations

import numpy as np
import pytest

import backends
from core.errors import InvalidParameter
from core.model import RobotModel
from core.params import DOBParams, NFTSMCParams
from core.position.controller import DOBTrackingController
from core.position.fast import CompiledJointController, TabulatedReference
from core.runner import run_closed_loop

Q0 = np.array([0.0, -1.2, 1.4, -1.8, -1.5708, 0.0])


def ref(t):
    a = np.array([0.2, 0.15, 0.15, 0.2, 0.2, 0.3])
    w = 2 * np.pi * 0.5
    return Q0 + a * np.sin(w * t), a * w * np.cos(w * t), -a * w * w * np.sin(w * t)


@pytest.mark.parametrize("switching", ["fal", "sgn"])
def test_same_trace_as_readable_controller(switching):
    model = RobotModel()
    p = NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5, switching=switching)
    dob = DOBParams(Y=20.0)
    tab = TabulatedReference.from_function(ref, 1.0, 1e-3)
    a = run_closed_loop(backends.make("reference"), DOBTrackingController(model, "nftsmc", p, dob, tab), 0.5, Q0)
    b = run_closed_loop(backends.make("reference"), CompiledJointController(model, p, dob, tab), 0.5, Q0)
    cols = [f"tau{i}" for i in range(1, 7)]
    # same algebra; only the model-term recursions differ (round-off ~1e-13 N m, amplified by the loop)
    np.testing.assert_allclose(a[cols].values, b[cols].values, rtol=0, atol=1e-8)
    assert float(np.max(np.abs(a[cols].values))) > 1.0


def test_rejects_bad_reference():
    model = RobotModel()
    with pytest.raises(InvalidParameter, match="reference"):
        CompiledJointController(model, NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5), DOBParams(), ref)
