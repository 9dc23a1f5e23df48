"""Performance metrics used by the paper and by the reproduction.

All functions take plain numpy arrays (``t`` in seconds, uniformly or not
uniformly sampled) and return floats.  Definitions follow the usual control
text-book conventions and are stated in each docstring so a number in
``results/claims.csv`` can be recomputed by hand from its trace.
"""
from __future__ import annotations

import numpy as np

from core._validate import as_float
from core.errors import InvalidParameter

__all__ = [
    "peak",
    "minimum",
    "overshoot_pct",
    "settling_time",
    "steady_state_error",
    "rms_error",
    "max_abs_error",
    "chattering_index",
    "total_variation_rate",
    "time_to_reach",
]


def _arrays(t, x):
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if t.ndim != 1 or x.shape[0] != t.shape[0]:
        raise InvalidParameter("x", x.shape, f"an array whose first axis matches t (len {t.shape[0]})")
    if t.size < 2:
        raise InvalidParameter("t", t.size, "at least 2 samples")
    return t, x


def _window(t, t0, t1):
    t0 = -np.inf if t0 is None else as_float("t0", t0)
    t1 = np.inf if t1 is None else as_float("t1", t1)
    m = (t >= t0) & (t <= t1)
    if not np.any(m):
        raise InvalidParameter("t0/t1", (t0, t1), f"a window inside [{t[0]}, {t[-1]}]")
    return m


def peak(t, x, t0=None, t1=None) -> float:
    """max x over [t0, t1]."""
    t, x = _arrays(t, x)
    return float(np.max(x[_window(t, t0, t1)]))


def minimum(t, x, t0=None, t1=None) -> float:
    """min x over [t0, t1]."""
    t, x = _arrays(t, x)
    return float(np.min(x[_window(t, t0, t1)]))


def overshoot_pct(t, x, target: float, initial: float = 0.0, t0=None, t1=None) -> float:
    """Percent overshoot ``100 * (max x - target) / |target - initial|`` (0 if never above).

    For a step from ``initial`` to ``target`` (the paper: contact force from 0 to
    f_d, so ``(20.76 - 15) / 15 = 38 %``).  A downward step uses the minimum.
    """
    t, x = _arrays(t, x)
    target = as_float("target", target)
    initial = as_float("initial", initial)
    span = abs(target - initial)
    if span == 0:
        raise InvalidParameter("target", target, "target != initial")
    w = x[_window(t, t0, t1)]
    over = (np.max(w) - target) if target >= initial else (target - np.min(w))
    return float(max(over, 0.0) / span * 100.0)


def settling_time(t, x, target: float, t_event: float = 0.0, band: float = 0.02, t1=None,
                  band_ref: float | None = None) -> float:
    """Time after ``t_event`` from which x stays within ``±band·|band_ref|`` of ``target``.

    ``band_ref`` defaults to ``target`` (the ±2 % band of the final value).
    Returns ``inf`` if the signal is outside the band at the end of the window.
    """
    t, x = _arrays(t, x)
    target = as_float("target", target)
    band = as_float("band", band)
    if band <= 0:
        raise InvalidParameter("band", band, "band > 0")
    ref = abs(target if band_ref is None else as_float("band_ref", band_ref))
    tol = band * ref
    m = _window(t, t_event, t1)
    tt, xx = t[m], x[m]
    outside = np.abs(xx - target) > tol
    if outside[-1]:
        return float("inf")
    if not np.any(outside):
        return 0.0
    last = int(np.nonzero(outside)[0][-1])
    return float(tt[last + 1] - as_float("t_event", t_event))


def steady_state_error(t, x, target: float, window: float = 0.2, t1=None) -> float:
    """Mean |x - target| over the last ``window`` seconds before ``t1`` (default: the end)."""
    t, x = _arrays(t, x)
    t_end = t[-1] if t1 is None else as_float("t1", t1)
    m = _window(t, t_end - as_float("window", window), t_end)
    return float(np.mean(np.abs(x[m] - as_float("target", target))))


def rms_error(t, e, t0=None, t1=None) -> float:
    """Root mean square of e over [t0, t1] (all columns together if 2-D)."""
    t, e = _arrays(t, e)
    return float(np.sqrt(np.mean(np.square(e[_window(t, t0, t1)]))))


def max_abs_error(t, e, t0=None, t1=None) -> float:
    t, e = _arrays(t, e)
    return float(np.max(np.abs(e[_window(t, t0, t1)])))


def chattering_index(t, tau, t0=None, t1=None) -> float:
    """Mean absolute second difference of the torque, ``mean_k |tau[k+1] - 2 tau[k] + tau[k-1]|``.

    In N·m per sample.  A smooth torque sampled at step dt gives O(dt^2 |tau''|)
    (about 1e-6 N·m for the paper's trajectories at 1 kHz); a switching term
    ``h·sgn(s)`` that flips sign every step gives up to ``4h``.  Averaged over all
    columns if 2-D.
    """
    t, tau = _arrays(t, tau)
    w = tau[_window(t, t0, t1)]
    if w.shape[0] < 3:
        raise InvalidParameter("t0/t1", (t0, t1), "a window with at least 3 samples")
    return float(np.mean(np.abs(w[2:] - 2.0 * w[1:-1] + w[:-2])))


def total_variation_rate(t, tau, t0=None, t1=None) -> float:
    """Total variation per second, ``sum |tau[k+1] - tau[k]| / duration`` (mean over columns)."""
    t, tau = _arrays(t, tau)
    m = _window(t, t0, t1)
    w, tt = tau[m], t[m]
    tv = np.sum(np.abs(np.diff(w, axis=0)), axis=0)
    return float(np.mean(tv) / (tt[-1] - tt[0]))


def time_to_reach(t, e, threshold: float, t0=None) -> float:
    """First time after which |e| stays below ``threshold`` (inf if never)."""
    t, e = _arrays(t, e)
    thr = as_float("threshold", threshold)
    m = _window(t, t0, None)
    tt = t[m]
    ee = np.abs(e[m]) if e.ndim == 1 else np.max(np.abs(e[m]), axis=1)
    above = ee >= thr
    if above[-1]:
        return float("inf")
    if not np.any(above):
        return float(tt[0])
    return float(tt[int(np.nonzero(above)[0][-1]) + 1])
