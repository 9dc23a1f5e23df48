"""The removal outputs of a results folder: the REPORT.md section, ``removal.csv`` and ``figures/removal.png``,
recomputed from the stored profile traces ``removal_<controller>_<backend>`` that the grinding scenario writes
(:func:`paper_repro.removal.add_outputs`).  The figure is the grinding scenario's declared builder
(:func:`draw`); its disturbance windows are that scenario's declared windows."""
from __future__ import annotations

import csv
import importlib
import io
import math
import os
from pathlib import Path

import backends
from core._io import write_text
from core.errors import InvalidParameter
from core.process import PROFILE_METRICS, apply_roughness_hook
from paper_repro.measure import read_trace, trace_file
from paper_repro.removal import BAND, CONTROLLERS, PARAMS, STATS, T_NOTE

__all__ = ["PAPER_RA", "HOOK_ENV", "roughness_hook", "summary", "write_table", "report_lines", "draw"]

PAPER_RA = {"experiment.roughness": 0.4, "abstract.roughness": 0.7, "conclusion.roughness": 0.8}
HOOK_ENV = "HFPC_ROUGHNESS_HOOK"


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


def _read(out, name):
    """The stored trace ``name`` (the run's parquet; a legacy CSV of older results), or None.
    (Read only ``.csv`` until issue 23: the parquet traces were never found, so removal.csv, the figure and
    the REPORT.md section were silently missing.)"""
    for p in (Path(out) / "traces" / trace_file(name), Path(out) / "traces" / f"{name}.csv"):
        if p.exists():
            return read_trace(p)
    return None


def _runs(out):
    """(plant, controller, trace) of every removal trace the run stored.  The plants are read from the trace
    names, so an engine profile (``mujoco@native``, python -m paper_repro profiles) counts as its own plant; the
    main run's plants are still in registry order."""
    order = {b: i for i, b in enumerate(backends.available())}
    plants = set()
    for c in CONTROLLERS:
        pre = f"removal_{c}_"
        for p in (Path(out) / "traces").glob(pre + "*"):
            if p.suffix in (".parquet", ".csv"):
                plants.add(p.name[len(pre):].rsplit(".", 1)[0])
    found = []
    for b in sorted(plants, key=lambda b: (order.get(b.split("@")[0], len(order)), b)):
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
    write_text(Path(out) / "removal.csv", buf.getvalue(), newline="")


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


def draw(c):
    """figures/removal.png: depth / nominal and depth vs arc length, one line per controller, one column per
    plant (``c``: a :class:`paper_repro.figures.FigureContext` of the grinding scenario; its disturbance
    windows are shaded).  Also writes ``removal.csv`` into the folder.  None without removal traces."""
    import matplotlib.pyplot as plt  # pyplot only when drawing: the grinding scenario imports this module

    out = c.out
    found = _runs(out)
    plants = list(dict.fromkeys(b for b, _, _ in found))
    if not plants:
        return None
    dist = [c.spec.window(n) for n in ("disturbance_1", "disturbance_2")]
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
                for a, b_end in dist:
                    m = (df["t"] >= a) & (df["t"] < b_end) & df["ratio"].notna()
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
    write_table(out, summary(out))
    return fig
