"""Preston's law and the removal-depth map on a grid along the path (pure numpy, no simulator).

Preston (1927): the local removal rate is ``zdot = k_p * p * v_rel`` [m/s], with ``k_p``
the Preston coefficient [1/Pa], ``p`` the contact pressure [Pa] and ``v_rel`` the
tool-surface relative speed [m/s].

* ``p = F_n / A``: the normal force over the contact patch, taken uniform over the
  patch (its mean).  The patch is a rectangle ``length`` (along the path) x ``width``
  (across it), centred on the tool point:

  - ``contact='line'``: fixed ``patch_length`` x ``patch_width`` (a wheel of width
    ``patch_width`` whose contact band along the path is ``patch_length``);
  - ``contact='hertz'``: a cylinder (the wheel, radius ``wheel_radius``, axis across
    the path, width ``patch_width``) on a flat: Hertz half-width
    ``a = sqrt(4 F R / (pi L E*))`` (Johnson, *Contact Mechanics*, 1985, eq. 4.43) with
    ``R = wheel_radius``, ``L = patch_width`` and the effective modulus
    ``1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2`` given directly as ``E_eff``; the patch
    is ``2a`` x ``L``.  Hertz's elliptic pressure is replaced by its mean ``F/(2aL)``.

* ``v_rel = v_s + |v_feed|``: the wheel's peripheral speed ``v_s = 2 pi (rpm/60) R``
  plus the tool's feed speed along the surface (wheel axis across the path, up-cut:
  the two add).  At 10,000 rpm and R = 25 mm, ``v_s`` = 26 m/s against a feed of
  mm/s, so the feed changes ``v_rel`` by ~1e-4 relative; it matters through the
  dwell time (where the patch sits), not through ``v_rel``.

Consequence used in the tests: a patch moving at feed ``u`` leaves behind
``depth = k_p F v_rel / (width u)`` whatever the patch length (the pressure and the
time under the patch trade off exactly), so the Hertz option only changes where
the removal of a *dwelling* tool goes, never the removed volume
``dV/dt = k_p F v_rel``.

``k_p``: see :class:`PrestonParams`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import sparse

from core._validate import as_float, check_int, check_range
from core.errors import InvalidParameter, InvalidShape

__all__ = ["PrestonParams", "RemovalGrid", "peripheral_speed", "patch_size", "removal_rate", "relative_speed",
           "removal_map", "removed_volume", "K_P_DEFAULT", "K_P_BAND", "K_P_RANGE", "CONTACTS"]

#: default Preston coefficient [1/Pa]: a DEFAULT inside the literature band, not a measurement
K_P_DEFAULT = 3e-10
#: order-of-magnitude literature band for abrasive belts / wheels on steel [1/Pa] (see PrestonParams)
K_P_BAND = (1e-10, 1e-9)
#: allowed range of k_p [1/Pa] (validation only: CMP-like 1e-14 up to very aggressive 1e-7)
K_P_RANGE = (1e-14, 1e-7)
CONTACTS = ("line", "hertz")


def _num(obj, name, lo=None, hi=None, lo_open=True, hi_open=True):
    raw = getattr(obj, name)
    v = as_float(name, raw)
    check_range(name, v, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, original=raw)
    object.__setattr__(obj, name, v)
    return v


@dataclass(frozen=True)
class PrestonParams:
    """Parameters of Preston's law for the grinding head (validated, frozen).

    k_p : Preston coefficient [1/Pa], ``1e-14 <= k_p <= 1e-7``.  Default ``3e-10`` is a
        DEFAULT (the geometric middle of the band), not a measurement: the paper gives
        no removal data.  The band ``1e-10 .. 1e-9`` 1/Pa for abrasive belts / wheels on
        steel is an order-of-magnitude band: Preston's law is from F. W. Preston,
        "The theory and design of plate glass polishing machines", J. Soc. Glass Tech.
        11 (1927) 214; the coefficient values are of the kind fitted in belt-grinding
        material-removal-model papers (Preston / Hammann-type MRR models of robotic
        belt grinding, reviewed e.g. in Symmetry 12 (2020) 99, "Modelling of material
        removal in abrasive belt grinding process").  We could not check a precise
        value in a primary source: treat the band as an order of magnitude (removal
        rates k_p F v_rel of 10-100 mm^3/s at 25 N and 26 m/s), and calibrate k_p
        against measured depths before reading depths in micrometres.  Every
        statement the suite makes about *uniformity* (ratios to the nominal depth) is
        independent of k_p because the model is linear in it.
    spindle_rpm : wheel speed [rpm], ``0 < rpm <= 60000``.  Default 10,000: the paper's
        "variable speeds up to about 10,000 rpm" (the upper figure; the run speed is
        not given).
    wheel_radius : [m], ``0 < R <= 0.5``.  Default 0.025 (ours: the paper gives no size).
    contact : ``'line'`` or ``'hertz'`` (module docstring).
    patch_length : [m] contact band along the path for ``'line'``, ``0 < . <= 0.1``.
        Default 2 mm (ours).
    patch_width : [m] wheel width across the path (both options), ``0 < . <= 0.2``.
        Default 10 mm (ours).
    E_eff : effective Hertz modulus E* [Pa] for ``'hertz'``, ``1e5 <= E* <= 1e12``.
        Default 1e8 (ours: a resin/rubber-backed abrasive wheel on steel; a rigid
        vitrified wheel on steel is ~1e11).
    """

    k_p: float = K_P_DEFAULT
    spindle_rpm: float = 10_000.0
    wheel_radius: float = 0.025
    contact: str = "line"
    patch_length: float = 2e-3
    patch_width: float = 10e-3
    E_eff: float = 1e8

    def __post_init__(self) -> None:
        _num(self, "k_p", *K_P_RANGE, lo_open=False, hi_open=False)
        _num(self, "spindle_rpm", 0.0, 60_000.0, hi_open=False)
        _num(self, "wheel_radius", 0.0, 0.5, hi_open=False)
        if not isinstance(self.contact, str) or self.contact not in CONTACTS:
            raise InvalidParameter("contact", self.contact, "one of 'line', 'hertz'")
        _num(self, "patch_length", 0.0, 0.1, hi_open=False)
        _num(self, "patch_width", 0.0, 0.2, hi_open=False)
        _num(self, "E_eff", 1e5, 1e12, lo_open=False, hi_open=False)

    @property
    def in_literature_band(self) -> bool:
        return K_P_BAND[0] <= self.k_p <= K_P_BAND[1]


def peripheral_speed(params: PrestonParams) -> float:
    """Wheel peripheral speed ``v_s = 2 pi (rpm / 60) R`` [m/s]."""
    return 2.0 * math.pi * params.spindle_rpm / 60.0 * params.wheel_radius


def _arr(name, x, allow_negative=True):
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):  # text, ragged lists, objects: named, not a numpy traceback
        raise InvalidParameter(name, x, "real numbers (an array or a scalar)") from None
    if not np.all(np.isfinite(a)):
        raise InvalidParameter(name, x, "finite values")
    if not allow_negative and np.any(a < 0):
        raise InvalidParameter(name, x, f"{name} >= 0")
    return a


def relative_speed(params: PrestonParams, feed) -> np.ndarray:
    """``v_rel = v_s + |feed|`` [m/s] (vectorised over ``feed``)."""
    return peripheral_speed(params) + np.abs(_arr("feed", feed))


def patch_size(params: PrestonParams, f_n) -> tuple[np.ndarray, np.ndarray]:
    """(length along the path, width across it) [m] of the contact patch at normal force ``f_n``.

    ``'line'``: the fixed rectangle.  ``'hertz'``: ``2a`` x ``L`` with
    ``a = sqrt(4 F R / (pi L E*))`` (0 for ``F <= 0``).
    """
    f = _arr("f_n", f_n)
    w = np.full(f.shape, params.patch_width)
    if params.contact == "line":
        return np.full(f.shape, params.patch_length), w
    a = np.sqrt(4.0 * np.maximum(f, 0.0) * params.wheel_radius / (math.pi * params.patch_width * params.E_eff))
    return 2.0 * a, w


def removal_rate(params: PrestonParams, f_n, v_rel) -> np.ndarray:
    """Preston ``zdot = k_p (F / A) v_rel`` [m/s]; 0 where ``F <= 0`` (no contact)."""
    f = _arr("f_n", f_n)
    v = _arr("v_rel", v_rel, allow_negative=False)
    ln, wd = patch_size(params, f)
    area = ln * wd
    pos = f > 0
    return np.where(pos, params.k_p * np.where(pos, f, 0.0) / np.where(pos, area, 1.0) * v, 0.0)


@dataclass(frozen=True)
class RemovalGrid:
    """Cell grid over the surface: arc length ``s`` in ``[s_min, s_max)`` (``ds`` cells) x
    lateral offset ``w`` in ``[-w_half, w_half)`` (``dw`` cells).  Lengths in m.

    The cell counts are ``ceil((s_max - s_min) / ds)`` and ``ceil(2 w_half / dw)`` (the
    last cell may extend past ``s_max``); at most 10^7 cells.
    """

    s_min: float
    s_max: float
    ds: float = 2e-4
    w_half: float = 10e-3
    dw: float = 1e-3

    def __post_init__(self) -> None:
        s0 = _num(self, "s_min")
        s1 = _num(self, "s_max")
        if not s1 > s0:
            raise InvalidParameter("s_max", s1, f"s_max > s_min = {s0}")
        _num(self, "ds", 0.0, s1 - s0, hi_open=False)
        _num(self, "w_half", 0.0, 1.0, hi_open=False)
        _num(self, "dw", 0.0, 2 * self.w_half, hi_open=False)
        n = self.n_s * self.n_w
        if n > 10_000_000:
            raise InvalidParameter("ds/dw", (self.ds, self.dw), "a grid of at most 1e7 cells", f"got {n}")

    @property
    def n_s(self) -> int:
        return int(math.ceil((self.s_max - self.s_min) / self.ds - 1e-9))

    @property
    def n_w(self) -> int:
        return int(math.ceil(2.0 * self.w_half / self.dw - 1e-9))

    @property
    def s_centres(self) -> np.ndarray:
        return self.s_min + (np.arange(self.n_s) + 0.5) * self.ds

    @property
    def w_centres(self) -> np.ndarray:
        return -self.w_half + (np.arange(self.n_w) + 0.5) * self.dw

    @property
    def cell_area(self) -> float:
        return self.ds * self.dw


def _overlaps(lo, hi, origin, h, n, k):
    """Overlap length of [lo, hi] with cells origin + [i h, (i+1) h), i = first + 0..k-1, clipped to the grid.

    Returns (index (N, k) int64, overlap (N, k)); cells outside [0, n) get overlap 0.
    """
    first = np.floor((lo - origin) / h).astype(np.int64)
    idx = first[:, None] + np.arange(k)[None, :]
    left = origin + idx * h
    ov = np.minimum(hi[:, None], left + h) - np.maximum(lo[:, None], left)
    ov = np.where((idx >= 0) & (idx < n), np.maximum(ov, 0.0), 0.0)
    return np.clip(idx, 0, n - 1), ov


def removal_map(grid: RemovalGrid, params: PrestonParams, s, w, f_n, v_rel, dt, in_contact=None, *,
                chunk: int = 4096) -> np.ndarray:
    """Removal depth [m] per grid cell, shape ``(n_s, n_w)``, accumulated over every control step.

    Step ``k`` removes the volume ``k_p F_k v_k dt_k`` (Preston rate times patch area
    times dt) uniformly over its patch (centred at ``(s_k, w_k)``); each cell receives
    the part of it that falls on the cell (exact rectangle overlap, separable in s and
    w), divided by the cell area.  So the map's volume equals ``sum k_p F v dt`` to
    rounding for every patch inside the grid; the part of a patch outside the grid is
    lost (not wrapped).  ``in_contact`` (bool) defaults to ``F > 0``; out-of-contact
    steps and ``F <= 0`` remove nothing.  ``dt`` is a scalar or per step.  Vectorised
    (a sparse product ``S^T diag(dens) W`` of the separable overlaps, over chunks of ``chunk`` steps).
    """
    if not isinstance(grid, RemovalGrid):
        raise InvalidParameter("grid", grid, "a core.process.RemovalGrid")
    if not isinstance(params, PrestonParams):
        raise InvalidParameter("params", params, "a core.process.PrestonParams")
    chunk = check_int("chunk", chunk, 1)
    s = _arr("s", s).ravel()
    n = s.size
    cols = {"w": w, "f_n": f_n, "v_rel": v_rel, "dt": dt}
    a = {}
    for name, x in cols.items():
        v = _arr(name, x, allow_negative=name == "w" or name == "f_n")
        if v.ndim == 0:
            v = np.full(n, float(v))
        v = v.ravel()
        if v.size != n:
            raise InvalidShape(name, x, f"{n} entries (one per step, like s)", f"got {v.size}")
        a[name] = v
    if np.any(a["dt"] < 0):
        raise InvalidParameter("dt", dt, "dt >= 0")
    if in_contact is None:
        c = a["f_n"] > 0
    else:
        c = np.asarray(in_contact)
        if c.dtype != bool:
            raise InvalidParameter("in_contact", in_contact, "a bool array")
        c = c.ravel()
        if c.size != n:
            raise InvalidShape("in_contact", in_contact, f"{n} entries", f"got {c.size}")
        c = c & (a["f_n"] > 0)
    idx = np.flatnonzero(c)
    depth = np.zeros(grid.n_s * grid.n_w)
    if idx.size == 0:
        return depth.reshape(grid.n_s, grid.n_w)
    ln, wd = patch_size(params, a["f_n"][idx])
    vol = params.k_p * a["f_n"][idx] * a["v_rel"][idx] * a["dt"][idx]  # removed volume per step [m^3]
    ks = int(math.ceil(float(np.max(ln)) / grid.ds)) + 1
    kw = int(math.ceil(float(np.max(wd)) / grid.dw)) + 1
    sc, wc = s[idx], a["w"][idx]
    depth = depth.reshape(grid.n_s, grid.n_w)
    for i0 in range(0, idx.size, chunk):
        sl = slice(i0, i0 + chunk)
        m = sc[sl].size
        si, so = _overlaps(sc[sl] - ln[sl] / 2, sc[sl] + ln[sl] / 2, grid.s_min, grid.ds, grid.n_s, ks)
        wi, wo = _overlaps(wc[sl] - wd[sl] / 2, wc[sl] + wd[sl] / 2, -grid.w_half, grid.dw, grid.n_w, kw)
        # volume density per unit patch area, times the overlap area, over the cell area:
        # depth[i, j] += sum_k dens_k so[k, i] wo[k, j] = (S^T diag(dens) W)[i, j], S and W sparse (m x n)
        dens = vol[sl] / (ln[sl] * wd[sl]) / grid.cell_area
        S = sparse.csr_matrix((so.ravel(), si.ravel(), np.arange(0, m * ks + 1, ks)), shape=(m, grid.n_s))
        W = sparse.csr_matrix(((wo * dens[:, None]).ravel(), wi.ravel(), np.arange(0, m * kw + 1, kw)),
                              shape=(m, grid.n_w))
        depth += (S.T @ W).toarray()
    return depth


def removed_volume(grid: RemovalGrid, depth) -> float:
    """Integral of the depth map over the surface [m^3]."""
    d = np.asarray(depth, dtype=np.float64)
    if d.shape != (grid.n_s, grid.n_w):
        raise InvalidShape("depth", depth, f"shape ({grid.n_s}, {grid.n_w})", f"got {d.shape}")
    return float(d.sum()) * grid.cell_area
