"""Depth profile along the path: centre line, band lengths, roughness proxy, roughness hook, metrics.

The metric functions have the ``f(t, x, **kwargs)`` form of :mod:`core.metrics` so a
recipe in ``claims.csv`` can recompute them from a stored profile trace; ``t`` of a
profile trace is the time at which the tool centre first reached the bin, so time
windows select the bins the tool passed in that window.  ``exclude`` is a list of
``[a, b]`` time windows left out.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from core.errors import InvalidParameter, InvalidShape
from core.process.preston import RemovalGrid
from core.process.signals import SIGNAL_METRICS

__all__ = ["centre_profile", "band_lengths", "segment_std", "apply_roughness_hook", "PROFILE_METRICS",
           "ISO4288_SAMPLING_LENGTH"]

#: ISO 4288 sampling length (cut-off) for 0.1 um < Ra <= 2 um: 0.8 mm
ISO4288_SAMPLING_LENGTH = 0.8e-3


def centre_profile(grid: RemovalGrid, depth) -> np.ndarray:
    """Depth along the path centre line: mean of the lateral cells whose centre is within dw/2 of w = 0."""
    d = np.asarray(depth, dtype=np.float64)
    if d.shape != (grid.n_s, grid.n_w):
        raise InvalidShape("depth", depth, f"shape ({grid.n_s}, {grid.n_w})", f"got {d.shape}")
    sel = np.abs(grid.w_centres) <= 0.5 * grid.dw * (1 + 1e-9)
    return d[:, sel].mean(axis=1)


def band_lengths(depth, nominal, band: float, ds: float, mask=None) -> tuple[float, float]:
    """(over-grinding length, under-grinding length) [m]: bins with ``d > (1+band) d_nom`` / ``d < (1-band) d_nom``.

    Only bins with ``d_nom > 0`` (and ``mask``) count; each counts ``ds``.
    """
    d = np.asarray(depth, dtype=np.float64)
    n = np.asarray(nominal, dtype=np.float64)
    if d.shape != n.shape:
        raise InvalidShape("nominal", nominal, f"shape {d.shape} (like depth)", f"got {n.shape}")
    if not (0.0 < band < 1.0):
        raise InvalidParameter("band", band, "0 < band < 1")
    if not ds > 0:
        raise InvalidParameter("ds", ds, "ds > 0")
    m = n > 0 if mask is None else (n > 0) & np.asarray(mask, dtype=bool)
    return float(np.sum(d[m] > (1 + band) * n[m]) * ds), float(np.sum(d[m] < (1 - band) * n[m]) * ds)


def segment_std(x, n_seg: int) -> float:
    """Mean over consecutive complete segments of ``n_seg`` samples of the RMS deviation from each
    segment's least-squares mean line.

    With ``n_seg`` = sampling length / ds this is the removal-depth roughness PROXY: an
    Rq-like spread of the simulated depth about its mean line over one ISO sampling
    length (the mean line removes the slow depth trend of the feed profile, as the
    mean line of ISO 4287 does).  It is not Ra: the Preston map resolves the patch scale
    (mm), not the grit scale that makes Ra.  NaN when there is no complete segment.
    """
    a = np.asarray(x, dtype=np.float64)
    a = a[np.isfinite(a)]
    n_seg = int(n_seg)
    if n_seg < 3:
        raise InvalidParameter("n_seg", n_seg, "n_seg >= 3 samples per sampling length")
    k = a.size // n_seg
    if k == 0:
        return float("nan")
    seg = a[:k * n_seg].reshape(k, n_seg)
    u = np.arange(n_seg) - 0.5 * (n_seg - 1)
    slope = seg @ u / (u @ u)
    res = seg - seg.mean(axis=1, keepdims=True) - slope[:, None] * u[None, :]
    return float(np.mean(np.sqrt(np.mean(res * res, axis=1))))


def apply_roughness_hook(hook: Callable, s, depth) -> float:
    """Ra [m] from a user-supplied calibrated roughness model ``hook(s, depth) -> Ra``.

    The suite has no roughness model: without a hook roughness claims stay
    not-simulable.  The hook's output must be a finite non-negative number.
    """
    if not callable(hook):
        raise InvalidParameter("roughness_hook", hook, "a callable hook(s, depth) -> Ra [m]")
    s = np.asarray(s, dtype=np.float64)
    d = np.asarray(depth, dtype=np.float64)
    if s.shape != d.shape or s.ndim != 1:
        raise InvalidShape("depth", depth, f"a 1-D profile like s (shape {s.shape})", f"got {d.shape}")
    v = hook(s.copy(), d.copy())
    try:
        ra = float(v)
    except (TypeError, ValueError):
        raise InvalidParameter("roughness_hook output", v, "a finite number Ra >= 0 [m]") from None
    if not np.isfinite(ra) or ra < 0:
        raise InvalidParameter("roughness_hook output", v, "a finite number Ra >= 0 [m]")
    return ra


# --------------------------------------------------------------- metrics f(t, x, **kw)
def _mask(t, x, t0=None, t1=None, exclude=()):
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    m = np.isfinite(x) & np.isfinite(t)
    if t0 is not None:
        m &= t >= t0
    if t1 is not None:
        m &= t <= t1
    for a, b in exclude:
        m &= ~((t >= a) & (t < b))
    return x[m]


def _std(t, x, t0=None, t1=None, exclude=()) -> float:
    """std of the finite x over the window (population)."""
    v = _mask(t, x, t0, t1, exclude)
    return float(np.std(v)) if v.size else float("nan")


def _finite_mean(t, x, t0=None, t1=None, exclude=()) -> float:
    v = _mask(t, x, t0, t1, exclude)
    return float(np.mean(v)) if v.size else float("nan")


def _finite_min(t, x, t0=None, t1=None, exclude=()) -> float:
    v = _mask(t, x, t0, t1, exclude)
    return float(np.min(v)) if v.size else float("nan")


def _finite_max(t, x, t0=None, t1=None, exclude=()) -> float:
    v = _mask(t, x, t0, t1, exclude)
    return float(np.max(v)) if v.size else float("nan")


def _band_length(t, x, ds, above=None, below=None, t0=None, t1=None, exclude=()) -> float:
    """ds x number of finite x above ``above`` (or below ``below``): an over/under-grinding length of a ratio."""
    if (above is None) == (below is None):
        raise InvalidParameter("above/below", (above, below), "exactly one of above, below")
    v = _mask(t, x, t0, t1, exclude)
    return float(ds * np.sum(v > above if above is not None else v < below))


def _max_abs_dev_finite(t, x, target, t0=None, t1=None, exclude=()) -> float:
    v = _mask(t, x, t0, t1, exclude)
    return float(np.max(np.abs(v - target))) if v.size else float("nan")


def _segment_std_metric(t, x, n_seg, t0=None, t1=None, exclude=()) -> float:
    return segment_std(_mask(t, x, t0, t1, exclude), n_seg)


PROFILE_METRICS = {
    "finite_mean": _finite_mean,
    "finite_std": _std,
    "finite_min": _finite_min,
    "finite_max": _finite_max,
    "band_length": _band_length,
    "max_abs_dev_finite": _max_abs_dev_finite,
    "segment_std": _segment_std_metric,
}
PROFILE_METRICS.update(SIGNAL_METRICS)  # the grinding claims' domain / vibration metrics (core.process.signals)
