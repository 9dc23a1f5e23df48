"""The 6-DOF closed loop as ONE compiled call (issue 25 item 1).

:func:`core.runner.run_closed_loop` runs, per control step, the controller, its
signals and ``Plant.step`` (two compiled calls around the engine and Python
bookkeeping).  When the plant is a :class:`backends.base.Plant` on its compiled
path and the controller a fused :class:`core.hybrid.HybridController` (built-in
force and joint laws, ``mode="admittance"``), :func:`closed_loop` runs the
whole run instead, in one numba call:

* the disturbance schedule (per-step ``tau_d`` / ``w_ext`` arrays, written where they change),
* the hybrid step (the force law's fused copy, :func:`core._hybrid_kernel.fused_step`) and its log signals,
* the plant step of :mod:`core.plant_step` (torque check, friction, contact torque,
  external wrench, log row; time, divergence check, plane contact (38), sensor),
* the engine's own step through ONE callback per step (a ``ctypes`` function pointer into
  the plant's ``_engine_advance``: for the reference plant Pinocchio's C++ ABA, so the
  traces are bitwise those of the Python loop, which stays the readable twin).

A non-plane surface (``NEED_CONTACT``) and an ``on_step`` hook go through the same callback
(codes :data:`CB_CONTACT`, :data:`CB_EVENT`), so every run of the Python loop has a
compiled equivalent; ``tests/test_compiled_loop.py`` checks the two agree bitwise.
"""
from __future__ import annotations

import ctypes

import numpy as np
from numba import njit

from core._hybrid_kernel import H_FD, H_FN, H_XC, H_XM, I_QD, ROW_HS, fused_step
from core.compile_time import await_claim
from core.force.law import H_BD, H_KD, H_KH, H_TH, H_XD
from core.force.registry import LawEntry, specialise
from core.layout import field
from core.plant_step import HAS_WEXT, NEED_CONTACT, TAU_D, W_EXT, post_engine, pre_engine, sense
from core.position._kernels import W_TAU, W_XI

__all__ = ["closed_loop_for", "make_callback", "CALLBACK", "CB_ENGINE", "CB_CONTACT", "CB_EVENT",
           "ERR_CONTROLLER", "ERR_TORQUE", "ERR_STATE", "ERR_CALLBACK"]

#: callback codes: advance the engine one step / contact force of a non-plane surface / on_step(k, t)
CB_ENGINE, CB_CONTACT, CB_EVENT = range(3)
#: the kernel's return codes (the step index is returned beside): 0 ok, then
ERR_CONTROLLER, ERR_TORQUE, ERR_STATE, ERR_CALLBACK = 1, 2, 3, 4
#: callback(code, k, t) -> 0 or 1 (an exception, kept by the Python side)
CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int64, ctypes.c_int64, ctypes.c_int64, ctypes.c_double)


def make_callback(plant, on_step, q: np.ndarray, qd: np.ndarray):
    """(ctypes callback, holder): the Python work of one step for :func:`closed_loop`.

    ``holder["exc"]`` keeps an exception raised inside (ctypes cannot propagate it);
    ``holder["sub"]`` the detail code of a compiled-side failure. ``q``/``qd`` are the
    arrays the kernel reads: refreshed from the engine when it hands out new ones.
    """
    holder: dict = {}
    advance = plant._engine_advance
    engine_q_qd = plant._engine_q_qd
    contact = plant._contact_python

    def cb(code, k, t):
        try:
            if code == CB_ENGINE:
                advance()
                qe, qde = engine_q_qd()
                if qe is not q:
                    q[:] = qe
                if qde is not qd:
                    qd[:] = qde
            elif code == CB_CONTACT:
                contact()
            else:
                on_step(int(k), float(t), plant)
            return 0
        except BaseException as e:  # noqa: BLE001 - re-raised by the caller after the kernel returns
            holder["exc"] = e
            return 1

    return CALLBACK(cb), holder


@njit(cache=True)
def _signals(row, s0, se, sx, HS, oh, FB, W, q, n):
    """HybridController.signals into ``row[s0:]`` (its twin; ``se``/``sx``: offsets of e and xi)."""
    row[s0] = HS[H_FN]
    row[s0 + 1] = HS[H_FD]
    row[s0 + 2] = HS[H_XM]
    row[s0 + 3] = HS[H_XC]
    row[s0 + 4] = FB[H_XD]
    row[s0 + 5] = FB[H_KD]
    row[s0 + 6] = FB[H_BD]
    row[s0 + 7] = FB[H_KH]
    row[s0 + 8] = FB[H_TH] / FB[H_KH]
    q_d = field(HS, oh, I_QD)
    for i in range(n):
        row[s0 + se + i] = q[i] - q_d[i]
        row[s0 + sx + i] = W[n + W_XI, i]


#: in each force law's copy of :func:`_closed_loop_template`, that law's fused hybrid step
_HYBRID_STEP = None


def closed_loop_for(law: LawEntry):
    """The whole-run kernel of the registered force law ``law`` (its own copy, cached; calls its fused step)."""
    kernel = specialise(_closed_loop_template, law, step=fused_step(law), name="_HYBRID_STEP", nogil=True)
    await_claim(kernel)  # a cold start's helper compiling it now (paper_repro.precompile): wait for its cache entry
    return kernel


def _closed_loop_template(steps, t, dt, log_every, q, qd, wrench, tau, fb, off, log, loff, s0, se, sx,
                tau_d, w_ext, change, events, cb, MD, B, TK, HS, OFF, FB, W, C, lastq, out):
    """``steps`` control steps of the runner's loop (twin: ``core.runner._loop_fast``).

    ``tau_d`` (steps, n) / ``w_ext`` (steps, 6) / ``change`` (steps,) is the disturbance
    schedule (``change`` all False: none); ``events`` calls ``cb(CB_EVENT, k, t)`` before each
    step.  Returns the error code (0 = ok); ``out`` = [step index, detail code].
    """
    n = q.shape[0]
    oh = OFF[ROW_HS]
    td = field(fb, off, TAU_D)
    we = field(fb, off, W_EXT)
    for k in range(steps):
        if k:
            t += dt
        out[0] = k
        if events:
            if cb(CB_EVENT, k, t):
                return ERR_CALLBACK
        if change[k]:
            any_w = False
            for i in range(n):
                td[i] = tau_d[k, i]
            for i in range(6):
                we[i] = w_ext[k, i]
                if w_ext[k, i] != 0.0:
                    any_w = True
            fb[off[HAS_WEXT]] = 1.0 if any_w else 0.0
        st = _HYBRID_STEP(t, q, qd, wrench, MD, B, TK, HS, OFF, FB, W, C)
        if st:
            out[1] = st
            return ERR_CONTROLLER
        for i in range(n):
            tau[i] = W[n + W_TAU, i]
            lastq[i] = q[i]
        if k % log_every == 0:
            _signals(log[k // log_every], s0, se, sx, HS, oh, FB, W, q, n)
        if pre_engine(fb, off, tau, q, qd, log, loff):
            return ERR_TORQUE
        if cb(CB_ENGINE, k, t):
            return ERR_CALLBACK
        st = post_engine(fb, off, q, qd)
        if st:
            if st != NEED_CONTACT:
                out[1] = st
                return ERR_STATE
            if cb(CB_CONTACT, k, t):
                return ERR_CALLBACK
            sense(fb, off)
    return 0
