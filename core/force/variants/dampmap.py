"""AVIC reading "damping map" (space.toml avic_outputs = damping_map).

"The relationship between the force error and the stiffness and damping coefficients can be
expressed using a function": B_d is a designed function of the force error, rising with |dF|,

    B_d = B_0 (1 + rise (1 - exp(-|dF| / F_s))),

then clipped to [B_min, B_max] and raised to the damping floor of RNNParams (the same projection
as AVIC's, :func:`core.force.rnn_kernels.damping_floor`).  Declared a priori: ``B_0`` = the
initial (AIC) damping B_d0, so at dF = 0 the impedance is AIC's; ``rise = 1`` (the damping at
most doubles for large errors); ``F_s = 5 N``, the width of the first layer's Gaussian units
(the force-error scale of the network, docs/RECONSTRUCTION.md).  The map is monotone
non-decreasing in |dF| and bounded (tested).  K_d is the network's output, learnt by the
current (one-step) rule ``delta_K = sat(dF e)``; the network's B_d output is not used and does
not learn (``delta_B = 0``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from core.force.params import _float
from core.force.registry import register
from core.force.rnn_kernels import R_BMAX, R_BMIN, R_SIZE, damping_floor
from core.force.variants.loss_common import N_CFG, AVICLossLaw, avic_begin, avic_finish, avic_layout, net_learn

__all__ = ["DampingMapParams", "AVICDampingMap", "avic_dampmap_step", "DAMPMAP", "damping_map"]


@dataclass(frozen=True)
class DampingMapParams:
    """B_0: damping at dF = 0 [N s/m] (None = RNNParams.B_d0), 0 < B_0 <= 1e4; rise: relative rise at
    large |dF|, 0 <= rise <= 10; F_s: force-error scale [N], 0 < F_s <= 1e3."""

    B_0: float | None = None
    rise: float = 1.0
    F_s: float = 5.0

    def __post_init__(self) -> None:
        if self.B_0 is not None:
            _float(self, "B_0", lo=0.0, hi=1e4, hi_open=False)
        _float(self, "rise", lo=0.0, hi=10.0, lo_open=False, hi_open=False)
        _float(self, "F_s", lo=0.0, hi=1e3, hi_open=False)


DAMPMAP = avic_layout("avic_dampmap", (("map_b0", 1), ("map_rise", 1), ("map_fs", 1)))
D_B0, D_RISE, D_FS = DAMPMAP.offsets("map_b0", "map_rise", "map_fs")


@njit(cache=True)
def damping_map(df, b0, rise, fs):
    """The designed map B_d(|dF|) (before the clip and the floor)."""
    return b0 * (1.0 + rise * (1.0 - math.exp(-abs(df) / fs)))


@njit(cache=True)
def avic_dampmap_step(buf, f_meas, x_m, xd_m, f_d):
    """K_d from the network (one-step rule), B_d from the designed map of |dF| (module docstring)."""
    ok, contact, learn, bh, kh, th, e_f, x_d, df, e, ed, kd, _ = avic_begin(buf, f_meas, x_m, xd_m, f_d)
    if not ok:
        return math.nan
    if learn:
        net_learn(buf, df * e, 0.0)
    cfg = buf[N_CFG:N_CFG + R_SIZE]
    b = damping_map(df, buf[D_B0], buf[D_RISE], buf[D_FS])
    b = min(max(b, cfg[R_BMIN]), cfg[R_BMAX])
    bd = damping_floor(cfg, kd, b, kh)
    return avic_finish(buf, contact, bh, kh, th, e_f, x_d, df, e, ed, kd, bd)


@register(twin="core.force.variants.loss_twin:LossLawTwin",
          sweep={"avic_outputs": {"damping_map": DampingMapParams(B_0=None, rise=1.0, F_s=5.0)}})
class AVICDampingMap(AVICLossLaw):
    """AVIC with B_d from a designed map of |dF| and K_d learnt (``law``: :class:`DampingMapParams`)."""

    kind = "avic_dampmap"
    layout = DAMPMAP
    compiled_step = avic_dampmap_step
    params_type = DampingMapParams

    def _fill_law(self, v) -> None:
        p = self.law
        v.map_b0[0] = self.rnn.B_d0 if p.B_0 is None else p.B_0
        v.map_rise[0], v.map_fs[0] = p.rise, p.F_s

    def map_values(self, df) -> np.ndarray:
        """The map (clipped to [B_min, B_max], before the floor) at the force errors ``df``."""
        v = self.views()
        rp = self.rnn
        return np.array([min(max(damping_map(float(x), v.map_b0[0], v.map_rise[0], v.map_fs[0]), rp.B_min),
                             rp.B_max) for x in np.atleast_1d(np.asarray(df, dtype=np.float64))])
