"""The whole 1-DOF force loop of :func:`backends.reference.force1d.run_force_1d` in one compiled call.

Per step, exactly as the readable loop in ``force1d.py`` (its twin, tested bitwise equal
in ``tests/test_force1d_kernel.py``): environment (precomputed schedules, events
included), contact (38), sensor (noise drawn up front from the seeded generator,
resolution, delay), the force law's compiled step, the log row, servo, divergence check.

The force law enters through :func:`_law_step` (compile-time dispatch on a law code, one
branch per built-in law's compiled step) and :func:`law_of` (controller -> law code, kernel
buffer, signal indices from the common force-law header ``core.force.law.HEADER``).
Passing the law's dispatcher as an argument would defeat numba's on-disk cache (a
dispatcher argument is typed by identity, so every process recompiles), hence the static
dispatch; a user-defined law runs through the readable loop.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from core.force.avic_dampmap import avic_dampmap_step
from core.force.avic_lookahead import avic_lookahead_step
from core.force.avic_net import STEPS as NET_STEPS
from core.force.avic_refmodel import avic_refmodel_step
from core.force.avic_rtrl import avic_rtrl_step
from core.force.contact import contact_force_scalar
from core.force.controllers import aic_step, avic_step, basic_step
from core.force.law import H_BD, H_BH, H_CONTACT, H_E, H_EF, H_KD, H_KH, H_MD, H_TH, H_XD
from core.layout import Layout

__all__ = ["ROW", "SIG", "SERVO", "law_of", "run_loop", "ramp_array"]

#: the columns of one log row (force1d.COLUMNS, in order)
ROW = Layout("force1d_row", [(c, 1) for c in (
    "t", "f_e", "f_d", "x_m", "x_c", "x_d", "K_d", "B_d", "k_e_hat", "x_e_hat", "b_e_hat", "f_meas", "xd_m", "e",
    "e_f", "M_d", "k_e", "b_e", "x_e", "in_contact")])
(R_T, R_FE, R_FD, R_XM, R_XC, R_XD, R_KD, R_BD, R_KEH, R_XEH, R_BEH, R_FM, R_XDM, R_E, R_EF, R_MD, R_KE, R_BE, R_XE,
 R_IC) = (ROW.offset(c) for c in ROW.names)

#: the controller-state fields the log reads, by name (indices into the law's buffer from :func:`law_of`)
SIG = Layout("force1d_signals", [(c, 1) for c in ("x_d", "K_d", "B_d", "k_e_hat", "theta", "b_e_hat", "e", "e_f",
                                                  "M_d", "in_contact")])
G_XD, G_KD, G_BD, G_KH, G_TH, G_BH, G_E, G_EF, G_MD, G_IC = (SIG.offset(c) for c in SIG.names)

#: the servo model of one run: kind (0 ideal, 1 second order) and its exact ZOH discretisation (phi, gamma)
SERVO = Layout("force1d_servo", [("kind", 1), ("phi", (2, 2)), ("gam", (2, 2))])
SV_KIND, SV_PHI, SV_GAM = (SERVO.offset(c) for c in SERVO.names)
SV_SIZE = SERVO.bind().size

#: law codes of the built-in force laws (core.force.controllers), one compiled step each
LAW_CODES = {basic_step: 0, aic_step: 1, avic_step: 2,
             avic_lookahead_step: 3, avic_rtrl_step: 4, avic_refmodel_step: 5, avic_dampmap_step: 6}
#: the AVIC network variants of the one-axis-at-a-time readings (core/force/avic_net.py); other
#: combinations of (activation, net_input, outputs) run through the readable loop (bitwise the same)
_GA, _CA, _RI = (NET_STEPS[f"{a}/dF/absolute"] for a in ("gauss_amplitude", "cauchy", "rising"))
_EED, _KB = (NET_STEPS[f"gauss_centre/{i}/absolute"] for i in ("e_edot", "Kd_Bd"))
_INC, _DMP = (NET_STEPS[f"gauss_centre/dF/{o}"] for o in ("increments", "damping_only"))
LAW_CODES.update({_GA: 7, _CA: 8, _RI: 9, _EED: 10, _KB: 11, _INC: 12, _DMP: 13})


def _compiled_step(controller):
    for cls in type(controller).__mro__:
        if "compiled_step" in vars(cls):
            return vars(cls)["compiled_step"]
    return None


def law_of(controller):
    """(law code, kernel buffer, signal indices) of a built-in kernel-backed force law, else None
    (any other law runs through the readable loop)."""
    buf = getattr(controller, "buffer", None)
    step = _compiled_step(controller)
    if not (isinstance(buf, np.ndarray) and buf.dtype == np.float64 and buf.ndim == 1 and step in LAW_CODES):
        return None
    idx = np.array([H_XD, H_KD, H_BD, H_KH, H_TH, H_BH, H_E, H_EF, H_MD, H_CONTACT], dtype=np.int64)
    return LAW_CODES[step], buf, idx


@njit(cache=True, inline="always")
def _law_step(law, buf, f_meas, x_m, xd_m, f_d):
    if law == 0:
        return basic_step(buf, f_meas, x_m, xd_m, f_d)
    if law == 1:
        return aic_step(buf, f_meas, x_m, xd_m, f_d)
    if law == 3:
        return avic_lookahead_step(buf, f_meas, x_m, xd_m, f_d)
    if law == 4:
        return avic_rtrl_step(buf, f_meas, x_m, xd_m, f_d)
    if law == 5:
        return avic_refmodel_step(buf, f_meas, x_m, xd_m, f_d)
    if law == 6:
        return avic_dampmap_step(buf, f_meas, x_m, xd_m, f_d)
    if law == 7:
        return _GA(buf, f_meas, x_m, xd_m, f_d)
    if law == 8:
        return _CA(buf, f_meas, x_m, xd_m, f_d)
    if law == 9:
        return _RI(buf, f_meas, x_m, xd_m, f_d)
    if law == 10:
        return _EED(buf, f_meas, x_m, xd_m, f_d)
    if law == 11:
        return _KB(buf, f_meas, x_m, xd_m, f_d)
    if law == 12:
        return _INC(buf, f_meas, x_m, xd_m, f_d)
    if law == 13:
        return _DMP(buf, f_meas, x_m, xd_m, f_d)
    return avic_step(buf, f_meas, x_m, xd_m, f_d)


@njit(cache=True)
def _ramp(v0, ch, t):
    v = v0
    for i in range(ch.shape[0]):
        t0, dur, v1 = ch[i, 0], ch[i, 1], ch[i, 2]
        if t < t0:
            break
        if dur > 0.0 and t < t0 + dur:
            return v + (v1 - v) * (t - t0) / dur
        v = v1
    return v


@njit(cache=True)
def ramp_array(v0, ch, n, dt, out):
    """``out[k] = ramp(k dt)`` (force1d._ramp_value's arithmetic; ``ch`` rows (t0, duration, v1))."""
    for k in range(n):
        out[k] = _ramp(v0, ch, k * dt)


@njit(cache=True, nogil=True)
def run_loop(law, cbuf, sidx, out, env, fd, noise, res, delay, fs_hist, servo, x, v, clamp, dt):
    """The loop; returns (status, k, x, v): status 0 ok, 1 controller failure, 2 plant divergence at step k."""
    n = out.shape[0]
    ideal = servo[SV_KIND] == 0.0
    phi = servo[SV_PHI:SV_GAM].reshape((2, 2))
    gam = servo[SV_GAM:SV_SIZE].reshape((2, 2))
    p00, p01, p10, p11 = phi[0, 0], phi[0, 1], phi[1, 0], phi[1, 1]
    g00, g01, g10, g11 = gam[0, 0], gam[0, 1], gam[1, 0], gam[1, 1]
    for k in range(n):
        t = k * dt
        ke, be, xe = env[0, k], env[1, k], env[2, k]
        f = contact_force_scalar(x, v, ke, be, xe, clamp)
        fs = f + noise[k]
        if res > 0.0:
            fs = res * math.floor(fs / res + 0.5)
        if delay:
            fs_hist[k] = fs
            fm = fs_hist[k - delay] if k >= delay else 0.0
        else:
            fm = fs
        fdk = fd[k]
        xc = _law_step(law, cbuf, fm, x, v, fdk)
        if xc != xc:
            return 1, k, x, v
        row = out[k]
        row[R_T], row[R_FE], row[R_FD], row[R_XM], row[R_XC] = t, f, fdk, x, xc
        row[R_XD] = cbuf[sidx[G_XD]]
        row[R_KD] = cbuf[sidx[G_KD]]
        row[R_BD] = cbuf[sidx[G_BD]]
        row[R_KEH] = cbuf[sidx[G_KH]]
        row[R_XEH] = cbuf[sidx[G_TH]] / cbuf[sidx[G_KH]]
        row[R_BEH] = cbuf[sidx[G_BH]]
        row[R_FM], row[R_XDM] = fm, v
        row[R_E] = cbuf[sidx[G_E]]
        row[R_EF] = cbuf[sidx[G_EF]]
        row[R_MD] = cbuf[sidx[G_MD]]
        row[R_KE], row[R_BE], row[R_XE] = ke, be, xe
        row[R_IC] = cbuf[sidx[G_IC]]
        if ideal:
            v = (xc - x) / dt
            x = xc
        else:
            x, v = (p00 * x + p01 * v + g00 * xc + g01 * f, p10 * x + p11 * v + g10 * xc + g11 * f)
        if not (math.isfinite(x) and math.isfinite(v)) or abs(x) > 1e3:
            return 2, k, x, v
    return 0, n, x, v
