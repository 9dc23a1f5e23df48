"""Measurement recipes: how a claim's number is computed from one trace CSV.

A :class:`Measurement` names a trace (``traces/<trace>.parquet``), one or more of its
columns (``signals``), a metric (a function of :mod:`core.metrics` or one of the few
extras below, all of the form ``f(t, x, **kwargs)``) and a ``combine`` rule that turns
the per-signal values into one number.  The run and the tests call the same
:func:`evaluate`, so every measured value in ``claims.csv`` is recomputable from the
written trace (measured on the trace as read back from the written file).
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from core import metrics
from core.process.profile import PROFILE_METRICS

__all__ = ["Measurement", "evaluate", "METRICS", "COMBINE", "write_trace", "read_trace", "trace_file",
           "TRACE_SUFFIX"]


def _value_at(t, x, at: float) -> float:
    """x at the first sample with t >= at."""
    t = np.asarray(t, dtype=np.float64)
    i = int(np.searchsorted(t, at - 1e-12))
    return float(np.asarray(x, dtype=np.float64)[min(i, t.size - 1)])


def _masked(t, x, t0=None, t1=None):
    """(t, x, mask of t0 <= t <= t1) as float arrays (None = open end; core.metrics.window_mask)."""
    t = np.asarray(t, dtype=np.float64)
    return t, np.asarray(x, dtype=np.float64), metrics.window_mask(t, t0, t1)


def _mean(t, x, t0=None, t1=None) -> float:
    """mean of x over [t0, t1]."""
    t, x, m = _masked(t, x, t0, t1)
    return float(np.mean(x[m]))


def _half_p2p(t, x, t0=None, t1=None) -> float:
    """(max - min) / 2 of x over [t0, t1] (the paper's "fluctuations within +-a")."""
    return 0.5 * (metrics.peak(t, x, t0, t1) - metrics.minimum(t, x, t0, t1))


def _mean_abs_dev(t, x, target: float, t0=None, t1=None) -> float:
    """mean |x - target| over [t0, t1]."""
    t, x, m = _masked(t, x, t0, t1)
    return float(np.mean(np.abs(x[m] - target)))


def _max_jump(t, x, t0=None, t1=None) -> float:
    """max |x[k+1] - x[k]| over [t0, t1] (continuity of a sampled curve)."""
    t, x, m = _masked(t, x, t0, t1)
    return float(np.max(np.abs(np.diff(x[m]))))


def _domain_mask(t, t0=None, t1=None, exclude=()):
    """Window [t0, t1] minus every declared ``exclude`` interval ``[a, b)`` (the claim's stated domain)."""
    t, _, m = _masked(t, t, t0, t1)
    for a, b in exclude:
        m &= ~((t >= a) & (t < b))
    if not m.any():
        raise ValueError(f"the domain [{t0}, {t1}] minus {list(exclude)} holds no sample")
    return m


def _peak_abs_domain(t, x, t0=None, t1=None, exclude=()) -> float:
    """max |x| over [t0, t1] outside the ``exclude`` intervals."""
    m = _domain_mask(t, t0, t1, exclude)
    return float(np.max(np.abs(np.asarray(x, dtype=np.float64)[m])))


def _mean_abs_dev_domain(t, x, target: float, t0=None, t1=None, exclude=()) -> float:
    """mean |x - target| over [t0, t1] outside the ``exclude`` intervals."""
    m = _domain_mask(t, t0, t1, exclude)
    return float(np.mean(np.abs(np.asarray(x, dtype=np.float64)[m] - target)))


def _time_to_reach_window(t, x, threshold: float, t0=None, t1=None) -> float:
    """core.metrics.time_to_reach restricted to [t0, t1] (time after which |x| stays below threshold)."""
    t, x, m = _masked(t, x, None, t1)
    return metrics.time_to_reach(t[m], x[m], threshold, t0)


def _first_entry(t, x, threshold: float, offset: float = 0.0) -> float:
    """(first time with |x| <= threshold) - offset; inf if never (a bound's margin when offset = the bound)."""
    t = np.asarray(t, dtype=np.float64)
    hit = np.flatnonzero(np.abs(np.asarray(x, dtype=np.float64)) <= threshold)
    return float(t[hit[0]] - offset) if hit.size else math.inf


def _decay_rate_ratio(t, x, hi: float = 1e-1, lo: float = 1e-12) -> float:
    """Log-decay rate of |x| over its last decade before ``lo`` divided by that over its first decade after ``hi``.

    Rate of a decade ``[a, a/10]`` = ln(10) / (time between the first samples with |x| <= a and <= a/10).
    Exponential decay gives 1; a finite-time decay ``|x| ~ (t_f - t)^p`` speeds up by ``10^(1/p)`` per
    decade (inf when |x| is exactly 0 before the last decade ends).  NaN if |x| never gets below ``lo``.
    """
    t = np.asarray(t, dtype=np.float64)
    a = np.abs(np.asarray(x, dtype=np.float64))

    def first(level):
        k = np.flatnonzero(a <= level)
        return float(t[k[0]]) if k.size else math.nan

    d_first, d_last = first(hi / 10.0) - first(hi), first(lo) - first(10.0 * lo)
    if not (math.isfinite(d_first) and math.isfinite(d_last)):
        return math.nan
    return math.inf if d_last <= 0.0 else d_first / d_last


def _rank_corr_abs(t, x) -> float:
    """Spearman rank correlation of x with |t| (< 0: x falls as |t| grows; pandas' spearman)."""
    return float(pd.Series(np.abs(np.asarray(t, dtype=np.float64))).corr(
        pd.Series(np.asarray(x, dtype=np.float64)), method="spearman"))


METRICS = {
    "rank_corr_abs": _rank_corr_abs,
    "first_entry": _first_entry,
    "decay_rate_ratio": _decay_rate_ratio,
    "time_to_reach_window": _time_to_reach_window,
    "peak": metrics.peak,
    "minimum": metrics.minimum,
    "overshoot_pct": metrics.overshoot_pct,
    "settling_time": metrics.settling_time,
    "steady_state_error": metrics.steady_state_error,
    "rms_error": metrics.rms_error,
    "max_abs_error": metrics.max_abs_error,
    "chattering_index": metrics.chattering_index,
    "time_to_reach": metrics.time_to_reach,
    "value_at": _value_at,
    "mean": _mean,
    "half_p2p": _half_p2p,
    "mean_abs_dev": _mean_abs_dev,
    "max_jump": _max_jump,
    "peak_abs_domain": _peak_abs_domain,
    "mean_abs_dev_domain": _mean_abs_dev_domain,
}
METRICS.update(PROFILE_METRICS)  # removal-depth profile statistics (core.process.profile)


def _c_first(v):
    return v[0]


def _c_improve_pct(v):  # 100 (1 - a / b): "a is x % better / faster than b"
    return 100.0 * (1.0 - v[0] / v[1]) if math.isfinite(v[0]) and math.isfinite(v[1]) and v[1] != 0 else math.nan


def _c_margin(v):  # min(others) - first: > 0 when the first is the smallest
    return min(v[1:]) - v[0]


def _c_ratio(v):
    return v[0] / v[1] if v[1] != 0 else math.inf


def _c_diff(v):  # first - second
    return v[0] - v[1]


def _c_abs_diff(v):  # |first - second|
    return abs(v[0] - v[1])


def _c_min(v):
    return min(v)


def _c_max(v):
    return max(v)


def _c_top2_margin(v):  # v = per-joint values; margin by which joints 3 and 4 exceed all others
    return min(v[2], v[3]) - max(v[0], v[1], *v[4:])


def _c_pair_margin(v):  # v = [a1, b1, a2, b2, ...]: min_i (a_i - b_i)
    return min(v[i] - v[i + 1] for i in range(0, len(v), 2))


def _c_ratio_halves(v):  # mean(first half) / mean(second half)
    h = len(v) // 2
    return float(np.mean(v[:h]) / np.mean(v[h:]))


COMBINE = {"pair_margin": _c_pair_margin, "abs_diff": _c_abs_diff, "ratio_halves": _c_ratio_halves,
           "first": _c_first, "improve_pct": _c_improve_pct, "margin": _c_margin, "ratio": _c_ratio,
           "diff": _c_diff, "min": _c_min, "max": _c_max, "top2_margin": _c_top2_margin}


@dataclass(frozen=True)
class Measurement:
    """One measured number of one claim on one backend (or a cross-simulator metric if ``claim_id`` is None)."""

    claim_id: str | None
    backend: str
    trace: str
    signals: tuple
    metric: str
    kwargs: dict = field(default_factory=dict)
    combine: str = "first"
    scenario: str = ""
    controller: str = ""
    label: str = ""
    variant: str = "primary"
    scale: float = 1.0

    def recipe(self) -> str:
        return json.dumps({"metric": self.metric, "kwargs": self.kwargs, "combine": self.combine,
                           "scale": self.scale}, sort_keys=True)


def evaluate(df: pd.DataFrame, m: Measurement) -> float:
    """The number ``m`` describes, computed from the trace ``df``."""
    f = METRICS[m.metric]
    t = df["t"].to_numpy()
    vals = [float(f(t, df[s].to_numpy(), **m.kwargs)) for s in m.signals]
    return float(COMBINE[m.combine](vals)) * m.scale


TRACE_DIGITS = 10  # significant digits of the legacy CSV traces
TRACE_SUFFIX = ".parquet"  # the format the run writes (see write_trace)


def trace_file(name: str) -> str:
    """File name of the trace ``name`` as the run writes it (``traces/<name>.parquet``)."""
    return f"{name}{TRACE_SUFFIX}"


def write_trace(df: pd.DataFrame, path, metadata: dict | None = None) -> pd.DataFrame:
    """CSV with ``TRACE_DIGITS`` significant digits; returns the trace as read back.

    Written in place: the pipeline writes every trace into a temporary results folder
    that it swaps in whole when the run is complete (paper_repro.pipeline.run_all).

    ``.parquet`` (what the run writes): every float64 exactly (no rounding), zstd with the
    byte-stream-split encoding (float columns of smooth signals compress well), through
    pyarrow, about 20x faster than the CSV writer.  ``.csv`` (legacy): ``TRACE_DIGITS``
    significant digits.  Measured values are computed from the read-back trace, so every
    number in claims.csv is exactly recomputable from the file.
    """
    if df.columns[0] != "t":
        raise ValueError(f"trace {path}: first column must be 't'")
    path = os.fspath(path)
    if path.endswith(".parquet"):
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pandas(df, preserve_index=False)
        if metadata:  # e.g. the robot of a --robot run, as parquet key-value metadata
            table = table.replace_schema_metadata({**table.schema.metadata, **{
                f"hfpc.{k}".encode(): str(v).encode() for k, v in metadata.items()}})
        pq.write_table(table, path, compression="zstd", use_dictionary=False, use_byte_stream_split=True)
    else:
        df.to_csv(path, index=False, float_format=f"%.{TRACE_DIGITS}g")
    return read_trace(path)


def read_trace(path) -> pd.DataFrame:
    """A stored trace (``.parquet``, float64 columns, delta traces decoded: paper_repro.trace_store.read; or
    ``.csv`` / ``.csv.gz`` of older results)."""
    import os

    if os.fspath(path).endswith(".parquet"):
        from paper_repro.trace_store import read

        return read(path)
    return pd.read_csv(path)
