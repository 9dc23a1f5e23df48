"""Removal-depth outputs of the grinding runs (Preston model of core.process), per plant and controller.

From the in-memory 1 kHz closed-loop DataFrame of each grinding run (every control
step): tool position by forward kinematics of the logged joints (``core.model``), its
arc length ``s`` and lateral offset ``w`` along the desired path (first-order
projection on the path's local frame at the same time), its feed (tangential speed,
central differences of the positions), the TRUE normal contact force
``f_true . n`` (noise-free, as the plant applies it) -> :func:`core.process.removal_map`.

The NOMINAL map uses the same tool motion with ``F = f_d`` on every step from the
first contact on: the depth a perfect force loop would leave, so ``depth / nominal``
isolates the force quality from the feed (dwell) profile of the path.

Outputs: a profile trace ``removal_<controller>_<backend>`` per run (column ``t`` =
first time the tool centre reached the bin, ``s``, centre-line ``depth_um``,
``nominal_um``, ``ratio`` and the lateral map ``map_w<j>_um``); unnamed measurements
(mean/std/min/max depth, over-/under-grinding length, roughness proxy) that land in
cross_sim.csv; the claim row ``experiment.uniform_force_distribution``; the figure
``figures/removal.png``; the table ``removal.csv`` and the REPORT.md removal section.

This module is the computation the grinding scenario calls; the REPORT.md section, ``removal.csv`` and
the figure are :mod:`paper_repro.removal_report`.  ``python -m paper_repro.removal`` prints the overhead
against a 30 s grinding run; ``python -m paper_repro.removal --fluctuation`` the fluctuation metric under
spindle vibration levels (:mod:`paper_repro.removal_bench`).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pinocchio as pin
from scipy.interpolate import CubicSpline

from core.errors import InvalidParameter
from core.process import (
    ISO4288_SAMPLING_LENGTH,
    PathCoordinate,
    PrestonParams,
    ProcessDisturbance,
    ProcessSurface,
    RemovalGrid,
    centre_profile,
    patch_size,
    relative_speed,
    removal_map,
)

__all__ = ["PARAMS", "BAND", "DS", "STATS", "CONTROLLERS", "T_NOTE", "path_frame", "process_surface",
           "tool_positions", "compute", "profile_trace", "add_outputs"]

#: Preston parameters used by the scenario (all defaults: k_p is a default, not a measurement)
PARAMS = PrestonParams()
#: over/under-grinding band: the abstract's steady-state force error < 1 N at f_d = 25 N is +-4 % of the
#: force, hence (Preston: depth linear in force) +-4 % of the nominal depth
BAND = 0.04
DS, DW, W_HALF = 1e-4, 1e-3, 10e-3
N_SEG = int(round(ISO4288_SAMPLING_LENGTH / DS))  # bins per ISO 4288 sampling length (0.8 mm)
CONTROLLERS = ("basic", "aic", "avic")
T_NOTE = "30 s long like AVIC (issue 10), so every map covers the whole path"


def path_frame(task, t):
    """Desired path at times ``t``: position (N,3), arc length (N,), unit tangent (N,3), inward normal (N,3).

    The spline is the one of ``core.task.CubicPath`` (same knots, clamped ends), evaluated
    vectorised; before/after the path it holds its end points.  The tangent at the held
    ends is the one just inside the path.  The normal interpolates ``task.frame_table()``.
    """
    path = task.path
    pts = path.points if path.points.shape[0] > 1 else np.vstack([path.points, path.points])
    knots = path.t_start + np.linspace(0.0, path.duration, pts.shape[0])
    spl = CubicSpline(knots, pts, axis=0, bc_type="clamped")
    t = np.asarray(t, dtype=np.float64)
    tc = np.clip(t, knots[0], knots[-1])
    p = spl(tc)
    v = np.where(((t > knots[0]) & (t < knots[-1]))[:, None], spl(tc, 1), 0.0)
    speed = np.linalg.norm(v, axis=1)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))])
    eps = 1e-3 * path.duration
    tan = spl(np.clip(t, knots[0] + eps, knots[-1] - eps), 1)
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    ft = task.frame_table()
    m = int(ft[2])
    rows = ft[3:3 + 4 * m].reshape(m, 4)
    tt = ft[0] + ft[1] * np.arange(m)
    n = np.column_stack([np.interp(t, tt, rows[:, j]) for j in range(3)])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    tan -= np.sum(tan * n, axis=1, keepdims=True) * n
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    return p, s, tan, n


def process_surface(task, process, dt: float):
    """(surface for ``backends.Contact``, ``on_step`` for the runner) with the declared process disturbances.

    ``process`` None or inactive: the task's own surface and no hook (bitwise the undisturbed run).
    Otherwise a :class:`core.process.ProcessSurface` whose arc length is the projection on the
    desired path (polyline of 400 samples).
    """
    if process is None:
        return task.surface, None
    if not isinstance(process, ProcessDisturbance):
        raise InvalidParameter("process", process, "None or a core.process.ProcessDisturbance")
    if not process.active:
        return task.surface, None
    ts = task.path.t_start + np.linspace(0.0, task.path.duration, 400)
    surf = ProcessSurface(task.surface, process, PathCoordinate(path_frame(task, ts)[0]), dt)
    return surf, surf.on_step


def tool_positions(model, q) -> np.ndarray:
    """Tool-point positions (N, 3) of the logged joint states: Pinocchio FK of ``model``'s tool frame per sample.

    Same computation as ``core.model.RobotModel.fk`` (tested equal), called on Pinocchio
    directly with one workspace, because the per-call validation of ``fk`` cost 2/3 of
    the removal outputs (the whole array is checked once here).
    """
    q = np.ascontiguousarray(q, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != model.dof or not np.all(np.isfinite(q)):
        raise InvalidParameter("q", q.shape, f"a finite (N, {model.dof}) array of joint positions")
    mdl, fid = model.model, model.tool_id
    data = mdl.createData()
    out = np.empty((q.shape[0], 3))
    for k in range(q.shape[0]):
        pin.forwardKinematics(mdl, data, model.to_pinocchio(q[k]))  # continuous joints: (cos, sin)
        out[k] = pin.updateFramePlacement(mdl, data, fid).translation
    return out


def compute(df: pd.DataFrame, task, model, params: PrestonParams = PARAMS) -> dict:
    """Depth and nominal maps of one run (see the module docstring)."""
    t = df["t"].to_numpy()
    dof = model.dof
    q = df[[f"q{j + 1}" for j in range(dof)]].to_numpy()
    p_tool = tool_positions(model, q)
    p_d, s_d, tan, n = path_frame(task, t)
    e = p_tool - p_d
    s = s_d + np.sum(e * tan, axis=1)
    w = np.sum(e * np.cross(n, tan), axis=1)
    vel = np.gradient(p_tool, t, axis=0)
    feed = np.linalg.norm(vel - np.sum(vel * n, axis=1, keepdims=True) * n, axis=1)
    v_rel = relative_speed(params, feed)
    f_true = np.sum(df[["fx_true", "fy_true", "fz_true"]].to_numpy() * n, axis=1)
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
    contact = f_true > 0
    half = params.patch_length / 2 + 2 * DS
    grid = RemovalGrid(float(np.min(s)) - half, float(np.max(s)) + half, ds=DS, w_half=W_HALF, dw=DW)
    depth = removal_map(grid, params, s, w, f_true, v_rel, dt, in_contact=contact)
    first = int(np.argmax(contact)) if contact.any() else t.size
    f_nom = np.where(np.arange(t.size) >= first, df["f_d"].to_numpy(), 0.0)
    nominal = removal_map(grid, params, s, w, f_nom, v_rel, dt)
    sc = grid.s_centres
    reach = np.maximum.accumulate(s)
    i = np.minimum(np.searchsorted(reach, sc), t.size - 1)
    patch_max = float(np.max(patch_size(params, f_true[contact])[0])) if contact.any() else 0.0
    return {"grid": grid, "depth": depth, "patch_max": patch_max, "nominal": nominal, "t_pass": t[i], "s": s, "w": w,
            "t": t, "f_true": f_true, "first_contact": float(t[first]) if first < t.size else math.nan}


def profile_trace(res: dict) -> pd.DataFrame:
    """Centre-line profile; bins still under the wheel at the end of the run (unfinished) are NaN."""
    g = res["grid"]
    d, nom = centre_profile(g, res["depth"]), centre_profile(g, res["nominal"])
    reach = res["patch_max"] / 2 + g.ds / 2  # half the longest patch + half a bin
    ground = (nom > 0) & (g.s_centres <= res["s"][-1] - reach)
    cols = {"t": res["t_pass"], "s": g.s_centres, "depth_um": np.where(ground, d * 1e6, np.nan),
            "nominal_um": np.where(ground, nom * 1e6, np.nan),
            "ratio": np.where(ground, d / np.where(ground, nom, 1.0), np.nan)}
    for j in range(g.n_w):
        cols[f"map_w{j:02d}_um"] = res["depth"][:, j] * 1e6
    return pd.DataFrame(cols)


#: labelled statistics of a profile trace: (label, signal, metric, extra kwargs)
STATS = (("removal depth mean [um]", "depth_um", "finite_mean", {}),
         ("removal depth std [um]", "depth_um", "finite_std", {}),
         ("removal depth min [um]", "depth_um", "finite_min", {}),
         ("removal depth max [um]", "depth_um", "finite_max", {}),
         ("over-grinding length [mm]", "ratio", "band_length", {"ds": DS * 1e3, "above": 1 + BAND}),
         ("under-grinding length [mm]", "ratio", "band_length", {"ds": DS * 1e3, "below": 1 - BAND}),
         ("roughness PROXY: depth std per 0.8 mm [um]", "depth_um", "segment_std", {"n_seg": N_SEG}))


def add_outputs(r, backend: str, runs: dict, task, model, *, quiet_start: float, windows, recovery: float = 1.0):
    """Traces, measurements and the uniformity claim of every grinding run in ``runs`` (controller -> df)."""
    excl = [[float(a), float(a + ln + recovery)] for a, ln in windows]  # windows: (start, duration) pairs
    info = {}
    for ctl, df in runs.items():
        res = compute(df, task, model)
        name = r.add_trace(f"removal_{ctl}_{backend}", profile_trace(res))
        info[ctl] = {"first_contact_s": res["first_contact"], "s_range_m": [res["grid"].s_min, res["grid"].s_max]}
        for label, sig, metric, kw in STATS:
            r.measure(None, backend, name, sig, metric, scenario="grinding-removal", controller=ctl, label=label,
                      **kw, t0=quiet_start)
        if ctl == "avic":
            r.measure("experiment.uniform_force_distribution", backend, name, "ratio", "max_abs_dev_finite",
                      scenario="grinding-removal", controller=ctl, label="max |d/d_nom - 1| quiet",
                      target=1.0, t0=quiet_start, exclude=excl)
    r.info["removal"] = info
    r.info.setdefault("choices", {})["removal"] = (
        f"Preston removal (core.process, docs/RECONSTRUCTION.md last section): k_p = {PARAMS.k_p:g} 1/Pa (a default "
        f"in the 1e-10..1e-9 band, not a measurement), {PARAMS.spindle_rpm:g} rpm, R = {PARAMS.wheel_radius * 1e3:g} "
        f"mm, {PARAMS.contact} patch {PARAMS.patch_length * 1e3:g} x {PARAMS.patch_width * 1e3:g} mm; grid "
        f"{DS * 1e3:g} mm x {DW * 1e3:g} mm; true normal force from every 1 kHz control step; nominal = f_d with the "
        f"same tool motion; over/under band +-{BAND * 100:g} % (the abstract's < 1 N at 25 N); statistics over bins "
        f"first reached at t >= {quiet_start:g} s; basic and AIC runs are {T_NOTE}.")


if __name__ == "__main__":  # python -m paper_repro.removal [--fluctuation]: the study runs the grinding scenario
    from paper_repro.removal_bench import main

    raise SystemExit(main())
