"""Compiled per-step work of a plant around its engine (the Plant hot path).

:class:`backends.base.Plant` keeps everything engine-neutral in ONE flat float64
buffer described by :data:`PLANT` (a :class:`core.layout.Layout`), and calls two
compiled functions per step around the engine's own step:

* :func:`pre_engine` (before the engine): torque check, ``tau + tau_d``,
  friction (2) or the plant-side Stribeck friction, contact torque ``- J_v^T f_e``, external wrench ``+ J^T w``, and,
  when a log is attached, the log row of this step (t, q, qd, tau, measured and
  true force);
* :func:`post_engine` (after it): time, divergence check, tool kinematics (the
  compiled serial chain of :mod:`core._rbd`), plane contact (38) and the F/T
  sensor model (noise from a block drawn up front from the sensor's seeded
  numpy Generator, resolution, force-range saturation, delay line).

The readable numpy path in ``backends/base.py`` is the reference twin; the two are
tested to agree (``tests/test_plant_step.py``): bitwise for the sensor model and
the kinematics, to round-off where numpy's BLAS dot products (FMA, blocked order)
and SIMD ``tanh`` differ from the loops below.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from core._rbd import _jacobian, _kinematics
from core.layout import Layout, field, field2, field3
from core.plant_models import StribeckFriction

__all__ = ["PLANT", "LOG", "load_friction", "pre_engine", "post_engine", "sense", "contact_update", "tool_kinematics",
           "STATUS_TEXT", "NEED_CONTACT"]

PLANT = Layout("plant_step", [
    ("dt", 1), ("t", 1), ("qd_max", 1), ("has_friction", 1), ("analytic", 1), ("has_wext", 1), ("sensing", 1),
    ("plane", 1), ("contact_on", 1), ("fric_co", "n"), ("fric_v", "n"), ("fric_eps", 1),
    ("surf_point", 3), ("surf_normal", 3), ("k_e", 1), ("b_e", 1),
    ("noise_std", 1), ("resolution", 1), ("f_range", 1), ("delay", 1), ("sens_k", 1), ("noise_pos", 1),
    ("log_on", 1), ("log_every", 1), ("log_k", 1), ("log_row", 1), ("log_rows", 1),
    ("tau_d", "n"), ("w_ext", 6), ("f_contact", 3), ("wrench", 6), ("true_w", 6), ("w_work", 6),
    ("tau_total", "n"), ("fric", "n"), ("tmp", "n"), ("p_tool", 3), ("v_tool", 3), ("J", (6, "n")),
    ("Rp", ("n", 3, 3)), ("pp", ("n", 3)), ("ax", ("n", 3)), ("Rt", (3, 3)), ("pt", 3),
    ("R", ("n", 3, 3)), ("p", ("n", 3)), ("z", ("n", 3)), ("R_tool", (3, 3)),
    ("delay_buf", ("nb", 6)), ("noise", "nz"),
    # core.plant_models.StribeckFriction (fric_stribeck = 1): fric_co holds f_c, fric_ds = f_s - f_c
    ("fric_stribeck", 1), ("fric_ds", "n"), ("fric_vs", "n"), ("fric_delta", 1), ("fric_drift_c", 1),
    ("fric_drift_v", 1), ("fric_until", 1),
])

(DT, T, QD_MAX, HAS_FRIC, ANALYTIC, HAS_WEXT, SENSING, PLANE, CONTACT_ON, FRIC_CO, FRIC_V, FRIC_EPS, SURF_P, SURF_N,
 K_E, B_E, NOISE_STD, RES, F_RANGE, DELAY, SENS_K, NOISE_POS, LOG_ON, LOG_EVERY, LOG_K, LOG_ROW, LOG_ROWS, TAU_D, W_EXT,
 F_CONTACT, WRENCH, TRUE_W, W_WORK, TAU_TOTAL, FRIC, TMP, P_TOOL, V_TOOL, JAC, RP, PP, AX, RT, PT, RR, PJ, ZZ, R_TOOL,
 DELAY_BUF, NOISE, FRIC_STRIBECK, FRIC_DS, FRIC_VS, FRIC_DELTA, FRIC_DRIFT_C, FRIC_DRIFT_V,
 FRIC_UNTIL) = PLANT.indices(*PLANT.names)

#: the base columns of one row of :func:`core.runner.run_closed_loop`'s log (the controller's signals follow)
LOG = Layout("log_row", [("t", 1), ("q", "n"), ("qd", "n"), ("tau", "n"), ("f_meas", 3), ("f_true", 3)])
L_T, L_Q, L_QD, L_TAU, L_FMEAS, L_FTRUE = LOG.indices(*LOG.names)

NEED_CONTACT = 10  # post_engine: kinematics done, the caller computes f_contact then calls sense()
STATUS_TEXT = {1: "non-finite torque command", 2: "non-finite joint state", 3: "joint speed above qd_max"}


def load_friction(v, friction) -> None:
    """Write a ``core.plant_models.FrictionParams`` (2) or ``StribeckFriction`` into the bound views ``v``."""
    if isinstance(friction, StribeckFriction):
        v.fric_co[:], v.fric_v[:], v.fric_eps[0] = friction.f_c, friction.f_v, friction.eps
        v.fric_stribeck[0], v.fric_ds[:], v.fric_vs[:] = 1.0, friction.f_s - friction.f_c, friction.v_s
        v.fric_delta[0], v.fric_until[0] = friction.delta, friction.drift_until
        v.fric_drift_c[0], v.fric_drift_v[0] = friction.drift_c, friction.drift_v
    else:
        v.fric_stribeck[0] = 0.0
        v.fric_co[:], v.fric_v[:], v.fric_eps[0] = friction.f_c + friction.f_o, friction.f_v, friction.eps


@njit(cache=True, inline="always")
def _s(buf, off, i):
    return buf[off[i]]


@njit(cache=True)
def tool_kinematics(buf, off, q):
    n = q.shape[0]
    p, z, p_tool = field2(buf, off, PJ, n, 3), field2(buf, off, ZZ, n, 3), field(buf, off, P_TOOL)
    _kinematics(q, field3(buf, off, RP, n, 3, 3), field2(buf, off, PP, n, 3), field2(buf, off, AX, n, 3),
                field2(buf, off, RT, 3, 3), field(buf, off, PT), field3(buf, off, RR, n, 3, 3),
                p, z, p_tool, field2(buf, off, R_TOOL, 3, 3))
    _jacobian(p, z, p_tool, field2(buf, off, JAC, 6, n))


@njit(cache=True)
def _stribeck(buf, off, qd, eps, co, fv, fr):
    """core.plant_models.StribeckFriction at the step's start time into ``fr`` (twin: ``stribeck_torque``)."""
    n = qd.shape[0]
    ds = field(buf, off, FRIC_DS)
    vs = field(buf, off, FRIC_VS)
    delta = buf[off[FRIC_DELTA]]
    tc = min(buf[off[T]], buf[off[FRIC_UNTIL]])
    kc = 1.0 + buf[off[FRIC_DRIFT_C]] * tc
    kv = 1.0 + buf[off[FRIC_DRIFT_V]] * tc
    for i in range(n):
        level = co[i] + ds[i] * math.exp(-(abs(qd[i] / vs[i]) ** delta))
        fr[i] = math.tanh(qd[i] / eps) * (level * kc) + (fv[i] * kv) * qd[i]


@njit(cache=True)
def pre_engine(buf, off, tau, q, qd, log, loff):
    """Total joint torque into ``tau_total`` (and the log row, columns :data:`LOG` bound to ``loff``);
    returns 0 or 1 (non-finite torque)."""
    n = tau.shape[0]
    for i in range(n):
        if not math.isfinite(tau[i]):
            return 1
    wr = field(buf, off, WRENCH)
    fc = field(buf, off, F_CONTACT)
    if buf[off[LOG_ON]] != 0.0:
        k = int(buf[off[LOG_K]])
        if k % int(buf[off[LOG_EVERY]]) == 0:
            r = int(buf[off[LOG_ROW]])
            if r < int(buf[off[LOG_ROWS]]):
                row = log[r]
                row[loff[L_T]] = buf[off[T]]
                for i in range(n):
                    row[loff[L_Q] + i] = q[i]
                    row[loff[L_QD] + i] = qd[i]
                    row[loff[L_TAU] + i] = tau[i]
                for i in range(3):
                    row[loff[L_FMEAS] + i] = wr[i]
                    row[loff[L_FTRUE] + i] = fc[i]
                buf[off[LOG_ROW]] = r + 1
        buf[off[LOG_K]] = k + 1
    tot = field(buf, off, TAU_TOTAL)
    tau_d = field(buf, off, TAU_D)
    for i in range(n):
        tot[i] = tau[i] + tau_d[i]
    if buf[off[HAS_FRIC]] != 0.0:
        co = field(buf, off, FRIC_CO)
        fv = field(buf, off, FRIC_V)
        eps = buf[off[FRIC_EPS]]
        fr = field(buf, off, FRIC)
        if buf[off[FRIC_STRIBECK]] == 0.0:
            for i in range(n):
                fr[i] = math.tanh(qd[i] / eps) * co[i] + fv[i] * qd[i]
                tot[i] -= fr[i]
        else:
            _stribeck(buf, off, qd, eps, co, fv, fr)
            for i in range(n):
                tot[i] -= fr[i]
    analytic = buf[off[ANALYTIC]] != 0.0
    wext = buf[off[HAS_WEXT]] != 0.0
    if analytic or wext:
        if not analytic:  # otherwise J is current: computed after the last step
            tool_kinematics(buf, off, q)
        J = field2(buf, off, JAC, 6, n)
        if analytic:
            for j in range(n):
                acc = 0.0
                for r in range(3):
                    acc += fc[r] * J[r, j]
                tot[j] -= acc
        if wext:
            w = field(buf, off, W_EXT)
            for j in range(n):
                acc = 0.0
                for r in range(6):
                    acc += w[r] * J[r, j]
                tot[j] += acc
    return 0


@njit(cache=True)
def sense(buf, off):
    """Sensor sample of the true force ``f_contact`` into ``wrench`` (noise, resolution, delay)."""
    fc = field(buf, off, F_CONTACT)
    tw = field(buf, off, TRUE_W)
    w = field(buf, off, W_WORK)
    out = field(buf, off, WRENCH)
    for i in range(3):
        tw[i] = fc[i]
    ns = buf[off[NOISE_STD]]
    res = buf[off[RES]]
    for i in range(6):
        w[i] = tw[i]
    if ns > 0.0:
        pos = int(buf[off[NOISE_POS]])
        z = field(buf, off, NOISE)
        for i in range(6):
            w[i] += ns * z[pos + i]
        buf[off[NOISE_POS]] = pos + 6
    if res > 0.0:
        for i in range(6):
            w[i] = np.round(w[i] / res) * res
    fr = buf[off[F_RANGE]]
    for i in range(3):  # the force channels saturate at +-force_range (inf: never)
        if w[i] > fr:
            w[i] = fr
        elif w[i] < -fr:
            w[i] = -fr
    d = int(buf[off[DELAY]])
    k = int(buf[off[SENS_K]])
    if d == 0:
        for i in range(6):
            out[i] = w[i]
        buf[off[SENS_K]] = k + 1
        return
    nb = d + 1
    db = field2(buf, off, DELAY_BUF, nb, 6)
    for i in range(6):
        db[k % nb, i] = w[i]
    k += 1
    buf[off[SENS_K]] = k
    if k > d:
        j = (k - 1 - d) % nb
        for i in range(6):
            out[i] = db[j, i]
    else:
        for i in range(6):
            out[i] = 0.0


@njit(cache=True)
def contact_update(buf, off, q, qd):
    """Kinematics at q; plane contact (38) into f_contact when ``plane``; returns 0 or NEED_CONTACT."""
    n = q.shape[0]
    fc = field(buf, off, F_CONTACT)
    if buf[off[ANALYTIC]] == 0.0:
        return NEED_CONTACT
    tool_kinematics(buf, off, q)
    J = field2(buf, off, JAC, 6, n)
    v = field(buf, off, V_TOOL)
    for r in range(3):
        acc = 0.0
        for j in range(n):
            acc += J[r, j] * qd[j]
        v[r] = acc
    if buf[off[PLANE]] == 0.0:
        return NEED_CONTACT
    p = field(buf, off, P_TOOL)
    pt = field(buf, off, SURF_P)
    nr = field(buf, off, SURF_N)
    d = (p[0] - pt[0]) * nr[0] + (p[1] - pt[1]) * nr[1] + (p[2] - pt[2]) * nr[2]
    if not d > 0.0:
        fc[0] = 0.0
        fc[1] = 0.0
        fc[2] = 0.0
        return 0
    vn = v[0] * nr[0] + v[1] * nr[1] + v[2] * nr[2]
    mag = buf[off[K_E]] * d + buf[off[B_E]] * vn
    if mag < 0.0:
        mag = 0.0
    for r in range(3):
        fc[r] = mag * nr[r]
    return 0


@njit(cache=True)
def post_engine(buf, off, q, qd):
    """After the engine step: time, divergence check, contact (plane) and sensor.

    Returns 0, 2 (non-finite state), 3 (|qd| > qd_max) or NEED_CONTACT (the caller
    computes ``f_contact`` itself and then calls :func:`sense`).  The buffer's
    ``contact_on`` = 0 means no contact (f_contact = 0).
    """
    n = q.shape[0]
    buf[off[T]] += buf[off[DT]]
    code = 0
    qmax = buf[off[QD_MAX]]
    for i in range(n):
        if not (math.isfinite(q[i]) and math.isfinite(qd[i])):
            return 2
        if abs(qd[i]) > qmax:
            code = 3
    if code:
        return code
    if buf[off[SENSING]] == 0.0:
        return 0
    if buf[off[CONTACT_ON]] != 0.0:
        st = contact_update(buf, off, q, qd)
        if st:
            return st
    else:
        fc = field(buf, off, F_CONTACT)
        for r in range(3):
            fc[r] = 0.0
    sense(buf, off)
    return 0
