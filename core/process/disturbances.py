"""Process disturbances of grinding, engine-neutral: a workpiece-surface wrapper.

:class:`ProcessDisturbance` declares three options (all off by default = the paper's
literal setting, where none is modelled):

* surface waviness: the surface is offset along its normal by
  ``A_w sin(2 pi s / lambda_w)`` (``s`` = arc length of the tool along the path), so the
  penetration is ``d + A_w sin(...)``;
* spindle vibration: a normal force ``F_v sin(2 pi f_v t)`` added to the contact force
  while in contact (the wheel's imbalance transmitted through the contact; total
  normal force clamped at >= 0, no adhesion);
* workpiece stiffness variation: ``k_e (1 + delta_k sin(2 pi s / lambda_k))``.

:class:`ProcessSurface` wraps any surface of :mod:`core.force.contact` and is passed as
``backends.Contact(surface=ProcessSurface(...))``: the plant's analytic contact calls
``contact_wrench(p, v, k_e, b_e)`` after every step, so the disturbance enters the
true contact force, the F/T sensor and the reaction on the robot identically on every
engine (``mode='analytic'`` only: native engine contacts never see it).  Its clock is
advanced by :meth:`ProcessSurface.on_step`, to be given to
``core.runner.run_closed_loop(on_step=...)``; the contact force computed during step
``k`` belongs to the end of that step, so the clock is set to ``t_k + dt``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core._validate import as_float, check_range
from core.errors import InvalidParameter
from core.force.contact import Plane
from core.process._kernels import PROCESS, SIZE, arc_length, plane_process_wrench, process_wrench

__all__ = ["ProcessDisturbance", "ProcessSurface", "PathCoordinate"]


def _num(obj, name, lo=None, hi=None, lo_open=True, hi_open=True):
    raw = getattr(obj, name)
    v = as_float(name, raw)
    check_range(name, v, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, original=raw)
    object.__setattr__(obj, name, v)


@dataclass(frozen=True)
class ProcessDisturbance:
    """Declared process-disturbance options (SI units); every default switches its effect off.

    waviness_amplitude : A_w [m], ``0 <= A_w <= 1e-3``.
    waviness_wavelength : lambda_w [m] along the path, ``1e-4 <= . <= 1``.  Default 0.02.
    spindle_frequency : f_v [Hz], ``0 <= f_v <= 500`` (the paper's spindle: up to about
        10,000 rpm = 167 Hz; the 1 kHz plant samples it as a piecewise-constant force,
        so f_v must stay below the 500 Hz Nyquist limit).
    spindle_force : F_v [N] amplitude, ``0 <= F_v <= 50``.
    stiffness_variation : delta_k (relative), ``0 <= delta_k < 1``.
    stiffness_wavelength : lambda_k [m] along the path, ``1e-4 <= . <= 1``.  Default 0.05.
    phase : [rad] of the spindle sinusoid, default 0.
    """

    waviness_amplitude: float = 0.0
    waviness_wavelength: float = 0.02
    spindle_frequency: float = 0.0
    spindle_force: float = 0.0
    stiffness_variation: float = 0.0
    stiffness_wavelength: float = 0.05
    phase: float = 0.0

    def __post_init__(self) -> None:
        _num(self, "waviness_amplitude", 0.0, 1e-3, lo_open=False, hi_open=False)
        _num(self, "waviness_wavelength", 1e-4, 1.0, lo_open=False, hi_open=False)
        _num(self, "spindle_frequency", 0.0, 500.0, lo_open=False, hi_open=False)
        _num(self, "spindle_force", 0.0, 50.0, lo_open=False, hi_open=False)
        _num(self, "stiffness_variation", 0.0, 1.0, lo_open=False)
        _num(self, "stiffness_wavelength", 1e-4, 1.0, lo_open=False, hi_open=False)
        _num(self, "phase")

    @property
    def active(self) -> bool:
        return (self.waviness_amplitude > 0 or (self.spindle_force > 0 and self.spindle_frequency > 0)
                or self.stiffness_variation > 0)

    def offset(self, s):
        """Surface offset along the inward normal [m] at arc length s (vectorised)."""
        return self.waviness_amplitude * np.sin(2 * np.pi * np.asarray(s, dtype=float) / self.waviness_wavelength)

    def stiffness_factor(self, s):
        return 1.0 + self.stiffness_variation * np.sin(2 * np.pi * np.asarray(s, dtype=float)
                                                       / self.stiffness_wavelength)

    def spindle(self, t):
        """Spindle vibration normal force [N] at time t (vectorised)."""
        return self.spindle_force * np.sin(2 * np.pi * self.spindle_frequency * np.asarray(t, dtype=float)
                                           + self.phase)


class PathCoordinate:
    """Arc length of the projection of a point on a polyline path (nearest segment).

    ``points`` (N, 3), N >= 2, sampled densely along the tool path; the result is the
    arc length from the first point, clamped to the polyline.
    """

    def __init__(self, points) -> None:
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2 or not np.all(np.isfinite(p)):
            raise InvalidParameter("points", points, "a finite (N, 3) polyline with N >= 2")
        seg = np.diff(p, axis=0)
        ln = np.linalg.norm(seg, axis=1)
        keep = ln > 0
        if not np.any(keep):
            raise InvalidParameter("points", points, "a polyline of non-zero length")
        self._a = p[:-1][keep]
        self._u = seg[keep] / ln[keep, None]
        self._l = ln[keep]
        self._s0 = np.concatenate([[0.0], np.cumsum(self._l)[:-1]])
        self.length = float(np.sum(self._l))

    def __call__(self, p) -> float:
        """The arc length at ``p`` (a 3-vector), compiled (:func:`core.process._kernels.arc_length`)."""
        q = np.asarray(p, dtype=np.float64)
        if q.shape != (3,):
            raise InvalidParameter("p", p, "a 3-vector")
        return float(arc_length(self._a, self._u, self._l, self._s0, q))

    def reference(self, p) -> float:
        """The readable numpy twin of :meth:`__call__` (the same arithmetic to rounding; tests)."""
        q = np.asarray(p, dtype=np.float64)
        r = q - self._a
        ru = np.einsum("ij,ij->i", r, self._u)
        u = np.minimum(np.maximum(ru, 0.0), self._l)  # = np.clip(ru, 0, l), without its Python wrapper
        d2 = np.einsum("ij,ij->i", r, r) - 2 * u * ru + u * u
        k = int(np.argmin(d2))
        return float(self._s0[k] + u[k])


class ProcessSurface:
    """A workpiece surface with process disturbances (duck-types the :mod:`core.force.contact` surfaces)."""

    def __init__(self, base, disturbance: ProcessDisturbance, arc_length, dt: float) -> None:
        for meth in ("contact_wrench", "signed_distance", "normal"):
            if not callable(getattr(base, meth, None)):
                raise InvalidParameter("base", base, f"a surface with a {meth}() method")
        if not isinstance(disturbance, ProcessDisturbance):
            raise InvalidParameter("disturbance", disturbance, "a core.process.ProcessDisturbance")
        if not callable(arc_length):
            raise InvalidParameter("arc_length", arc_length, "a callable p -> arc length s [m]")
        self.base = base
        self.disturbance = disturbance
        self.arc_length = arc_length
        self.dt = as_float("dt", dt)
        if not self.dt > 0:
            raise InvalidParameter("dt", dt, "dt > 0")
        self.t = 0.0
        prm = np.zeros(SIZE)
        for f in ("waviness_amplitude", "waviness_wavelength", "spindle_frequency", "spindle_force",
                  "stiffness_variation", "stiffness_wavelength", "phase"):
            prm[PROCESS.offset(f)] = getattr(disturbance, f)
        self._plane = isinstance(base, Plane)  # its distance and normal inside the kernel too
        if self._plane:
            o = PROCESS.offset("plane_point")
            prm[o:o + 3] = base.point
            o = PROCESS.offset("plane_normal")
            prm[o:o + 3] = base.normal()
        self._prm = prm
        # the compiled path needs the polyline of a PathCoordinate; any other arc-length callable: the reference
        self._poly = ((arc_length._a, arc_length._u, arc_length._l, arc_length._s0)
                      if isinstance(arc_length, PathCoordinate) else None)
        self._out = np.zeros(3)

    # the runner's on_step(k, t, plant) hook
    def on_step(self, k, t, plant) -> None:
        self.t = float(t) + self.dt

    def normal(self, p):
        return self.base.normal(p)

    def signed_distance(self, p) -> float:
        d = self.base.signed_distance(p)
        if self.disturbance.waviness_amplitude > 0:
            d += float(self.disturbance.offset(self.arc_length(p)))
        return d

    def contact_wrench(self, p_tool, v_tool, k_e: float, b_e: float, clamp: bool = True) -> np.ndarray:
        """Force (3-vector) the tool exerts on the workpiece: the base surface's eq. (38) with the declared
        disturbances (module doc), compiled (:mod:`core.process._kernels`; :meth:`reference_wrench` is the
        readable twin, equal to rounding)."""
        if self._poly is None:
            return self.reference_wrench(p_tool, v_tool, k_e, b_e, clamp)
        p = np.asarray(p_tool, dtype=np.float64)
        v = np.asarray(v_tool, dtype=np.float64)
        if p.shape != (3,) or v.shape != (3,):
            raise InvalidParameter("p_tool, v_tool", (p.shape, v.shape), "two 3-vectors")
        out = self._out
        if self._plane:
            plane_process_wrench(p, v, float(k_e), float(b_e), bool(clamp), self.t, self._prm, *self._poly, out)
        else:
            dn = getattr(self.base, "distance_and_normal", None)
            if dn is not None:  # one gradient evaluation (core.force.contact.SplineSurface)
                d, n = dn(p)
            else:
                d, n = self.base.signed_distance(p), self.base.normal(p)
            d, n = float(d), np.asarray(n, dtype=np.float64)
            process_wrench(p, v, d, n, float(k_e), float(b_e), bool(clamp), self.t, self._prm, *self._poly, out)
        return out.copy()

    def reference_wrench(self, p_tool, v_tool, k_e: float, b_e: float, clamp: bool = True) -> np.ndarray:
        """The readable numpy twin of :meth:`contact_wrench`."""
        dist = self.disturbance
        p = np.asarray(p_tool, dtype=np.float64)
        d = self.signed_distance(p)
        if not d > 0.0:
            return np.zeros(3)
        s = self.arc_length(p) if (dist.stiffness_variation > 0) else 0.0
        k = float(k_e) * (float(dist.stiffness_factor(s)) if dist.stiffness_variation > 0 else 1.0)
        n = np.asarray(self.base.normal(p), dtype=np.float64)
        mag = k * d + float(b_e) * float(np.asarray(v_tool, dtype=np.float64) @ n)
        mag += float(dist.spindle(self.t))
        if clamp and mag < 0.0:
            mag = 0.0
        return mag * n
