"""Force controllers of the normal direction: basic impedance, AIC, AVIC.

Protocol (docs/ARCHITECTURE.md ``ForceController``)::

    reset(x_m, xd_m) -> None
    step(f_meas, x_m, xd_m, f_d) -> x_c

Direction convention: the normal coordinate x grows INTO the workpiece, contact
when ``x_m > x_e``, forces are positive when pressing (38).  ``x_c`` is the
commanded normal coordinate ``x_c = x_d - e`` where ``e`` is the impedance offset
of (40) (``e = x_d - x_m`` when the position servo is ideal).

* ``BasicImpedanceController``: fixed reference ``x_d`` (given, or the non-adapted
  (47) with the *initial* estimates, ``x_e0 + f_d / k_e0``) and fixed (m, b, k).
  Steady-state error (45).
* ``AICController``: adaptive estimator (57) + adaptive reference (47), fixed (m, b, k).
* ``AVICController``: AIC with ``K_d``, ``B_d`` from the recurrent network (62)
  every step (``M_d`` from :class:`RNNParams`), learning online in contact.

Per step, in this order: estimator update (55)-(57) from the measured force (only
in contact), reference (47), force error ``dF = f_meas - f_d``, [network forward,
damping floor, learning], semi-implicit impedance step (40), ``x_c = x_d - e``.
On the first step after ``reset`` the filter is initialised bumplessly,
``e = x_d - x_m``, ``ed = -xd_m``, so that ``x_c`` starts at the current position.

The whole step is ONE numba kernel call (:func:`force_step`) on a preallocated
float64 buffer; :class:`ReferenceForceController` is the readable version built from
``estimator.py``, ``impedance.py`` and the torch network, and is tested equal to it.
Internal signals after each step: :attr:`signals` (x_d, e, ed, K_d, B_d, M_d,
k_e_hat, x_e_hat, b_e_hat, e_f, df, in_contact).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from core._validate import as_float, check_positive
from core.errors import InvalidParameter, SimulationDiverged
from core.force.estimator import EstimatorState, adaptive_reference, estimator_update
from core.force.impedance import ImpedanceState, semi_implicit_step
from core.force.params import EstimatorParams, ImpedanceParams, RNNParams
from core.force.rnn import (
    R_MD,
    R_N1,
    R_N2,
    R_NIN,
    R_SIZE,
    ImpedanceRNN,
    RNNState,
    rnn_config,
    rnn_online_step,
    rnn_reference_step,
    work_size,
)

__all__ = [
    "BasicImpedanceController",
    "AICController",
    "AVICController",
    "ReferenceForceController",
    "make_force_controller",
    "force_step",
    "KINDS",
    "SIGNALS",
]

KINDS = ("basic", "aic", "avic")
SIGNALS = ("x_d", "e", "ed", "K_d", "B_d", "M_d", "k_e_hat", "x_e_hat", "b_e_hat", "e_f", "df", "in_contact")

# buffer layout: parameters [0, 32), state [32, 64), rnn cfg [64, 64 + R_SIZE), theta, vel, z, work
C_DT, C_ADAPT, C_RNN, C_LEARN, C_M, C_B, C_K, C_GB, C_GK, C_GT, C_KMINE, C_THR, C_XDFIX_ON, C_XDFIX = range(14)
S0 = 32
(S_E, S_ED, S_BH, S_KH, S_TH, S_XD, S_KD, S_BD, S_DF, S_DFPREV, S_EF, S_XC, S_STATUS, S_CONTACT,
 S_KRAW, S_BRAW, S_FIRST, S_XM0, S_XDM0, S_MD) = range(S0, S0 + 20)
CFG0 = 64
TH0 = CFG0 + R_SIZE


@njit(cache=True)
def force_step(buf, f_meas, x_m, xd_m, f_d):
    """One complete force-loop step (estimator + reference + [RNN] + impedance); returns x_c (NaN on failure)."""
    if not (math.isfinite(f_meas) and math.isfinite(x_m) and math.isfinite(xd_m) and math.isfinite(f_d)):
        buf[S_STATUS] = 1.0
        return math.nan
    dt = buf[C_DT]
    bh = buf[S_BH]
    kh = buf[S_KH]
    th = buf[S_TH]
    contact = f_meas > buf[C_THR]
    e_f = 0.0
    if buf[C_ADAPT] != 0.0 and contact:  # (48)-(49), (55)-(57)
        e_f = bh * xd_m + kh * x_m - th - f_meas
        bh = bh - dt * buf[C_GB] * xd_m * e_f
        kh = kh - dt * buf[C_GK] * x_m * e_f
        if kh < buf[C_KMINE]:
            kh = buf[C_KMINE]
        th = th + dt * buf[C_GT] * e_f
    if buf[C_XDFIX_ON] != 0.0:
        x_d = buf[C_XDFIX]
    else:
        x_d = (th + f_d) / kh  # (47)
    df = f_meas - f_d
    e = buf[S_E]
    ed = buf[S_ED]
    if buf[S_FIRST] != 0.0:
        xm0 = buf[S_XM0]
        xdm0 = buf[S_XDM0]
        if not math.isfinite(xm0):
            xm0 = x_m
            xdm0 = xd_m
        e = x_d - xm0
        ed = -xdm0
        buf[S_FIRST] = 0.0
    if buf[C_RNN] != 0.0:
        n_in = int(buf[CFG0 + R_NIN])
        n1 = int(buf[CFG0 + R_N1])
        n2 = int(buf[CFG0 + R_N2])
        nth = n1 * n_in + n1 + n2 * n1 + 4 * n2
        cfg = buf[CFG0:TH0]
        theta = buf[TH0:TH0 + nth]
        vel = buf[TH0 + nth:TH0 + 2 * nth]
        z = buf[TH0 + 2 * nth:TH0 + 2 * nth + n2]
        work = buf[TH0 + 2 * nth + n2:]
        learn = buf[C_LEARN] != 0.0 and contact
        st = rnn_online_step(cfg, theta, vel, z, work, df, buf[S_DFPREV], e, ed, kh, learn)
        if st != 0:
            buf[S_STATUS] = 2.0
            return math.nan
        kd = work[work.shape[0] - 4]
        bd = work[work.shape[0] - 3]
        buf[S_KRAW] = work[work.shape[0] - 2]
        buf[S_BRAW] = work[work.shape[0] - 1]
        md = buf[CFG0 + R_MD]
    else:
        kd = buf[C_K]
        bd = buf[C_B]
        md = buf[C_M]
    e1, ed1 = semi_implicit_step(e, ed, df, md, bd, kd, dt)  # (40)
    x_c = x_d - e1
    if not (math.isfinite(x_c) and math.isfinite(ed1) and math.isfinite(kh) and math.isfinite(th)
            and math.isfinite(bh)):
        buf[S_STATUS] = 3.0
        return math.nan
    buf[S_E] = e1
    buf[S_ED] = ed1
    buf[S_BH] = bh
    buf[S_KH] = kh
    buf[S_TH] = th
    buf[S_XD] = x_d
    buf[S_KD] = kd
    buf[S_BD] = bd
    buf[S_MD] = md
    buf[S_DF] = df
    buf[S_DFPREV] = df
    buf[S_EF] = e_f
    buf[S_XC] = x_c
    buf[S_CONTACT] = 1.0 if contact else 0.0
    buf[S_STATUS] = 0.0
    return x_c


_STATUS_TEXT = {1.0: "non-finite controller input", 2.0: "non-finite network input",
                3.0: "non-finite controller state"}


class _ForceControllerBase:
    kind = "base"

    def __init__(self, dt: float, impedance: ImpedanceParams | None, estimator: EstimatorParams | None,
                 rnn: RNNParams | None, x_d: float | None, learn: bool) -> None:
        self.dt = as_float("dt", dt)
        check_positive("dt", self.dt)
        self.impedance = ImpedanceParams() if impedance is None else impedance
        self.estimator = EstimatorParams() if estimator is None else estimator
        self.rnn = RNNParams() if (rnn is None and self.kind == "avic") else rnn
        for name, val, cls in (("impedance", self.impedance, ImpedanceParams),
                               ("estimator", self.estimator, EstimatorParams)):
            if not isinstance(val, cls):
                raise InvalidParameter(name, val, f"a {cls.__name__}")
        if self.rnn is not None and not isinstance(self.rnn, RNNParams):
            raise InvalidParameter("rnn", self.rnn, "an RNNParams")
        self.x_d_fixed = None if x_d is None else as_float("x_d", x_d)
        self.learn = bool(learn)


class _KernelForceController(_ForceControllerBase):
    """Shared kernel-backed implementation (flags select basic / AIC / AVIC)."""

    def __init__(self, dt, impedance=None, estimator=None, rnn=None, x_d=None, learn=True) -> None:
        super().__init__(dt, impedance, estimator, rnn, x_d, learn)
        self.reset(math.nan, math.nan)

    def _build(self) -> np.ndarray:
        rp = self.rnn
        nth = rp.n_theta if rp is not None else 0
        n2 = rp.n2 if rp is not None else 0
        nwork = work_size(rp) if rp is not None else 0
        buf = np.zeros(TH0 + 2 * nth + n2 + nwork)
        ip, ep = self.impedance, self.estimator
        g = ep.gammas
        buf[C_DT] = self.dt
        buf[C_ADAPT] = 1.0 if self.kind in ("aic", "avic") else 0.0
        buf[C_RNN] = 1.0 if self.kind == "avic" else 0.0
        buf[C_LEARN] = 1.0 if self.learn else 0.0
        buf[C_M], buf[C_B], buf[C_K] = ip.m, ip.b, ip.k
        buf[C_GB], buf[C_GK], buf[C_GT] = g
        buf[C_KMINE], buf[C_THR] = ep.k_min, ep.contact_threshold
        if self.x_d_fixed is not None:
            buf[C_XDFIX_ON], buf[C_XDFIX] = 1.0, self.x_d_fixed
        buf[S_BH], buf[S_KH], buf[S_TH] = ep.b_e0, ep.k_e0, ep.theta0
        if rp is not None:
            st = RNNState.initial(rp)
            buf[CFG0:TH0] = rnn_config(rp)
            buf[TH0:TH0 + nth] = st.theta
            buf[TH0 + 2 * nth:TH0 + 2 * nth + n2] = st.z
            buf[S_KD], buf[S_BD], buf[S_MD] = rp.K_d0, rp.B_d0, rp.M_d
        else:
            buf[S_KD], buf[S_BD], buf[S_MD] = ip.k, ip.b, ip.m
        buf[S_FIRST] = 1.0
        return buf

    def reset(self, x_m: float, xd_m: float) -> None:
        """Re-initialise every state (estimates, filter, network weights) deterministically."""
        self._buf = self._build()
        self._buf[S_XM0] = float(x_m)
        self._buf[S_XDM0] = float(xd_m)

    def step(self, f_meas: float, x_m: float, xd_m: float, f_d: float) -> float:
        x_c = force_step(self._buf, f_meas, x_m, xd_m, f_d)
        if x_c != x_c:
            raise SimulationDiverged(f"{self.kind} force controller: "
                                     + _STATUS_TEXT.get(float(self._buf[S_STATUS]), "unknown"),
                                     detail=f"f_meas={f_meas!r}, x_m={x_m!r}, xd_m={xd_m!r}, f_d={f_d!r}")
        return x_c

    # --- logged signals
    @property
    def signals(self) -> dict[str, float]:
        b = self._buf
        return {"x_d": b[S_XD], "e": b[S_E], "ed": b[S_ED], "K_d": b[S_KD], "B_d": b[S_BD], "M_d": b[S_MD],
                "k_e_hat": b[S_KH], "x_e_hat": b[S_TH] / b[S_KH], "b_e_hat": b[S_BH], "e_f": b[S_EF],
                "df": b[S_DF], "in_contact": b[S_CONTACT]}

    @property
    def buffer(self) -> np.ndarray:
        """The kernel buffer (read it, do not write it)."""
        return self._buf

    @property
    def theta(self) -> np.ndarray:
        """Current network weights (AVIC) as a copy."""
        if self.rnn is None:
            return np.zeros(0)
        return self._buf[TH0:TH0 + self.rnn.n_theta].copy()

    x_d = property(lambda self: float(self._buf[S_XD]))
    e = property(lambda self: float(self._buf[S_E]))
    K_d = property(lambda self: float(self._buf[S_KD]))
    B_d = property(lambda self: float(self._buf[S_BD]))
    k_e_hat = property(lambda self: float(self._buf[S_KH]))
    x_e_hat = property(lambda self: float(self._buf[S_TH] / self._buf[S_KH]))
    b_e_hat = property(lambda self: float(self._buf[S_BH]))


class BasicImpedanceController(_KernelForceController):
    """Basic impedance control: fixed x_d (given or ``x_e0 + f_d/k_e0``), fixed (m, b, k) (39)-(41)."""

    kind = "basic"

    def __init__(self, dt: float, impedance: ImpedanceParams | None = None,
                 estimator: EstimatorParams | None = None, x_d: float | None = None) -> None:
        super().__init__(dt, impedance, estimator, None, x_d, False)


class AICController(_KernelForceController):
    """Adaptive impedance control: estimator (57) + adaptive reference (47), fixed (m, b, k)."""

    kind = "aic"

    def __init__(self, dt: float, impedance: ImpedanceParams | None = None,
                 estimator: EstimatorParams | None = None) -> None:
        super().__init__(dt, impedance, estimator, None, None, False)


class AVICController(_KernelForceController):
    """Adaptive variable impedance control: AIC with K_d, B_d from the RNN (62) each step."""

    kind = "avic"

    def __init__(self, dt: float, estimator: EstimatorParams | None = None, rnn: RNNParams | None = None,
                 learn: bool = True) -> None:
        super().__init__(dt, None, estimator, rnn if rnn is not None else RNNParams(), None, learn)


def make_force_controller(kind: str, dt: float, **kwargs):
    """``kind`` in {"basic", "aic", "avic"} -> controller instance (keywords passed on)."""
    table = {"basic": BasicImpedanceController, "aic": AICController, "avic": AVICController}
    if kind not in table:
        raise InvalidParameter("kind", kind, "one of " + ", ".join(repr(k) for k in KINDS))
    return table[kind](dt, **kwargs)


class ReferenceForceController(_ForceControllerBase):
    """Readable (numpy + torch) version of the kernel controllers; same protocol and signals.

    Composes :func:`core.force.estimator.estimator_update`, (47), the torch network with
    :func:`core.force.rnn.rnn_reference_step` and :func:`core.force.impedance.semi_implicit_step`.
    About 100x slower than the kernel; used by the tests as the oracle.
    """

    def __init__(self, kind: str, dt: float, impedance: ImpedanceParams | None = None,
                 estimator: EstimatorParams | None = None, rnn: RNNParams | None = None,
                 x_d: float | None = None, learn: bool = True) -> None:
        if kind not in KINDS:
            raise InvalidParameter("kind", kind, "one of " + ", ".join(repr(k) for k in KINDS))
        self.kind = kind
        super().__init__(dt, impedance, estimator, rnn, x_d, learn)
        self.reset(math.nan, math.nan)

    def reset(self, x_m: float, xd_m: float) -> None:
        self.est = EstimatorState.initial(self.estimator)
        self.imp = ImpedanceState()
        self._first = True
        self._x0 = (float(x_m), float(xd_m))
        self.df_prev = 0.0
        if self.kind == "avic":
            st = RNNState.initial(self.rnn)
            self.net = ImpedanceRNN(self.rnn, st.theta)
            self.vel, self.z = st.vel, st.z
            self.K_d, self.B_d, self.M_d = self.rnn.K_d0, self.rnn.B_d0, self.rnn.M_d
        else:
            self.K_d, self.B_d, self.M_d = self.impedance.k, self.impedance.b, self.impedance.m
        self.x_d, self.df = math.nan, 0.0

    def step(self, f_meas: float, x_m: float, xd_m: float, f_d: float) -> float:
        if not all(math.isfinite(v) for v in (f_meas, x_m, xd_m, f_d)):
            raise SimulationDiverged(f"{self.kind} reference controller: non-finite input")
        if self.kind != "basic":
            estimator_update(self.est, self.estimator, self.dt, f_meas, x_m, xd_m)
        contact = f_meas > self.estimator.contact_threshold
        self.x_d = self.x_d_fixed if self.x_d_fixed is not None else adaptive_reference(self.est, f_d)
        df = f_meas - f_d
        if self._first:
            xm0, xdm0 = self._x0 if math.isfinite(self._x0[0]) else (x_m, xd_m)
            self.imp = ImpedanceState(self.x_d - xm0, -xdm0)
            self._first = False
        if self.kind == "avic":
            self.K_d, self.B_d = rnn_reference_step(self.net, self.vel, self.z, df, self.df_prev, self.imp.e,
                                                    self.imp.ed, self.est.k_hat, self.learn and contact)
        self.imp.e, self.imp.ed = semi_implicit_step(self.imp.e, self.imp.ed, df, self.M_d, self.B_d, self.K_d,
                                                     self.dt)
        self.df = df
        self.df_prev = df
        self.in_contact = contact
        return self.x_d - self.imp.e

    @property
    def signals(self) -> dict[str, float]:
        return {"x_d": self.x_d, "e": self.imp.e, "ed": self.imp.ed, "K_d": self.K_d, "B_d": self.B_d,
                "M_d": self.M_d, "k_e_hat": self.est.k_hat, "x_e_hat": self.est.x_e_hat,
                "b_e_hat": self.est.b_hat, "e_f": self.est.e_f, "df": self.df,
                "in_contact": float(getattr(self, "in_contact", 0.0))}
