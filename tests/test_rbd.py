"""The compiled serial-chain kernel equals Pinocchio (the model) to round-off."""
from __future__ import annotations

import numpy as np
import pytest

from core._rbd import SerialChainKernel
from core.errors import InvalidParameter
from core.model import RobotModel


@pytest.fixture(scope="module")
def pair():
    m = RobotModel()
    return m, SerialChainKernel(m.model, m.tool_id)


def test_terms_equal_pinocchio(pair, rng):
    m, k = pair
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 6)
        qd = rng.uniform(-3, 3, 6)
        k.terms(q, qd)
        # different recursions (composite-body vs CRBA, world-frame vs spatial RNEA): round-off only
        np.testing.assert_allclose(k.M, m.mass(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(k.nle, m.nle(q, qd), rtol=0, atol=1e-12)
        p, R = m.fk(q)
        np.testing.assert_allclose(k.p_tool, p, rtol=0, atol=1e-14)
        np.testing.assert_allclose(k.R_tool, R, rtol=0, atol=1e-14)
        np.testing.assert_allclose(k.J, m.jacobian(q), rtol=0, atol=1e-14)
        k.kinematics(q)
        np.testing.assert_array_equal(k.J_k, k.J)
        np.testing.assert_array_equal(k.p_tool_k, k.p_tool)


def test_zero_gravity_model(rng):
    m = RobotModel(gravity=(0.0, 0.0, 0.0))
    k = SerialChainKernel(m.model, m.tool_id)
    q = rng.uniform(-np.pi, np.pi, 6)
    k.terms(q, np.zeros(6))
    np.testing.assert_allclose(k.nle, 0.0, atol=1e-15)


def test_rejects_frame_not_on_last_joint():
    m = RobotModel()
    with pytest.raises(InvalidParameter, match="tool_frame"):
        SerialChainKernel(m.model, m.model.getFrameId("upper_arm_link"))


def test_packed_kernels_equal_unpacked(pair, rng):
    from core._rbd import buffer_size, kin_packed, pack_model, packed_views, terms_packed

    m, k = pair
    MD = pack_model(k)
    B = np.zeros(buffer_size(6))
    views = packed_views(B, 6)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 6)
        qd = rng.uniform(-3, 3, 6)
        qk = rng.uniform(-np.pi, np.pi, 6)
        k.terms(q, qd)
        terms_packed(q, qd, MD, B)
        kin_packed(qk, MD, B)
        np.testing.assert_array_equal(views["M"], k.M)
        np.testing.assert_array_equal(views["nle"], k.nle)
        np.testing.assert_array_equal(views["J"], k.J)
        np.testing.assert_array_equal(views["p_tool"], k.p_tool)
        k.kinematics(qk)
        np.testing.assert_array_equal(views["J_k"], k.J_k)
        np.testing.assert_array_equal(views["R_tool_k"], k.R_tool_k)
