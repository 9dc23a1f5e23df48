"""core.process: Preston's law, the removal map, profile statistics, process disturbances.

Tolerances:
* float rounding: the map is a sum of at most ~4e6 positive terms per cell set, each a
  product of a few correctly rounded factors, so the relative error of any total is
  below n eps ~ 4e6 * 2.2e-16 ~ 1e-9; ``RTOL_ROUND = 1e-9``.
* time sampling of a moving patch: a point on the path is covered by ``L / (u dt)``
  steps, +-1, so an interior depth differs from the continuous ``k_p F v / (W u)`` by
  at most ``u dt / L`` relative (the patch edges fall between samples).
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from core.errors import InvalidParameter, InvalidShape
from core.force.contact import Plane
from core.process import (
    K_P_BAND,
    K_P_DEFAULT,
    PathCoordinate,
    PrestonParams,
    ProcessDisturbance,
    ProcessSurface,
    RemovalGrid,
    _kernels,
    apply_roughness_hook,
    band_lengths,
    centre_profile,
    patch_size,
    peripheral_speed,
    relative_speed,
    removal_map,
    removal_rate,
    removed_volume,
    segment_std,
)
from core.process.profile import PROFILE_METRICS

RTOL_ROUND = 1e-9


def _grid():
    return RemovalGrid(-0.01, 0.05, ds=1e-4, w_half=10e-3, dw=1e-3)


def test_default_is_inside_the_literature_band():
    p = PrestonParams()
    assert p.k_p == K_P_DEFAULT and p.in_literature_band
    assert K_P_BAND == (1e-10, 1e-9)
    assert peripheral_speed(p) == pytest.approx(2 * math.pi * 10_000 / 60 * 0.025, rel=1e-15)


def test_closed_form_stationary_constant_force_and_speed():
    """Constant F, v for T seconds with the tool at rest: depth = k_p (F/A) v T under the whole patch."""
    p = PrestonParams(k_p=4e-10, patch_length=2e-3, patch_width=4e-3)
    g = _grid()
    n, dt, F = 2000, 1e-3, 25.0
    v = relative_speed(p, np.zeros(n))
    d = removal_map(g, p, np.zeros(n), np.zeros(n), np.full(n, F), v, dt)
    expect = p.k_p * F / (2e-3 * 4e-3) * peripheral_speed(p) * n * dt
    s, w = g.s_centres, g.w_centres
    inside = (np.abs(s) < 1e-3 - 1e-9)[:, None] & (np.abs(w) < 2e-3 - 1e-9)[None, :]
    np.testing.assert_allclose(d[inside], expect, rtol=RTOL_ROUND)
    assert np.all(d[~inside & ~((np.abs(s) <= 1e-3 + 1e-9)[:, None] & (np.abs(w) <= 2e-3 + 1e-9)[None, :])] == 0)
    assert removal_rate(p, F, v[0]) == pytest.approx(expect / (n * dt), rel=1e-15)


def test_closed_form_moving_patch_depth():
    """Feed u: interior depth = k_p F v_rel / (W u) within the sampling bound u dt / L."""
    p = PrestonParams(patch_length=2e-3, patch_width=10e-3)
    g = _grid()
    dt, u, F = 1e-3, 0.01, 20.0
    t = np.arange(4000) * dt
    s = u * t
    v = relative_speed(p, np.full(t.size, u))
    d = centre_profile(g, removal_map(g, p, s, np.zeros_like(s), np.full(t.size, F), v, dt))
    sc = g.s_centres
    interior = (sc > 0.005) & (sc < 0.035)
    expect = p.k_p * F * v[0] / (10e-3 * u)
    np.testing.assert_allclose(d[interior], expect, rtol=u * dt / 2e-3)


@pytest.mark.parametrize("contact", ["line", "hertz"])
def test_linear_in_k_p_and_force(contact):
    rng = np.random.default_rng(3)
    n = 1500
    s = np.cumsum(rng.uniform(0, 2e-5, n))
    w = rng.uniform(-1e-3, 1e-3, n)
    f = rng.uniform(5, 40, n)
    g = _grid()
    p1 = PrestonParams(k_p=2e-10, contact=contact)
    p2 = PrestonParams(k_p=6e-10, contact=contact)
    v = relative_speed(p1, rng.uniform(0, 0.01, n))
    d1 = removal_map(g, p1, s, w, f, v, 1e-3)
    np.testing.assert_allclose(removal_map(g, p2, s, w, f, v, 1e-3), 3 * d1, rtol=RTOL_ROUND, atol=0)
    d2 = removal_map(g, p1, s, w, 2.5 * f, v, 1e-3)
    if contact == "line":  # the patch does not depend on F: the map is linear in F
        np.testing.assert_allclose(d2, 2.5 * d1, rtol=RTOL_ROUND, atol=0)
    # the volume is linear in F for both patches (Hertz moves the removal, never changes the volume)
    assert removed_volume(g, d2) == pytest.approx(2.5 * removed_volume(g, d1), rel=RTOL_ROUND)
    if contact == "hertz":
        assert not np.allclose(d2, 2.5 * d1)  # and it does change the distribution


def test_hertz_half_width_formula():
    p = PrestonParams(contact="hertz", wheel_radius=0.03, patch_width=0.01, E_eff=2e8)
    ln, wd = patch_size(p, np.array([25.0, 0.0]))
    a = math.sqrt(4 * 25.0 * 0.03 / (math.pi * 0.01 * 2e8))
    assert ln[0] == pytest.approx(2 * a, rel=1e-15) and ln[1] == 0.0 and wd[0] == 0.01


def test_zero_removal_out_of_contact():
    g = _grid()
    p = PrestonParams()
    n = 500
    s = np.linspace(0, 0.03, n)
    f = np.full(n, 25.0)
    v = relative_speed(p, np.zeros(n))
    assert not removal_map(g, p, s, np.zeros(n), f, v, 1e-3, in_contact=np.zeros(n, bool)).any()
    assert not removal_map(g, p, s, np.zeros(n), np.where(np.arange(n) % 2, 0.0, -3.0), v, 1e-3).any()
    c = np.arange(n) < 200  # half the steps out of contact: only the others count
    both = removal_map(g, p, s, np.zeros(n), f, v, 1e-3, in_contact=c)
    np.testing.assert_array_equal(both, removal_map(g, p, s[c], np.zeros(200), f[c], v[c], 1e-3))
    assert not both[g.s_centres > s[199] + 1.5e-3].any()


def test_volume_conservation():
    """sum(depth) * cell area == sum_k k_p F_k v_k dt_k (patches inside the grid; rounding only)."""
    rng = np.random.default_rng(11)
    n = 5000
    g = _grid()
    for contact in ("line", "hertz"):
        p = PrestonParams(contact=contact)
        s = rng.uniform(0.0, 0.04, n)
        w = rng.uniform(-4e-3, 4e-3, n)
        f = rng.uniform(0.0, 50.0, n)
        dt = rng.uniform(5e-4, 2e-3, n)
        v = relative_speed(p, rng.uniform(0, 0.05, n))
        d = removal_map(g, p, s, w, f, v, dt, chunk=777)
        assert removed_volume(g, d) == pytest.approx(float(np.sum(p.k_p * f * v * dt)), rel=RTOL_ROUND)


def test_volume_outside_the_grid_is_lost_exactly():
    """A patch half over the grid's end keeps exactly the half inside (nothing wraps)."""
    g = _grid()
    p = PrestonParams(patch_length=2e-3)
    d = removal_map(g, p, [0.05], [0.0], [25.0], [20.0], 1e-3)
    assert removed_volume(g, d) == pytest.approx(0.5 * p.k_p * 25.0 * 20.0 * 1e-3, rel=RTOL_ROUND)


def test_profile_statistics():
    nom = np.array([0.0, 1.0, 1.0, 1.0, 1.0])
    d = np.array([5.0, 1.1, 0.9, 1.0, 0.97])
    assert band_lengths(d, nom, 0.04, 1e-4) == (pytest.approx(1e-4), pytest.approx(1e-4))
    x = np.r_[np.zeros(4), np.ones(4)]
    ramp = 0.3 * np.arange(8.0)  # a mean line (trend) alone has no spread about itself
    assert segment_std(x, 4) == 0.0 and segment_std(ramp, 4) == pytest.approx(0.0, abs=1e-15)
    assert math.isnan(segment_std(x, 9))
    fit = np.polyval(np.polyfit(np.arange(8.0), x, 1), np.arange(8.0))
    assert segment_std(x, 8) == pytest.approx(float(np.sqrt(np.mean((x - fit) ** 2))), rel=1e-12)
    t = np.arange(6.0)
    r = np.array([1.0, 1.0, 2.0, np.nan, 1.0, 0.5])
    assert PROFILE_METRICS["max_abs_dev_finite"](t, r, 1.0, exclude=[[2, 3]]) == 0.5
    assert PROFILE_METRICS["band_length"](t, r, 2.0, above=1.04) == 2.0
    assert PROFILE_METRICS["band_length"](t, r, 2.0, below=0.96, t1=4.0) == 0.0
    assert PROFILE_METRICS["finite_std"](t, r, t0=0.0, t1=1.0) == 0.0


def test_roughness_hook_with_a_toy_model():
    """A toy calibrated model: Ra = arithmetic mean deviation of the depth profile (ISO 4287 on the profile)."""
    s = np.arange(400) * 1e-5  # 4 periods of 1 mm, N = 100 samples each
    z = 1e-6 * np.sin(2 * np.pi * s / 1e-3)
    ra = apply_roughness_hook(lambda s_, d_: float(np.mean(np.abs(d_ - d_.mean()))), s, z)
    # sampled mean of |sin| with N (even) points per period: (2/N) cot(pi/N) (-> 2/pi), exact up to rounding
    assert ra == pytest.approx(1e-6 * 2 / 100 / math.tan(math.pi / 100), rel=1e-12)
    with pytest.raises(InvalidParameter, match="roughness_hook"):
        apply_roughness_hook(lambda s_, d_: -1.0, s, z)
    with pytest.raises(InvalidParameter, match="roughness_hook"):
        apply_roughness_hook(lambda s_, d_: "rough", s, z)
    with pytest.raises(InvalidParameter, match="roughness_hook"):
        apply_roughness_hook(3.0, s, z)
    with pytest.raises(InvalidShape):
        apply_roughness_hook(lambda s_, d_: 0.0, s, z[:-1])


@pytest.mark.parametrize("kw, name", [
    (dict(k_p=-1e-10), "k_p"), (dict(k_p=1e-5), "k_p"), (dict(k_p=float("nan")), "k_p"), (dict(k_p="x"), "k_p"),
    (dict(spindle_rpm=0.0), "spindle_rpm"), (dict(wheel_radius=-0.1), "wheel_radius"),
    (dict(contact="point"), "contact"), (dict(patch_length=0.0), "patch_length"),
    (dict(patch_width=1.0), "patch_width"), (dict(E_eff=1.0), "E_eff")])
def test_preston_params_reject_bad_values(kw, name):
    with pytest.raises(InvalidParameter, match=name):
        PrestonParams(**kw)


def test_bad_inputs_are_typed_errors():
    with pytest.raises(TypeError):
        PrestonParams(kp=1e-10)
    with pytest.raises(InvalidParameter, match="s_max"):
        RemovalGrid(0.1, 0.0)
    with pytest.raises(InvalidParameter, match="ds/dw"):
        RemovalGrid(0.0, 10.0, ds=1e-6)
    g, p = _grid(), PrestonParams()
    with pytest.raises(InvalidShape, match="f_n"):
        removal_map(g, p, [0.0, 0.1], [0.0, 0.0], [1.0], [1.0, 1.0], 1e-3)
    with pytest.raises(InvalidParameter, match="f_n"):
        removal_map(g, p, [0.0], [0.0], [np.nan], [1.0], 1e-3)
    with pytest.raises(InvalidParameter, match="dt"):
        removal_map(g, p, [0.0], [0.0], [1.0], [1.0], -1e-3)
    with pytest.raises(InvalidParameter, match="v_rel"):
        removal_map(g, p, [0.0], [0.0], [1.0], [-1.0], 1e-3)
    with pytest.raises(InvalidParameter, match="in_contact"):
        removal_map(g, p, [0.0], [0.0], [1.0], [1.0], 1e-3, in_contact=[1])
    with pytest.raises(InvalidParameter, match="grid"):
        removal_map("grid", p, [0.0], [0.0], [1.0], [1.0], 1e-3)
    with pytest.raises(InvalidParameter, match="band"):
        band_lengths([1.0], [1.0], 1.5, 1e-4)
    for kw in (dict(waviness_amplitude=-1e-6), dict(spindle_frequency=600.0), dict(stiffness_variation=1.0),
               dict(spindle_force=float("inf"))):
        with pytest.raises(InvalidParameter):
            ProcessDisturbance(**kw)


def test_process_surface_disturbances():
    plane = Plane([0.0, 0.0, 0.0], [0.0, 0.0, -1.0])  # material below z = 0
    arc = PathCoordinate([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.0, 0.0]])
    assert arc(np.array([0.05, 0.003, -0.001])) == pytest.approx(0.05, abs=1e-15)
    p = np.array([0.005, 0.0, -0.001])  # 1 mm penetration at s = 5 mm
    v = np.zeros(3)
    off = ProcessSurface(plane, ProcessDisturbance(), arc, 1e-3)
    np.testing.assert_allclose(off.contact_wrench(p, v, 3500.0, 0.0), plane.contact_wrench(p, v, 3500.0, 0.0))
    wav = ProcessSurface(plane, ProcessDisturbance(waviness_amplitude=1e-4, waviness_wavelength=0.02), arc, 1e-3)
    assert wav.signed_distance(p) == pytest.approx(1e-3 + 1e-4 * math.sin(2 * math.pi * 0.25), rel=1e-12)
    stf = ProcessSurface(plane, ProcessDisturbance(stiffness_variation=0.2, stiffness_wavelength=0.02), arc, 1e-3)
    assert stf.contact_wrench(p, v, 3500.0, 0.0)[2] == pytest.approx(-3500.0 * 1.2 * 1e-3, rel=1e-12)
    spn = ProcessSurface(plane, ProcessDisturbance(spindle_frequency=100.0, spindle_force=2.0), arc, 1e-3)
    spn.on_step(0, 0.0015, None)  # clock at the end of the step: 2.5 ms -> sin(pi / 2) = 1
    assert spn.contact_wrench(p, v, 3500.0, 0.0)[2] == pytest.approx(-(3.5 + 2.0), rel=1e-12)
    assert not spn.contact_wrench(np.array([0.005, 0.0, 0.001]), v, 3500.0, 0.0).any()  # out of contact
    big = ProcessSurface(plane, ProcessDisturbance(spindle_frequency=100.0, spindle_force=10.0, phase=-math.pi / 2),
                         arc, 1e-3)
    big.on_step(0, -1e-3, None)
    assert big.contact_wrench(p, v, 3500.0, 0.0)[2] == 0.0  # clamped: no adhesion


def test_compiled_process_surface_equals_its_readable_twin():
    """core/process/_kernels.py against the numpy twins, over random points: the arc length on a curved
    polyline and on a straight one (the grinding spoke: bitwise), the contact force on a plane and on a spline
    base with every disturbance on, to rounding; and a changed kernel (a wrong sign) is caught."""
    from core.force.contact import SplineSurface

    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 400)
    curved = PathCoordinate(np.stack([0.3 * t, 0.05 * np.sin(3 * t), 0.01 * t], 1))
    straight = PathCoordinate(np.stack([0.3 * t, 0 * t, 0 * t], 1))
    for _ in range(2000):
        p = rng.normal(size=3) * 0.2
        assert curved(p) == pytest.approx(curved.reference(p), rel=1e-12, abs=1e-15)
        q = np.array([rng.uniform(-0.01, 0.31), rng.normal() * 1e-3, rng.normal() * 1e-3])
        assert straight(q) == straight.reference(q)
    assert math.isnan(straight(np.array([np.nan, 0.0, 0.0])))
    x, y = np.linspace(-0.1, 0.5, 12), np.linspace(-0.2, 0.2, 10)
    bases = (Plane([0.1, 0.0, 0.0], [0.2, 0.1, -1.0]), SplineSurface(x, y, 0.01 * np.sin(np.add.outer(5 * x, 3 * y))))
    dist = ProcessDisturbance(waviness_amplitude=1e-4, waviness_wavelength=2e-3, stiffness_variation=0.05,
                              stiffness_wavelength=2e-3, spindle_frequency=100.0, spindle_force=0.7, phase=0.3)
    for base in bases:
        s = ProcessSurface(base, dist, curved, 1e-3)
        hits = 0
        for i in range(1500):
            s.on_step(i, i * 1e-3, None)
            p = np.array([rng.uniform(0.0, 0.3), rng.normal() * 0.02, rng.normal() * 0.003])
            v = rng.normal(size=3) * 0.01
            a, b = s.contact_wrench(p, v, 3500.0, 20.0), s.reference_wrench(p, v, 3500.0, 20.0)
            hits += bool(b.any())
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)
        assert 300 < hits < 1400, hits  # both in and out of contact were exercised
    flipped = ProcessSurface(bases[0], replace(dist, spindle_force=0.7), curved, 1e-3)
    flipped._prm[_kernels.PROCESS.offset("spindle_force")] *= -1.0  # a kernel that read the wrong sign
    flipped.on_step(0, 1.5e-3, None)
    p = np.array([0.1, 0.0, -0.003])  # 3 mm into the plane
    assert not np.allclose(flipped.contact_wrench(p, np.zeros(3), 3500.0, 0.0),
                           flipped.reference_wrench(p, np.zeros(3), 3500.0, 0.0), rtol=1e-6)
