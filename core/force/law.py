"""The ``ForceLaw`` interface of the normal-direction force loop, and its shared compiled pieces.

A force law is three things (docs/ARCHITECTURE.md, "Layouts and laws"):

* a **state layout**: one flat float64 buffer per law instance, declared with
  :class:`core.layout.Layout`.  Every law's layout starts with the common
  :data:`HEADER` (the signals everyone reads: ``x_c, x_d, e, ed, K_d, B_d, ...``),
  so the hybrid controller and the loggers read any law the same way; the law's
  parameters and private state follow;
* a **compiled step** ``step(buf, f_meas, x_m, xd_m, f_d) -> x_c`` (a numba
  function; NaN on failure with ``buf[H_STATUS]`` set), its own function per law;
* a **readable twin** (the same law in plain numpy/torch: ``*_twin.py``), tested equal.

The buffer is the law's *state*: the compiled step advances it in place, whoever
calls it (the law's own :meth:`KernelForceLaw.step`, or a hybrid kernel that
receives the buffer).  Read it through :attr:`KernelForceLaw.signals` or
:meth:`KernelForceLaw.views`; write it only through ``reset``.

Shared compiled helpers (estimator update (55)-(57), bumpless first-step
initialisation, the commit of a step) live here so that every law uses one copy.
"""
from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np
from numba import njit

from core.errors import InvalidParameter, SimulationDiverged
from core.layout import Layout

__all__ = ["ForceLaw", "KernelForceLaw", "HEADER", "ESTIMATOR", "force_layout", "SIGNALS"]

SIGNALS = ("x_d", "e", "ed", "K_d", "B_d", "M_d", "k_e_hat", "x_e_hat", "b_e_hat", "e_f", "df", "in_contact")

#: common header of every force law's state buffer (compile-time offsets ``H_*``)
HEADER = (("status", 1), ("first", 1), ("x_m0", 1), ("xd_m0", 1), ("dt", 1), ("x_c", 1), ("x_d", 1),
          ("e", 1), ("ed", 1), ("K_d", 1), ("B_d", 1), ("M_d", 1), ("df", 1), ("df_prev", 1), ("in_contact", 1),
          ("b_hat", 1), ("k_hat", 1), ("theta_hat", 1), ("e_f", 1))
#: estimator parameters (55)-(57) of the laws that adapt (and use x_d of (47))
ESTIMATOR = (("gamma_b", 1), ("gamma_k", 1), ("gamma_t", 1), ("k_min", 1), ("threshold", 1))
_H = Layout("force_header", HEADER + ESTIMATOR)
(H_STATUS, H_FIRST, H_XM0, H_XDM0, H_DT, H_XC, H_XD, H_E, H_ED, H_KD, H_BD, H_MD, H_DF, H_DFPREV,
 H_CONTACT, H_BH, H_KH, H_TH, H_EF) = _H.offsets(*(f for f, _ in HEADER))
(P_GB, P_GK, P_GT, P_KMIN, P_THR) = _H.offsets(*(f for f, _ in ESTIMATOR))

_STATUS_TEXT = {1.0: "non-finite controller input", 2.0: "non-finite network input",
                3.0: "non-finite controller state"}


def force_layout(name: str, fields=()) -> Layout:
    """The state layout of a force law: :data:`HEADER` + estimator parameters + the law's own ``fields``."""
    return Layout(name, HEADER + ESTIMATOR + tuple(fields))


@runtime_checkable
class ForceLaw(Protocol):
    """What :class:`core.hybrid.HybridController` and the 1-DOF runners need from a force law."""

    kind: str
    dt: float
    buffer: np.ndarray           # the state (layout ``layout``), advanced in place by ``compiled_step``
    compiled_step: object        # numba function (buf, f_meas, x_m, xd_m, f_d) -> x_c

    def reset(self, x_m: float, xd_m: float) -> None: ...

    def step(self, f_meas: float, x_m: float, xd_m: float, f_d: float) -> float: ...


# ----------------------------------------------------------------------------- shared compiled pieces
@njit(cache=True)
def inputs_finite(buf, f_meas, x_m, xd_m, f_d):
    """False (and status 1) if an input is not finite."""
    if not (math.isfinite(f_meas) and math.isfinite(x_m) and math.isfinite(xd_m) and math.isfinite(f_d)):
        buf[H_STATUS] = 1.0
        return False
    return True


@njit(cache=True)
def estimate(buf, contact, f_meas, x_m, xd_m, dt):
    """Estimator update (48)-(49), (55)-(57) in contact; returns (b_hat, k_hat, theta_hat, e_f), buffer untouched."""
    bh = buf[H_BH]
    kh = buf[H_KH]
    th = buf[H_TH]
    e_f = 0.0
    if contact:
        e_f = bh * xd_m + kh * x_m - th - f_meas
        bh = bh - dt * buf[P_GB] * xd_m * e_f
        kh = kh - dt * buf[P_GK] * x_m * e_f
        if kh < buf[P_KMIN]:
            kh = buf[P_KMIN]
        th = th + dt * buf[P_GT] * e_f
    return bh, kh, th, e_f


@njit(cache=True)
def filter_state(buf, x_d, x_m, xd_m):
    """Impedance offset (e, ed): from the buffer, or bumpless ``e = x_d - x_m0, ed = -xd_m0`` on the first step."""
    e = buf[H_E]
    ed = buf[H_ED]
    if buf[H_FIRST] != 0.0:
        xm0 = buf[H_XM0]
        xdm0 = buf[H_XDM0]
        if not math.isfinite(xm0):
            xm0 = x_m
            xdm0 = xd_m
        e = x_d - xm0
        ed = -xdm0
        buf[H_FIRST] = 0.0
    return e, ed


@njit(cache=True)
def adaptive_begin(buf, f_meas, x_m, xd_m, f_d):
    """The common start of an adaptive law's step: input check, estimator (55)-(57), the adaptive
    reference x_d (47), dF and the bumpless filter state.  Returns ``(ok, contact, bh, kh, th, e_f,
    x_d, df, e, ed)``; ``ok`` False (status set by :func:`inputs_finite`): the caller returns NaN."""
    if not inputs_finite(buf, f_meas, x_m, xd_m, f_d):
        return False, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    contact = f_meas > buf[P_THR]
    bh, kh, th, e_f = estimate(buf, contact, f_meas, x_m, xd_m, buf[H_DT])
    x_d = (th + f_d) / kh  # (47)
    df = f_meas - f_d
    e, ed = filter_state(buf, x_d, x_m, xd_m)
    return True, contact, bh, kh, th, e_f, x_d, df, e, ed


@njit(cache=True)
def commit(buf, x_d, e1, ed1, bh, kh, th, e_f, kd, bd, md, df, contact):
    """Write one step's results into the header; returns x_c (NaN and status 3 if the state is not finite)."""
    x_c = x_d - e1
    if not (math.isfinite(x_c) and math.isfinite(ed1) and math.isfinite(kh) and math.isfinite(th)
            and math.isfinite(bh)):
        buf[H_STATUS] = 3.0
        return math.nan
    buf[H_E] = e1
    buf[H_ED] = ed1
    buf[H_BH] = bh
    buf[H_KH] = kh
    buf[H_TH] = th
    buf[H_XD] = x_d
    buf[H_KD] = kd
    buf[H_BD] = bd
    buf[H_MD] = md
    buf[H_DF] = df
    buf[H_DFPREV] = df
    buf[H_EF] = e_f
    buf[H_XC] = x_c
    buf[H_CONTACT] = 1.0 if contact else 0.0
    buf[H_STATUS] = 0.0
    return x_c


# ----------------------------------------------------------------------------- Python side
class KernelForceLaw:
    """Base of the kernel-backed laws: owns the state buffer, calls ``compiled_step``, exposes signals.

    Subclasses set ``kind``, ``layout`` (a :class:`core.layout.Layout` from
    :func:`force_layout`), ``compiled_step`` and implement :meth:`_fill` (parameters
    and initial state into the named views) and :meth:`_dims` (symbol sizes).
    """

    kind = "base"
    layout: Layout
    compiled_step = None

    def _dims(self) -> dict:
        return {}

    def _fill(self, v) -> None:
        raise NotImplementedError

    def _build(self) -> np.ndarray:
        self._step = type(self).compiled_step  # the numba dispatcher (one attribute lookup per step)
        self.bound = self.layout.bind(**self._dims())
        buf = self.bound.alloc()
        v = self.bound.views(buf)
        v.dt[0] = self.dt
        v.first[0] = 1.0
        self._fill(v)
        return buf

    def reset(self, x_m: float, xd_m: float) -> None:
        """Re-initialise every state (estimates, filter, network weights) deterministically."""
        self._buf = self._build()
        self._buf[H_XM0] = float(x_m)
        self._buf[H_XDM0] = float(xd_m)

    def step(self, f_meas: float, x_m: float, xd_m: float, f_d: float) -> float:
        x_c = self._step(self._buf, f_meas, x_m, xd_m, f_d)
        if x_c != x_c:
            raise SimulationDiverged(f"{self.kind} force controller: "
                                     + _STATUS_TEXT.get(float(self._buf[H_STATUS]), "unknown"),
                                     detail=f"f_meas={f_meas!r}, x_m={x_m!r}, xd_m={xd_m!r}, f_d={f_d!r}")
        return x_c

    def views(self):
        """Named read views of the state buffer (a SimpleNamespace)."""
        return self.bound.views(self._buf)

    @property
    def buffer(self) -> np.ndarray:
        """The law's state buffer (layout :attr:`bound`); the compiled step advances it in place."""
        return self._buf

    @property
    def signals(self) -> dict[str, float]:
        b = self._buf
        return {"x_d": b[H_XD], "e": b[H_E], "ed": b[H_ED], "K_d": b[H_KD], "B_d": b[H_BD], "M_d": b[H_MD],
                "k_e_hat": b[H_KH], "x_e_hat": b[H_TH] / b[H_KH], "b_e_hat": b[H_BH], "e_f": b[H_EF],
                "df": b[H_DF], "in_contact": b[H_CONTACT]}

    x_d = property(lambda self: float(self._buf[H_XD]))
    e = property(lambda self: float(self._buf[H_E]))
    K_d = property(lambda self: float(self._buf[H_KD]))
    B_d = property(lambda self: float(self._buf[H_BD]))
    k_e_hat = property(lambda self: float(self._buf[H_KH]))
    x_e_hat = property(lambda self: float(self._buf[H_TH] / self._buf[H_KH]))
    b_e_hat = property(lambda self: float(self._buf[H_BH]))


def check_law(law) -> None:
    """Raise InvalidParameter unless ``law`` follows the ForceLaw protocol with a compiled step."""
    if not isinstance(law, ForceLaw) or not isinstance(getattr(law, "buffer", None), np.ndarray) \
            or not hasattr(getattr(type(law), "compiled_step", None), "py_func"):
        raise InvalidParameter("force_controller", law, "a ForceLaw (core.force.law) with a numba compiled_step")
