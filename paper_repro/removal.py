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

``python -m paper_repro.removal`` prints the overhead against a 30 s grinding run;
``python -m paper_repro.removal --fluctuation`` the fluctuation metric under spindle vibration levels.
"""
from __future__ import annotations

import csv
import importlib
import io
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from core.errors import InvalidParameter
from core.process import (
    ISO4288_SAMPLING_LENGTH,
    PROFILE_METRICS,
    PrestonParams,
    RemovalGrid,
    apply_roughness_hook,
    centre_profile,
    patch_size,
    relative_speed,
    removal_map,
)

__all__ = ["PARAMS", "BAND", "DS", "path_frame", "process_surface", "tool_positions", "compute", "profile_trace",
           "add_outputs", "figure", "summary", "report_lines", "roughness_hook"]

#: Preston parameters used by the scenario (all defaults: k_p is a default, not a measurement)
PARAMS = PrestonParams()
#: over/under-grinding band: the abstract's steady-state force error < 1 N at f_d = 25 N is +-4 % of the
#: force, hence (Preston: depth linear in force) +-4 % of the nominal depth
BAND = 0.04
DS, DW, W_HALF = 1e-4, 1e-3, 10e-3
N_SEG = int(round(ISO4288_SAMPLING_LENGTH / DS))  # bins per ISO 4288 sampling length (0.8 mm)
CONTROLLERS = ("basic", "aic", "avic")
PAPER_RA = {"experiment.roughness": 0.4, "abstract.roughness": 0.7, "conclusion.roughness": 0.8}
HOOK_ENV = "HFPC_ROUGHNESS_HOOK"
T_NOTE = "30 s long like AVIC (issue 10), so every map covers the whole path"


def roughness_hook():
    """The user's calibrated roughness model ``hook(s [m], depth [m]) -> Ra [m]``, from ``$HFPC_ROUGHNESS_HOOK``
    (``package.module:function``), or None (then roughness stays not-simulable and gets no verdict)."""
    spec = os.environ.get(HOOK_ENV, "")
    if not spec:
        return None
    mod, _, fn = spec.partition(":")
    try:
        hook = getattr(importlib.import_module(mod), fn)
    except (ImportError, AttributeError, ValueError) as e:
        raise InvalidParameter(HOOK_ENV, spec, "'package.module:function' naming an importable callable",
                               str(e)) from None
    if not callable(hook):
        raise InvalidParameter(HOOK_ENV, spec, "a callable hook(s, depth) -> Ra")
    return hook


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
    from core.process import PathCoordinate, ProcessDisturbance, ProcessSurface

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
    import pinocchio as pin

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



def _read(out, name):
    p = Path(out) / "traces" / f"{name}.csv"
    return pd.read_csv(p) if p.exists() else None


def _runs(out):
    import backends

    found = []
    for b in backends.available():
        for c in CONTROLLERS:
            df = _read(out, f"removal_{c}_{b}")
            if df is not None:
                found.append((b, c, df))
    return found


def summary(out, quiet_start: float = 2.5) -> list[dict]:
    """Per plant x controller statistics recomputed from the stored profile traces (plus a hook's Ra if set)."""
    hook = roughness_hook()
    rows = []
    for b, c, df in _runs(out):
        t = df["t"].to_numpy()
        ground = df["depth_um"].notna()
        row = {"backend": b, "controller": c,
               "ground up to s [mm]": float(df["s"][ground].max() * 1e3) if ground.any() else math.nan}
        for label, sig, metric, kw in STATS:
            row[label] = PROFILE_METRICS[metric](t, df[sig].to_numpy(), **kw, t0=quiet_start)
        if hook is not None:
            m = df["depth_um"].notna().to_numpy() & (t >= quiet_start)
            row["Ra (user roughness model) [um]"] = 1e6 * apply_roughness_hook(
                hook, df["s"].to_numpy()[m], df["depth_um"].to_numpy()[m] * 1e-6)
        rows.append(row)
    return rows


def write_table(out, rows) -> None:
    if not rows:
        return
    buf = io.StringIO()
    cols = list(dict.fromkeys(k for r in rows for k in r))
    w = csv.DictWriter(buf, fieldnames=cols)
    w.writeheader()
    w.writerows(rows)
    p = Path(out) / "removal.csv"
    tmp = f"{p}.tmp{os.getpid()}"
    with open(tmp, "w", newline="") as f:
        f.write(buf.getvalue())
    os.replace(tmp, p)


def report_lines(rows) -> list[str]:
    """The REPORT.md removal section (from :func:`summary` rows)."""
    if not rows:
        return []
    keys = [k for k in rows[0] if k not in ("backend", "controller")]
    L = ["", "## Material removal (Preston model; a model output, not a paper number)", "",
         f"Preston's law zdot = k_p p v_rel along the path, from every control step (core.process; model, parameters "
         f"and limits in docs/RECONSTRUCTION.md, last section). k_p = {PARAMS.k_p:g} 1/Pa is a default inside the "
         f"order-of-magnitude band 1e-10..1e-9 1/Pa, not a measurement: absolute depths scale with it; the ratios "
         f"to the nominal depth (over/under-grinding) do not. Band +-{BAND * 100:g} %. Basic and AIC: {T_NOTE}. "
         "Table: [removal.csv](removal.csv); figure: [removal](figures/removal.png).", "",
         "| plant | controller | " + " | ".join(keys) + " |", "|---|---|" + "---|" * len(keys)]
    for r in rows:
        L.append(f"| {r['backend']} | {r['controller']} | " + " | ".join(f"{r[k]:.4g}" for k in keys) + " |")
    L += ["", "Roughness: the paper's Ra (" + ", ".join(f"`{k}` {v} um" for k, v in PAPER_RA.items())
          + ") stays **not-simulable**. The roughness PROXY above (RMS of the simulated removal depth about its mean "
          "line within each 0.8 mm ISO 4288 sampling length) is reported beside it with no verdict: the Preston map "
          "resolves the "
          "contact-patch scale, not the grit scale that makes Ra."]
    hooked = [r for r in rows if "Ra (user roughness model) [um]" in r]
    if hooked:
        L += ["", f"User roughness model (`${HOOK_ENV}`): Ra vs the paper's bounds (verdict of the USER's model):", ""]
        for r in hooked:
            ra = r["Ra (user roughness model) [um]"]
            L.append(f"- {r['backend']}/{r['controller']}: Ra = {ra:.4g} um; "
                     + ", ".join(f"{k} <= {v}: {'yes' if ra <= v else 'no'}" for k, v in PAPER_RA.items()))
    return L


def figure(out, fd, rows=None) -> None:
    """figures/removal.png: depth / nominal and depth vs arc length, one line per controller, one column per plant."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from paper_repro.scenarios.grinding import D1, D1_LEN, D2, D2_LEN

    found = _runs(out)
    plants = list(dict.fromkeys(b for b, _, _ in found))
    if not plants:
        return
    fig, axs = plt.subplots(3, len(plants), figsize=(5 * len(plants), 8.5), squeeze=False)
    for j, b in enumerate(plants):
        s_common = math.inf
        for _, c, df in (x for x in found if x[0] == b):
            s = df["s"] * 1e3
            axs[0, j].plot(s, df["depth_um"], lw=0.8, label=c)
            axs[1, j].plot(s, df["ratio"], lw=0.8, label=c)
            axs[2, j].plot(s, df["ratio"], lw=0.8, label=c)
            if df["ratio"].notna().any():
                s_common = min(s_common, float(s[df["ratio"].notna()].max()))
            if c == "avic":
                axs[0, j].plot(s, df["nominal_um"], "k--", lw=0.6, label="nominal (f_d)")
                for a, ln in ((D1, D1_LEN), (D2, D2_LEN)):
                    m = (df["t"] >= a) & (df["t"] < a + ln) & df["ratio"].notna()
                    if m.any():
                        for ax in axs[:, j]:
                            ax.axvspan(s[m].min(), s[m].max(), alpha=0.15, color="C3")
        for ax in axs[1:, j]:
            ax.axhspan(1 - BAND, 1 + BAND, alpha=0.1, color="k")
        axs[0, j].set(title=f"removal on {b} (disturbances shaded)", ylabel="depth [um]")
        axs[1, j].set(ylabel="depth / nominal", ylim=(0.0, 1.5))
        axs[2, j].set(xlabel="arc length s [mm]", ylabel="depth / nominal (all runs)", ylim=(0.8, 1.1),
                      xlim=(0.0, s_common if math.isfinite(s_common) else None))
        axs[2, j].legend(fontsize=6)
        axs[0, j].legend(fontsize=6)
    fig.tight_layout()
    p = Path(fd) / "removal.png"
    tmp = f"{p}.tmp{os.getpid()}.png"
    fig.savefig(tmp, dpi=90)
    plt.close(fig)
    os.replace(tmp, p)
    write_table(out, summary(out))


def _bench() -> int:
    """Overhead of the removal outputs against the 30 s AVIC grinding run they come from (reference plant)."""
    import time

    from core.model import RobotModel
    from paper_repro.scenarios import grinding

    t0 = time.perf_counter()
    df, _ = grinding._run("reference", "avic", grinding.T_LONG, {})
    t_run = time.perf_counter() - t0
    task, model = grinding._task(), RobotModel()
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        profile_trace(compute(df, task, model))
        times.append(time.perf_counter() - t0)
    t_rm = float(np.median(times))
    print(f"30 s AVIC grinding run (reference plant, {len(df)} control steps): {t_run:.2f} s")
    print(f"removal outputs (FK of every step + depth map + nominal map + profile): {t_rm * 1e3:.0f} ms")
    print(f"overhead: {100 * t_rm / t_run:.1f} % of the run (target < 10 %)")
    return 0


def _fluctuation(levels=(0.0, 0.1, 0.16, 0.2, 0.36, 0.4, 0.7, 0.8), rpm: float = 10_000.0) -> int:
    """Half peak-to-peak of the measured f_n over the quiet window (the fluctuation claims' recipe) with the
    spindle vibration of ``core.process.Spindle`` (rpm, first harmonic, amplitude F_v), basic and AVIC, 4 s runs of
    the primary (straight) path, reference plant."""
    from core.process import Spindle
    from paper_repro.measure import METRICS
    from paper_repro.scenarios import grinding

    q0, q1 = grinding.QUIET
    f_v = Spindle(rpm=rpm).frequency
    print(f"spindle vibration at {rpm:g} rpm = {f_v:.1f} Hz; half peak-to-peak of measured f_n over [{q0}, {q1}] s "
          "(reference plant)")
    for kind in ("basic", "avic"):
        for fv in levels:
            dist = Spindle(rpm=rpm, force=fv).disturbance()
            df = grinding._run("reference", kind, grinding.T_SHORT, {"process": dist})[0]
            v = METRICS["half_p2p"](df["t"].to_numpy(), df["f_n"].to_numpy(), q0, q1)
            print(f"  {kind:5s} F_v = {fv:4.2f} N: {v:.4f} N")
    return 0


if __name__ == "__main__":
    import sys

    raise SystemExit(_fluctuation() if "--fluctuation" in sys.argv[1:] else _bench())
