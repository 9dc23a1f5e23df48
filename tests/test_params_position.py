"""Validation of the position-loop parameter dataclasses (core.params)."""
import dataclasses

import numpy as np
import pytest

from core.errors import InvalidParameter
from core.params import DOBParams, NFTSMCParams, PIDParams, SMCParams

GOOD = dict(gamma1=6.0, gamma2=1.3, K1=5.0, K2=5.0)

BAD_NFTSMC = [
    ("gamma2", 1.0), ("gamma2", 2.0), ("gamma2", 0.5), ("gamma2", float("nan")),
    ("gamma1", 1.2),                       # gamma1 must exceed gamma2 = 1.3
    ("gamma1", [6, 6, 6, 6, 6, 1.0]),      # one joint violates gamma1 > gamma2
    ("K1", 0.0), ("K1", -1.0), ("K2", 0.0), ("K2", float("inf")),
    ("m", 0.0), ("n", -2.0),
    ("h", 0.0), ("h", 1.0), ("h", 1.5),
    ("kappa", 0.0), ("kappa", 1.0),
    ("phi", 0.0), ("phi", -0.01),
    ("K1", [1.0, 2.0]),                    # wrong length
    ("K1", np.ones((6, 6))),               # non-diagonal matrix
    ("K1", "five"),
    ("dof", 0), ("dof", 2.5),
    ("convention", "inverse"), ("switching", "tanh"),
]


@pytest.mark.parametrize("name,value", BAD_NFTSMC)
def test_nftsmc_bad(name, value):
    kw = dict(GOOD)
    kw[name] = value
    with pytest.raises(InvalidParameter) as info:
        NFTSMCParams(**kw)
    assert name in str(info.value)


@pytest.mark.parametrize("cls,kw,name", [
    (DOBParams, dict(Y=0.0), "Y"),
    (DOBParams, dict(Y=-3.0), "Y"),
    (DOBParams, dict(Y=np.array([[1.0, 2.0], [2.0, 1.0]]), dof=2), "Y"),   # indefinite
    (DOBParams, dict(Y=np.array([[1.0, 0.5], [0.0, 1.0]]), dof=2), "Y"),   # not symmetric
    (DOBParams, dict(Y=np.eye(3), dof=2), "Y"),
    (PIDParams, dict(Kp=0.0, Kd=5.0), "Kp"),
    (PIDParams, dict(Kp=6.0, Kd=-5.0), "Kd"),
    (PIDParams, dict(Kp=6.0, Kd=5.0, Ki=-1.0), "Ki"),
    (SMCParams, dict(c=0.0), "c"),
    (SMCParams, dict(h=-6.0), "h"),
    (SMCParams, dict(switching="sig"), "switching"),
    (SMCParams, dict(delta=0.0), "delta"),
    (SMCParams, dict(kappa=1.0), "kappa"),
])
def test_other_bad(cls, kw, name):
    with pytest.raises(InvalidParameter) as info:
        cls(**kw)
    assert name in str(info.value)


@pytest.mark.parametrize("bad", [dict(sigma=0.0, zeta_M=1.0, beta=1.0), dict(sigma=1.0, zeta_M=-1.0, beta=1.0),
                                 dict(sigma=1.0, zeta_M=1.0, beta=0.0)])
def test_from_bounds_bad(bad):
    with pytest.raises(InvalidParameter) as info:
        DOBParams.from_bounds(**bad)
    assert [k for k, v in bad.items() if v <= 0][0] in str(info.value)


@pytest.mark.parametrize("cls", [NFTSMCParams, DOBParams, PIDParams, SMCParams])
def test_unknown_keyword(cls):
    with pytest.raises(TypeError):
        cls(**GOOD, bogus=1) if cls is NFTSMCParams else cls(bogus=1)


def test_scalar_broadcast_and_frozen():
    p = NFTSMCParams(**GOOD)
    assert p.K1.shape == (6,) and np.all(p.K1 == 5.0)
    assert p.m.shape == (6,) and np.all(p.m == 5.0)        # documented default
    assert np.all(p.h == 0.5) and np.all(p.kappa == 0.5) and np.all(p.phi == 0.01)
    with pytest.raises(ValueError):
        p.K1[0] = 1.0                                       # read-only array
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.K1 = 1.0


def test_conventions_and_diag_input():
    lit = NFTSMCParams(**GOOD)
    rec = NFTSMCParams(**{**GOOD, "K1": np.diag([2.0] * 6)}, convention="reciprocal")
    np.testing.assert_array_equal(lit.k1, lit.K1)
    np.testing.assert_array_equal(rec.k1, 0.5)
    assert rec.packed().shape == (10, 6)


def test_dob_from_bounds_and_rate():
    p = DOBParams.from_bounds(sigma=2.0, zeta_M=3.0, beta=4.0, dof=2)
    np.testing.assert_array_equal(p.Y, np.diag([1.5 + 8.0] * 2))   # c = zeta_M/2 + beta*sigma
    assert p.guaranteed_rate(2.0, 3.0) == pytest.approx(8.0, rel=1e-14)  # = 2 beta
    full = DOBParams(Y=np.array([[3.0, 1.0], [1.0, 2.0]]), dof=2)
    assert full.Y.shape == (2, 2)


def test_paper_presets():
    assert NFTSMCParams.paper_fig8().gamma1[0] == 6.0
    assert PIDParams.paper_fig8().Kd[5] == 6.0
    assert NFTSMCParams.paper_fig7().dof == 1
