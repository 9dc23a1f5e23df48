"""Signal metrics of the grinding claims (pure numpy/scipy, no simulator): domain statistics and vibration level.

Every metric has the signature of ``paper_repro.measure.METRICS`` (``f(t, x, **kw) -> float``)
and is registered there through :data:`core.process.profile.PROFILE_METRICS`.

* ``half_p2p_domain``: (max - min) / 2 of x over ``[t0, t1]`` minus the ``exclude``
  intervals ``[a, b)`` (the fluctuation over a claim's stated domain);
* ``rms_domain``: root mean square of x over the same domain;
* ``highpass_rms``: RMS over the union of ``windows`` (``[a, b)`` pairs) of the component
  of x above ``f_c`` [Hz]: a zero-phase Butterworth high-pass of order ``order``
  (``scipy.signal.butter`` + ``sosfiltfilt``) of the WHOLE signal, evaluated in the
  windows (so filter start-up transients at the trace ends never enter a window).  By
  Parseval this is the square root of the signal's spectral energy above ``f_c`` per unit
  time.  The samples must be uniformly spaced (checked to 1e-6 relative).
"""
from __future__ import annotations

import numpy as np

from core._validate import as_float, check_int
from core.errors import InvalidParameter

__all__ = ["domain_mask", "half_p2p_domain", "rms_domain", "highpass", "highpass_rms", "SIGNAL_METRICS"]


def domain_mask(t, t0=None, t1=None, exclude=()) -> np.ndarray:
    """Samples with t0 <= t <= t1 outside every ``[a, b)`` of ``exclude``; an empty domain raises."""
    t = np.asarray(t, dtype=np.float64)
    m = np.ones(t.shape, dtype=bool)
    if t0 is not None:
        m &= t >= as_float("t0", t0)
    if t1 is not None:
        m &= t <= as_float("t1", t1)
    for iv in exclude:
        if len(iv) != 2 or not iv[0] < iv[1]:
            raise InvalidParameter("exclude", exclude, "a sequence of [a, b) intervals with a < b")
        m &= ~((t >= iv[0]) & (t < iv[1]))
    if not m.any():
        raise InvalidParameter("domain", (t0, t1, list(exclude)), "a window holding at least one sample")
    return m


def half_p2p_domain(t, x, t0=None, t1=None, exclude=()) -> float:
    v = np.asarray(x, dtype=np.float64)[domain_mask(t, t0, t1, exclude)]
    return float(0.5 * (np.max(v) - np.min(v)))


def rms_domain(t, x, t0=None, t1=None, exclude=()) -> float:
    v = np.asarray(x, dtype=np.float64)[domain_mask(t, t0, t1, exclude)]
    return float(np.sqrt(np.mean(v * v)))


def highpass(t, x, f_c: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth high-pass of x above f_c [Hz] (uniform sampling required)."""
    from scipy.signal import butter, sosfiltfilt

    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if t.ndim != 1 or x.shape != t.shape or t.size < 16 or not np.all(np.isfinite(x)):
        raise InvalidParameter("x", x.shape, f"a finite 1-D signal of >= 16 samples matching t {t.shape}")
    dt = np.diff(t)
    h = float(np.mean(dt))
    if not h > 0 or np.max(np.abs(dt - h)) > 1e-6 * h:
        raise InvalidParameter("t", (float(np.min(dt)), float(np.max(dt))), "uniformly spaced sample times")
    fc = as_float("f_c", f_c)
    fs = 1.0 / h
    if not 0.0 < fc < 0.5 * fs:
        raise InvalidParameter("f_c", fc, f"0 < f_c < the Nyquist frequency {0.5 * fs:g} Hz")
    order = check_int("order", order, 1, 10)
    sos = butter(order, fc, btype="highpass", fs=fs, output="sos")
    return sosfiltfilt(sos, x)


def highpass_rms(t, x, f_c: float, windows, order: int = 4) -> float:
    """RMS of the > f_c component of x over the union of ``windows`` ([a, b) pairs)."""
    t = np.asarray(t, dtype=np.float64)
    y = highpass(t, x, f_c, order)
    m = np.zeros(t.shape, dtype=bool)
    for iv in windows:
        if len(iv) != 2 or not iv[0] < iv[1]:
            raise InvalidParameter("windows", windows, "a sequence of [a, b) intervals with a < b")
        m |= (t >= iv[0]) & (t < iv[1])
    if not m.any():
        raise InvalidParameter("windows", windows, "windows holding at least one sample")
    return float(np.sqrt(np.mean(y[m] ** 2)))


SIGNAL_METRICS = {"half_p2p_domain": half_p2p_domain, "rms_domain": rms_domain, "highpass_rms": highpass_rms}
