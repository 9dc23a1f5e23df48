"""Drawing helpers of paper_repro.figures: plant overlays with a residual panel, paper-value bands coloured by
verdict, evaluation windows, and legends outside the axes (so that no two labels overlap)."""
from __future__ import annotations

import math

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from paper_repro.registry import parse_tolerance
from paper_repro.verdict import tolerance_text

__all__ = ["STYLE", "VERDICT_COLOR", "overlay", "paper_band", "window", "legend", "verdict_summary",
           "overlapping_texts", "plant_handles"]

STYLE = {"reference": "-", "mujoco": "--", "pybullet": "-.", "dart": ":"}
VERDICT_COLOR = {"reproduced": "tab:green", "deviates": "tab:red", "mixed": "tab:orange", "fragile": "tab:olive"}


#: ENGINE@PROFILE plants (``python -m paper_repro profiles``): one dash pattern per engine and profile
_PROFILE_STYLE = {("mujoco", "native"): (0, (6, 1)), ("pybullet", "native"): (0, (3, 1, 1, 1)),
                  ("dart", "native"): (0, (1, 1)), ("mujoco", "defaults"): (0, (8, 2, 1, 2)),
                  ("pybullet", "defaults"): (0, (3, 3)), ("dart", "defaults"): (0, (2, 1, 2, 4))}


def _style(plant: str):
    eng, _, prof = plant.partition("@")
    if prof:
        return _PROFILE_STYLE.get((eng, prof), (0, (1, 3)))
    return STYLE.get(eng, (0, (1, 2)))


def plant_handles(plants, suffix: str = "") -> list:
    """Legend proxies: one black line per plant in its line style."""
    return [Line2D([], [], color="k", ls=_style(p), lw=1.0, label=p + suffix) for p in plants]


def overlay(ax, axr, traces, col, color, *, transform=None, ref="reference", lw=0.8):
    """Plot ``col`` of every plant's trace on ``ax`` (line style = plant) and plant - reference on ``axr``.

    Returns the max |plant - reference| over the plants (nan without a reference trace)."""
    f = transform or (lambda y: y)
    base = dict(traces).get(ref)
    worst = math.nan
    for plant, df in traces:
        if col not in df:
            continue
        y = f(df[col].to_numpy())
        ax.plot(df["t"], y, ls=_style(plant), color=color, lw=lw)
        if base is not None and plant != ref and axr is not None:
            yr = f(base[col].to_numpy())
            n = min(len(y), len(yr))
            d = y[:n] - yr[:n]
            axr.plot(df["t"].to_numpy()[:n], d, ls=_style(plant), color=color, lw=lw)
            m = float(np.max(np.abs(d))) if n else math.nan
            worst = m if math.isnan(worst) else max(worst, m)
    return worst


def residual_title(axr, worst, unit="") -> None:
    axr.set_title("plant − reference" + (f" (max |Δ| = {worst:.2g}{unit})" if math.isfinite(worst) else
                                         " (no reference trace)"), fontsize=7, loc="left")
    axr.axhline(0.0, color="0.6", lw=0.5)


def verdict_summary(rows, cid, variant="primary") -> tuple[str, str]:
    """(``"deviates"``/``"reproduced"``/``"mixed"``, short text) of a claim's rows in this run."""
    rs = [r for r in rows if r["claim_id"] == cid and r.get("variant", "primary") in (variant, "")]
    if not rs:
        return "", "not run"
    parts, seen = [], {}
    for r in rs:
        seen.setdefault(r["verdict"], []).append(r)
    for v, group in sorted(seen.items()):
        vals = [float(r["measured"]) for r in group if r["measured"] not in ("", None)]
        rng = "" if not vals else (f" {min(vals):.3g}" if max(vals) - min(vals) <= 1e-9 * max(1.0, abs(max(vals)))
                                   else f" {min(vals):.3g}–{max(vals):.3g}")
        plants = sorted({r["backend"] for r in group})
        where = (f"all {len(plants)} plants" if len(seen) == 1 and len(plants) > 3 else
                 ", ".join(plants) if len(plants) <= 4 else f"{len(plants)} plants")
        parts.append(f"{v} on {where}{rng}")
    kind = next(iter(seen)) if len(seen) == 1 else "mixed"
    return kind, "; ".join(parts)


def _band(claim) -> tuple[float, float] | None:
    op, a = parse_tolerance(claim.tolerance)
    p = claim.paper_value
    if op == "rel":
        return p - a[0] * abs(p), p + a[0] * abs(p)
    if op == "abs":
        return p - a[0], p + a[0]
    if op == "range":
        return a[0], a[1]
    return None


def paper_band(ax, claims, rows, cid, what, unit="", variant="primary"):
    """Shade the paper's value of claim ``cid`` with its tolerance band, coloured by the run's verdict.

    Returns a legend handle whose label gives the value, the tolerance and the verdicts (None if unknown)."""
    c = claims.get(cid)
    if c is None or c.paper_value is None or not math.isfinite(c.paper_value):
        return None
    kind, text = verdict_summary(rows, cid, variant)
    color = VERDICT_COLOR.get(kind, "0.4")
    band = _band(c)
    if band is not None:
        ax.axhspan(*band, color=color, alpha=0.12, lw=0)
    ax.axhline(c.paper_value, color=color, ls=(0, (4, 2)), lw=0.8)
    return Patch(facecolor=color, alpha=0.35, label=f"paper {what} {c.paper_value:g}{unit} ({tolerance_text(c)}): "
                                                      f"{text}")


def window(ax, t0, t1, label=None):
    """Shade an evaluation window; returns a legend handle when ``label`` is given."""
    ax.axvspan(t0, t1, color="tab:blue", alpha=0.07, lw=0)
    return Patch(facecolor="tab:blue", alpha=0.2, label=label) if label else None


def legend(ax, handles, **kw):
    """One legend outside the axes, to the right (labels never overlap the data or each other)."""
    hs = [h for h in handles if h is not None]
    if hs:
        ax.legend(handles=hs, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=6, borderaxespad=0.0,
                  frameon=False, **kw)


def _texts(fig) -> list:
    out = list(fig.texts)
    for lg in fig.legends:
        out += [*lg.get_texts(), lg.get_title()]
    for ax in fig.axes:
        out += [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label, ax.xaxis.get_offset_text(),
                ax.yaxis.get_offset_text(), *ax.texts]
        lg = ax.get_legend()
        if lg is not None:
            out += [*lg.get_texts(), lg.get_title()]
    return out


def overlapping_texts(fig) -> list[tuple[str, str]]:
    """Pairs of drawn, non-empty labels of ``fig`` (titles, axis labels, offset texts, annotations, legend
    entries; tick labels left out) whose rendered bounding boxes overlap by more than a pixel."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    items = []
    for t in _texts(fig):
        if t.get_visible() and t.get_text().strip():
            bb = t.get_window_extent(r)
            if bb.width > 0 and bb.height > 0:
                items.append((t.get_text(), bb))
    out = []
    for i in range(len(items)):
        for j in range(i + 1, len(items)):
            a, b = items[i][1], items[j][1]
            w = min(a.x1, b.x1) - max(a.x0, b.x0)
            h = min(a.y1, b.y1) - max(a.y0, b.y0)
            if w > 1.0 and h > 1.0:
                out.append((items[i][0], items[j][0]))
    return out
