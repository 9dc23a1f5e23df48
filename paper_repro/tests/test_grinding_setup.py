"""Grinding set-up (issues 10, 15, 8): path variants, disturbance directions, sweep readings, PID and curved runs."""
from __future__ import annotations

import numpy as np
import pytest

from core.errors import InvalidParameter
from core.process import ProcessDisturbance
from paper_repro.scenarios import grinding_metrics as gm
from paper_repro.scenarios import grinding_setup as gs
from paper_repro.scenarios.context import RunContext


def _points(path):
    return gs.task(path).path.points


def test_straight_is_straight_and_the_bulge_is_not():
    p = _points("straight")
    chord = (p[-1] - p[0]) / np.linalg.norm(p[-1] - p[0])
    off = (p - p[0]) - np.outer((p - p[0]) @ chord, chord)
    assert np.max(np.linalg.norm(off, axis=1)) < 1e-12  # collinear: "spatial linear motion"
    b = _points("spline_bulge")
    assert np.max(np.abs(b[:, 1] - p[:, 1])) == pytest.approx(0.01, rel=1e-12)  # the 10 mm lateral bulge
    np.testing.assert_allclose(b[[0, -1]], p[[0, -1]], rtol=0, atol=1e-15)


def test_curved_face_is_curved_and_the_path_lies_on_it():
    tk = gs.task("curved")
    d = [tk.surface.signed_distance(x) for x in tk.path.points]
    assert np.max(np.abs(d)) < 1e-9  # bicubic spline through an exact quadratic: interpolation error only
    ft = tk.frame_table()
    rows = ft[3:3 + 4 * int(ft[2])].reshape(-1, 4)
    angle = np.degrees(np.arccos(np.clip(rows[:, :3] @ rows[0, :3], -1, 1)))
    # slope h'(u) = -tan 15 deg - u / R at the path ends u = -+0.1 cos 15 deg: the normal turns by the difference of
    # the slope angles (20.5 deg); the spline reproduces the quadratic face to rounding, so 1e-6 deg
    u = 0.5 * gs.LENGTH * np.cos(np.radians(gs.ANGLE_DEG))
    slope = [np.degrees(np.arctan(np.tan(np.radians(gs.ANGLE_DEG)) + x / gs.R_CURVED)) for x in (-u, u)]
    assert angle.max() == pytest.approx(slope[1] - slope[0], abs=1e-6)


def test_disturbance_directions():
    tk = gs.task("straight")
    n = tk.normal
    w = {k: gs.disturbances(tk, k) for k in gs.DISTURBANCES}
    assert [(d.t_start, d.duration) for d in w["normal"]] == [(7.0, 2.0), (26.5, 1.5)]
    np.testing.assert_allclose(w["normal"][0]._w[:3], -gs.F_DIST * n, rtol=0, atol=1e-12)
    f_t = w["tangential"][0]._w[:3]
    assert abs(f_t @ n) < 1e-12 and abs(f_t @ tk.tangent) < 1e-12 and np.linalg.norm(f_t) == pytest.approx(20.0)
    m = w["tool_moment"][0]._w
    assert np.all(m[:3] == 0) and np.linalg.norm(m[3:]) == pytest.approx(gs.F_DIST * gs.LEVER)
    np.testing.assert_array_equal(w["joint_torque"][1]._tau, gs.TAU_DIST)
    with pytest.raises(InvalidParameter, match="grinding_disturbance"):
        gs.disturbances(tk, "upward")


def test_reading_rejects_bad_ctx():
    assert gs.reading(RunContext()).path == "straight" and gs.reading(None).disturbance == "normal"
    with pytest.raises(TypeError, match="grinding_dist"):
        gs.GrindingReading(grinding_dist="normal")
    with pytest.raises(TypeError, match="RunContext"):
        gs.reading({"grinding_path": "straight"})  # an untyped dict is not a context
    with pytest.raises(InvalidParameter, match="grinding_path"):
        gs.GrindingReading(path="curved")  # a variant, not a primary path option
    with pytest.raises(InvalidParameter, match="variants"):
        gs.GrindingReading(variants="no")
    with pytest.raises(InvalidParameter, match="grinding_path"):
        gs.task("zigzag")


def test_sweep_ctx_maps_every_grinding_axis():
    lit = gs.sweep_ctx({}, None)
    assert lit == RunContext(reading=gs.GrindingReading(variants=False))
    assert gs.sweep_ctx({"recovery_window": "2s"}, None).reading.recovery == 2.0
    c = gs.sweep_ctx({"process_spindle": "0.36N", "process_waviness": "10um", "process_stiffness": "5pct",
                      "conv13": "reciprocal", "nftsmc_fig8": "m1_n1_h0.1", "grinding_disturbance": "joint_torque",
                      "grinding_path": "spline_bulge", "avic_eta": "ignored here"}, None)
    p = c.reading.process
    assert isinstance(p, ProcessDisturbance)
    assert p.spindle_frequency == pytest.approx(10_000 / 60) and p.spindle_force == 0.36
    assert p.waviness_amplitude == pytest.approx(1e-5) and p.waviness_wavelength == gs.PROCESS_WAVELENGTH
    assert p.stiffness_variation == pytest.approx(0.05) and p.stiffness_wavelength == gs.PROCESS_WAVELENGTH
    assert c.reading.nftsmc == {"convention": "reciprocal", "m": 1.0, "n": 1.0, "h": 0.1}
    assert (c.reading.disturbance, c.reading.path) == ("joint_torque", "spline_bulge")
    for axis, bad in (("process_spindle", "0.36"), ("process_waviness", "tenum"), ("conv13", "inverse"),
                      ("nftsmc_fig8", "m2"), ("grinding_disturbance", "up"), ("process_spindle", "99N"),
                      ("recovery_window", "3s")):
        with pytest.raises(InvalidParameter):
            gs.sweep_ctx({axis: bad}, None)


def test_sweep_ctx_axes_are_the_declared_ones():
    from paper_repro.sweep.space import load_space

    sp = load_space()
    for axis, literal in gs.SWEEP_AXES.items():
        a = sp.axis(axis)
        assert a.literal == literal and "grinding/reference" in a.jobs and a.implemented
        for opt in a.options:
            gs.sweep_ctx({axis: opt}, None)  # every declared option maps


def test_pid_run_and_curved_run_differ_and_the_undisturbed_reference_is_zero():
    from core.model import RobotModel

    rd = RunContext()
    a, _ = gs.run_one("reference", "avic", rd, T=1.6)
    b, _ = gs.run_one("reference", "avic", rd, T=1.6, joint="pid")
    c, _ = gs.run_one("reference", "avic", rd, T=1.6, path="curved")
    assert np.max(np.abs(a["q2"].to_numpy() - b["q2"].to_numpy())) > 1e-4
    for df in (a, b, c):
        assert np.all(np.isfinite(df["f_n"])) and df["f_n"].iloc[-100:].mean() > 10.0  # in contact at the end
    d = gm.derived(a, gs.task("straight"), RobotModel(), gs.KE, a)
    assert np.all(d["dev_rel_mm"] == 0.0) and d["dev_mm"].shape == (a.shape[0],)
    with pytest.raises(InvalidParameter, match="joint"):
        gs.run_one("reference", "avic", rd, T=0.01, joint="lqr")
