"""Contact model (38) and workpiece surface geometry (pure math, no simulator).

Convention (whole force loop): the normal coordinate x grows INTO the workpiece;
contact when ``x_m > x_e``; the contact force ``f_e`` is the force the tool exerts
on the workpiece, positive when pressing (eq. (38), docs/ARCHITECTURE.md).

Clamp decision: by default ``f_e = max(0, b_e xd_m + k_e (x_m - x_e))`` inside
contact, i.e. the damping term may reduce the force but never make it pull
(a workpiece cannot adhere to the grinding wheel; this is the Hunt-Crossley
"no sticking" fix of the Kelvin-Voigt model).  ``clamp=False`` gives the literal
(38), which can be negative while the tool withdraws fast.

Surfaces: ``normal(p)`` returns the unit vector pointing INTO the workpiece (the
direction of penetration, the direction of the force the tool exerts on it), and
``signed_distance(p)`` is positive for penetration depth, negative in free space.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from core._validate import as_float, as_vector, check_positive, frozen
from core.errors import InvalidParameter, InvalidShape

__all__ = [
    "contact_force",
    "contact_force_scalar",
    "Surface",
    "Plane",
    "InclinedPlane",
    "SplineSurface",
]


def contact_force(x_m: Any, xd_m: Any, k_e: Any, b_e: Any, x_e: Any, clamp: bool = True) -> np.ndarray | float:
    """Eq. (38): ``f_e = b_e xd_m + k_e (x_m - x_e)`` if ``x_m > x_e`` else 0 (vectorised).

    With ``clamp`` (default) the force is additionally limited to ``f_e >= 0``.
    Returns a float for scalar inputs, an array otherwise (numpy broadcasting).
    """
    x = np.asarray(x_m, dtype=np.float64)
    xd = np.asarray(xd_m, dtype=np.float64)
    ke = np.asarray(k_e, dtype=np.float64)
    be = np.asarray(b_e, dtype=np.float64)
    xe = np.asarray(x_e, dtype=np.float64)
    f = np.where(x > xe, be * xd + ke * (x - xe), 0.0)
    if clamp:
        f = np.maximum(f, 0.0)
    if f.ndim == 0:
        return float(f)
    return f


@njit(cache=True)
def contact_force_scalar(x_m: float, xd_m: float, k_e: float, b_e: float, x_e: float, clamp: bool) -> float:
    """Scalar numba twin of :func:`contact_force` (38)."""
    if x_m <= x_e:
        return 0.0
    f = b_e * xd_m + k_e * (x_m - x_e)
    if clamp and f < 0.0:
        return 0.0
    return f


def _unit(name: str, v: Any) -> np.ndarray:
    a = np.array(as_vector(name, v, 3))
    n = float(np.linalg.norm(a))
    if not n > 0.0:
        raise InvalidParameter(name, v, "a non-zero 3-vector")
    return frozen(a / n)


def _point(p: Any) -> np.ndarray:
    a = np.asarray(p, dtype=np.float64)
    if a.shape != (3,):
        raise InvalidShape("p", p, "a 3-vector", f"got shape {a.shape}")
    return a


class Surface:
    """Common interface: ``signed_distance``, ``normal``, ``contact_wrench``."""

    def signed_distance(self, p: Any) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def normal(self, p: Any) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def contact_wrench(self, p_tool: Any, v_tool: Any, k_e: float, b_e: float, clamp: bool = True) -> np.ndarray:
        """Force (3-vector, world frame) the tool exerts on the workpiece, eq. (38) along ``normal``.

        ``f = max(0, k_e d + b_e v.n) n`` for penetration ``d > 0``, else 0, where
        ``n = normal(p_tool)`` points into the workpiece and ``v.n`` is the
        penetration rate.  ``clamp=False`` drops the ``max(0, .)``.
        """
        p = _point(p_tool)
        v = np.asarray(v_tool, dtype=np.float64)
        if v.shape != (3,):
            raise InvalidShape("v_tool", v_tool, "a 3-vector", f"got shape {v.shape}")
        d = self.signed_distance(p)
        if not d > 0.0:
            return np.zeros(3)
        n = self.normal(p)
        mag = float(k_e) * d + float(b_e) * float(v @ n)
        if clamp and mag < 0.0:
            mag = 0.0
        return mag * n


class Plane(Surface):
    """Plane through ``point``; ``normal`` points INTO the workpiece (material side).

    ``signed_distance(p) = (p - point) . normal`` (positive = penetration depth).
    Example: a table top at z = 0 with material below is ``Plane([0,0,0], [0,0,-1])``.
    """

    def __init__(self, point: Any, normal: Any) -> None:
        self.point = as_vector("point", point, 3)
        self._n = _unit("normal", normal)

    def signed_distance(self, p: Any) -> float:
        return float((_point(p) - self.point) @ self._n)

    def normal(self, p: Any = None) -> np.ndarray:
        return self._n.copy()


def _rotation(axis: Any, angle: float) -> np.ndarray:
    if isinstance(axis, str):
        table = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
        if axis not in table:
            raise InvalidParameter("axis", axis, "'x', 'y', 'z' or a non-zero 3-vector")
        axis = table[axis]
    u = _unit("axis", axis)
    c, s = math.cos(angle), math.sin(angle)
    ux = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return c * np.eye(3) + s * ux + (1.0 - c) * np.outer(u, u)  # Rodrigues


class InclinedPlane(Plane):
    """Horizontal workpiece top (material below, inward normal -z) rotated by ``angle`` [rad] about ``axis``.

    ``axis`` is ``'x'``, ``'y'``, ``'z'`` or a 3-vector; the plane passes through ``point``.
    """

    def __init__(self, point: Any, angle: float, axis: Any = "y") -> None:
        self.angle = as_float("angle", angle)
        n = _rotation(axis, self.angle) @ np.array([0.0, 0.0, -1.0])
        super().__init__(point, n)


class SplineSurface(Surface):
    """Height field ``z = h(x, y)`` through the given surface points (material below, z < h).

    ``h`` is the interpolating bicubic spline (``scipy.interpolate.RectBivariateSpline``,
    kx = ky = 3, s = 0) through ``z_grid[i, j] = h(x[i], y[j])``; needs >= 4 strictly
    increasing points per axis.  Outside the grid the spline is extrapolated with the
    boundary polynomial piece (scipy's default).

    ``signed_distance`` is the first-order distance ``(h - z) / sqrt(1 + h_x^2 + h_y^2)``
    (exact for a plane, error O(curvature * depth^2) otherwise, i.e. ~1e-7 m for
    mm penetrations on cm radii); ``normal`` is ``(h_x, h_y, -1) / norm`` (into the
    material) evaluated at the tool's (x, y).
    """

    def __init__(self, x: Any, y: Any, z_grid: Any) -> None:
        xs = np.asarray(x, dtype=np.float64)
        ys = np.asarray(y, dtype=np.float64)
        zg = np.asarray(z_grid, dtype=np.float64)
        for name, a, orig in (("x", xs, x), ("y", ys, y)):
            if a.ndim != 1 or a.size < 4:
                raise InvalidShape(name, orig, "a 1-D array of >= 4 points")
            if not np.all(np.isfinite(a)):
                raise InvalidParameter(name, orig, "finite values")
            check_positive(name + " spacing", np.diff(a), original=orig)
        if zg.shape != (xs.size, ys.size):
            raise InvalidShape("z_grid", z_grid, f"shape ({xs.size}, {ys.size})", f"got shape {zg.shape}")
        if not np.all(np.isfinite(zg)):
            raise InvalidParameter("z_grid", z_grid, "finite values")
        from scipy.interpolate import RectBivariateSpline  # lazily: scipy.interpolate costs ~1 s of start-up

        self.x, self.y, self.z_grid = frozen(xs), frozen(ys), frozen(zg)
        self._spl = RectBivariateSpline(xs, ys, zg, kx=3, ky=3, s=0)

    def height(self, x: float, y: float) -> float:
        return float(self._spl.ev(x, y))

    def _grad(self, x: float, y: float) -> tuple[float, float]:
        return float(self._spl.ev(x, y, dx=1)), float(self._spl.ev(x, y, dy=1))

    def signed_distance(self, p: Any) -> float:
        q = _point(p)
        hx, hy = self._grad(q[0], q[1])
        return (self.height(q[0], q[1]) - float(q[2])) / math.sqrt(1.0 + hx * hx + hy * hy)

    def normal(self, p: Any) -> np.ndarray:
        q = _point(p)
        hx, hy = self._grad(q[0], q[1])
        n = np.array([hx, hy, -1.0])
        return n / np.linalg.norm(n)

    def distance_and_normal(self, p: Any) -> tuple[float, np.ndarray]:
        """(:meth:`signed_distance`, :meth:`normal`) at ``p`` from one evaluation of the gradient: bitwise the
        two calls (the same spline evaluations at the same point), with 3 spline evaluations instead of 5."""
        q = _point(p)
        hx, hy = self._grad(q[0], q[1])
        d = (self.height(q[0], q[1]) - float(q[2])) / math.sqrt(1.0 + hx * hx + hy * hy)
        n = np.array([hx, hy, -1.0])
        return d, n / np.linalg.norm(n)

    def contact_wrench(self, p_tool: Any, v_tool: Any, k_e: float, b_e: float, clamp: bool = True) -> np.ndarray:
        """:meth:`Surface.contact_wrench` (bitwise) through :meth:`distance_and_normal`."""
        p = _point(p_tool)
        v = np.asarray(v_tool, dtype=np.float64)
        if v.shape != (3,):
            raise InvalidShape("v_tool", v_tool, "a 3-vector", f"got shape {v.shape}")
        d, n = self.distance_and_normal(p)
        if not d > 0.0:
            return np.zeros(3)
        mag = float(k_e) * d + float(b_e) * float(v @ n)
        if clamp and mag < 0.0:
            mag = 0.0
        return mag * n
