"""AVIC reading "reference-model loss" (space.toml avic_loss = reference_model).

"By integrating model reference adaptive control and recurrent neural network methods to adjust
impedance parameters online" (Introduction): the network learns from ``E = 1/2 (f - f_m)^2``,
the error against a reference model f_m of the desired force, instead of ``1/2 (f - f_d)^2``.
The reference model is the well-damped second-order system

    f_m'' + 2 zeta_m omega_m f_m' + omega_m^2 f_m = omega_m^2 f_d,

declared a priori: ``zeta_m = 1`` (critically damped: the fastest response without overshoot,
which is what "well damped" asks of a force transient) and ``omega_m = 30 rad/s``, about half the
calibrated contact loop's natural frequency sqrt((K_d + k_e) / M_d) ~ sqrt(4100) ~ 64 rad/s
(a model the loop can follow; 2 % settling ~ 5.8 / omega_m ~ 0.19 s).  It is integrated with the
same semi-implicit Euler step as the impedance filter (:func:`core.force.impedance.semi_implicit_step`).
Out of contact the model is held at the measured force (``f_m = f_meas``, ``f_m' = 0``), so it
starts from the contact force at the first contact step and leads it to f_d from there.
The error signals use the one-step rule's sign-Jacobian sensitivity (e, ed):

    delta_K = sat((f - f_m) e),   delta_B = sat((f - f_m) ed).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from core.force.impedance import semi_implicit_step
from core.force.law import H_DT
from core.force.params import _float
from core.force.registry import register
from core.force.variants.loss_common import AVICLossLaw, avic_begin, avic_finish, avic_layout, net_learn

__all__ = ["RefModelParams", "AVICRefModel", "avic_refmodel_step", "REFMODEL"]


@dataclass(frozen=True)
class RefModelParams:
    """zeta_m: reference-model damping ratio, 0.5 <= zeta_m <= 5 ("well damped");
    omega_m: its natural frequency [rad/s], 0 < omega_m <= 1000."""

    zeta_m: float = 1.0
    omega_m: float = 30.0

    def __post_init__(self) -> None:
        _float(self, "zeta_m", lo=0.5, hi=5.0, lo_open=False, hi_open=False)
        _float(self, "omega_m", lo=0.0, hi=1000.0, hi_open=False)


REFMODEL = avic_layout("avic_refmodel", (("zeta_m", 1), ("omega_m", 1), ("f_m", 1), ("f_md", 1)))
M_ZETA, M_OMEGA, M_FM, M_FMD = REFMODEL.offsets("zeta_m", "omega_m", "f_m", "f_md")


@njit(cache=True)
def avic_refmodel_step(buf, f_meas, x_m, xd_m, f_d):
    """AVIC learning from the error against the reference model f_m (module docstring)."""
    ok, contact, learn, bh, kh, th, e_f, x_d, df, e, ed, kd, bd = avic_begin(buf, f_meas, x_m, xd_m, f_d)
    if not ok:
        return math.nan
    if contact:
        fm, fmd = buf[M_FM], buf[M_FMD]
    else:
        fm, fmd = f_meas, 0.0
    if learn:
        eps = f_meas - fm
        net_learn(buf, eps * e, eps * ed)
    if contact:
        w = buf[M_OMEGA]
        fm, fmd = semi_implicit_step(fm, fmd, w * w * f_d, 1.0, 2.0 * buf[M_ZETA] * w, w * w, buf[H_DT])
    buf[M_FM], buf[M_FMD] = fm, fmd
    return avic_finish(buf, contact, bh, kh, th, e_f, x_d, df, e, ed, kd, bd)


@register(twin="core.force.variants.loss_twin:LossLawTwin",
          sweep={"avic_loss": {"reference_model": RefModelParams(zeta_m=1.0, omega_m=30.0)}})
class AVICRefModel(AVICLossLaw):
    """AVIC with the reference-model loss 1/2 (f - f_m)^2 (``law``: :class:`RefModelParams`)."""

    kind = "avic_refmodel"
    layout = REFMODEL
    compiled_step = avic_refmodel_step
    params_type = RefModelParams

    def _fill_law(self, v) -> None:
        v.zeta_m[0], v.omega_m[0] = self.law.zeta_m, self.law.omega_m

    @property
    def f_m(self) -> float:
        """The reference model's force after the last step (the model of the next step's f)."""
        return float(self.views().f_m[0])
