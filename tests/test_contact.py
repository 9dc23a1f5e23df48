"""Contact model (38) and surface geometry."""
from __future__ import annotations

import math

import numpy as np
import pytest

from core.errors import InvalidParameter, InvalidShape
from core.force.contact import InclinedPlane, Plane, SplineSurface, contact_force, contact_force_scalar


def test_contact_force_values_and_gap():
    assert contact_force(0.054, 0.0, 3500.0, 10.0, 0.055) == 0.0  # free space
    assert contact_force(0.055, 1.0, 3500.0, 10.0, 0.055) == 0.0  # touching: x_m > x_e is strict
    assert contact_force(0.058, 0.1, 3500.0, 10.0, 0.055) == pytest.approx(3500 * 0.003 + 1.0, abs=1e-12)


def test_clamp_damping_cannot_pull():
    # withdrawing fast while slightly inside: literal (38) is negative, the clamped model is 0
    lit = contact_force(0.0551, -1.0, 3500.0, 10.0, 0.055, clamp=False)
    assert lit == pytest.approx(3500 * 1e-4 - 10.0, abs=1e-12) and lit < 0
    assert contact_force(0.0551, -1.0, 3500.0, 10.0, 0.055) == 0.0


def test_vectorised_matches_scalar_twin(rng):
    x = rng.uniform(0.05, 0.06, 200)
    v = rng.normal(0, 0.5, 200)
    f = contact_force(x, v, 3500.0, 20.0, 0.055)
    assert f.shape == (200,)
    twin = np.array([contact_force_scalar(a, b, 3500.0, 20.0, 0.055, True) for a, b in zip(x, v)])
    np.testing.assert_array_equal(f, twin)
    assert np.all(f >= 0)


def test_plane_distance_normal_and_wrench():
    pl = Plane([0, 0, 0.1], [0, 0, -2.0])  # material below z = 0.1
    np.testing.assert_allclose(pl.normal(None), [0, 0, -1], atol=0)
    assert pl.signed_distance([0.3, -0.2, 0.098]) == pytest.approx(0.002, abs=1e-15)
    assert pl.signed_distance([0, 0, 0.2]) == pytest.approx(-0.1, abs=1e-15)
    w = pl.contact_wrench([0, 0, 0.098], [0, 0, -0.01], 3500.0, 50.0)
    np.testing.assert_allclose(w, [0, 0, -(3500 * 0.002 + 50 * 0.01)], atol=1e-12)
    np.testing.assert_array_equal(pl.contact_wrench([0, 0, 0.2], [0, 0, 0], 3500.0, 50.0), np.zeros(3))


def test_inclined_plane_matches_rotated_plane():
    ang = math.radians(30)
    ip = InclinedPlane([0, 0, 0], ang, "y")
    n = ip.normal(None)
    np.testing.assert_allclose(n, [-math.sin(ang), 0, -math.cos(ang)], atol=1e-15)
    p = 0.003 * n  # 3 mm along the inward normal
    assert ip.signed_distance(p) == pytest.approx(0.003, abs=1e-15)
    with pytest.raises(InvalidParameter):
        InclinedPlane([0, 0, 0], ang, "w")


def test_spline_surface_reproduces_plane_and_curvature():
    x = np.linspace(-0.1, 0.1, 9)
    y = np.linspace(-0.1, 0.1, 7)
    X, Y = np.meshgrid(x, y, indexing="ij")
    flat = SplineSurface(x, y, 0.2 * X + 0.05)  # an inclined plane as a height field
    ref = Plane([0, 0, 0.05], np.array([0.2, 0, -1.0]))
    for p in ([0.013, 0.02, 0.05], [-0.04, 0.07, 0.03], [0.09, -0.05, 0.08]):
        # cubic spline of a linear function is exact -> distance equals the plane's to rounding
        assert flat.signed_distance(p) == pytest.approx(ref.signed_distance(p), abs=1e-13)
        np.testing.assert_allclose(flat.normal(p), ref.normal(p), atol=1e-12)
    # sphere cap of radius 0.5 m: the first-order distance differs from the exact one by O(d^2 / R)
    R = 0.5
    bowl = SplineSurface(x, y, np.sqrt(R**2 - X**2 - Y**2))
    p = np.array([0.02, 0.01, math.sqrt(R**2 - 0.02**2 - 0.01**2) - 0.002])
    exact = R - np.linalg.norm(p)
    assert bowl.signed_distance(p) == pytest.approx(exact, abs=2e-5)  # spline error ~1e-5 on a 25 mm grid
    assert bowl.normal(p)[2] < -0.99


def test_spline_rejects_bad_grid():
    with pytest.raises(InvalidShape):
        SplineSurface([0, 1, 2], [0, 1, 2, 3], np.zeros((3, 4)))
    with pytest.raises(InvalidParameter):
        SplineSurface([0, 2, 1, 3], [0, 1, 2, 3], np.zeros((4, 4)))
