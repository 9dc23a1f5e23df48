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

Each law is a :class:`core.force.law.ForceLaw`: its own state layout and its own
compiled step (:func:`basic_step`, :func:`aic_step`, :func:`avic_step`, one numba
call on the law's preallocated float64 buffer), built from the shared compiled
pieces of :mod:`core.force.law`, the impedance step and the network's online step.
:class:`ReferenceForceController` (:mod:`core.force.reference`, imported lazily:
it needs torch) is the readable version built from ``estimator.py``,
``impedance.py`` and the torch network, and is tested equal to them.
Internal signals after each step: :attr:`signals` (x_d, e, ed, K_d, B_d, M_d,
k_e_hat, x_e_hat, b_e_hat, e_f, df, in_contact).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from core._validate import as_float, check_positive
from core.errors import InvalidParameter
from core.force.avic_net import AVICNetController
from core.force.impedance import semi_implicit_step
from core.force.law import (
    H_BH,
    H_DFPREV,
    H_DT,
    H_KH,
    H_STATUS,
    H_TH,
    P_THR,
    SIGNALS,
    KernelForceLaw,
    adaptive_begin,
    commit,
    filter_state,
    force_layout,
    inputs_finite,
)
from core.force.params import EstimatorParams, ImpedanceParams, RNNParams
from core.force.rnn_init import RNNState
from core.force.rnn_kernels import (
    OUT_BD,
    OUT_BRAW,
    OUT_KD,
    OUT_KRAW,
    R_MD,
    R_SIZE,
    R_WOFF,
    WK_OUT,
    rnn_config,
    rnn_online_step,
    work_size,
)

__all__ = [
    "BasicImpedanceController",
    "AICController",
    "AVICController",
    "make_force_controller",
    "basic_step",
    "aic_step",
    "avic_step",
    "KINDS",
    "SIGNALS",
    "LAWS",
]

KINDS = ("basic", "aic", "avic")

# ----------------------------------------------------------------------------- layouts
_IMPEDANCE = (("m", 1), ("b", 1), ("k", 1))
BASIC = force_layout("basic_impedance", _IMPEDANCE + (("x_d_fixed_on", 1), ("x_d_fixed", 1)))
AIC = force_layout("aic", _IMPEDANCE)
B_M, B_B, B_K, B_XDFIX_ON, B_XDFIX = BASIC.offsets("m", "b", "k", "x_d_fixed_on", "x_d_fixed")
A_M, A_B, A_K = AIC.offsets("m", "b", "k")
#: AVIC's variable part (theta, vel, z, work: sizes from RNNParams) has its bound offsets stored in
#: the fixed field ``var_off`` (offsets of theta, vel, z, work and the end), read by the kernel.
AVIC = force_layout("avic", (("learn", 1), ("k_raw", 1), ("b_raw", 1), ("var_off", 5), ("cfg", R_SIZE),
                             ("theta", "nth"), ("vel", "nth"), ("z", "n2"), ("work", "nwork")))
V_LEARN, V_KRAW, V_BRAW, V_OFF, V_CFG = AVIC.offsets("learn", "k_raw", "b_raw", "var_off", "cfg")
V_CFG_END = V_CFG + R_SIZE
VO_THETA, VO_VEL, VO_Z, VO_WORK, VO_END = range(5)


# ----------------------------------------------------------------------------- compiled steps
@njit(cache=True)
def basic_step(buf, f_meas, x_m, xd_m, f_d):
    """Basic impedance (39)-(41): fixed x_d (given, or (47) with the initial estimates), fixed (m, b, k)."""
    if not inputs_finite(buf, f_meas, x_m, xd_m, f_d):
        return math.nan
    contact = f_meas > buf[P_THR]
    bh = buf[H_BH]
    kh = buf[H_KH]
    th = buf[H_TH]
    if buf[B_XDFIX_ON] != 0.0:
        x_d = buf[B_XDFIX]
    else:
        x_d = (th + f_d) / kh  # (47) with the initial estimates
    df = f_meas - f_d
    e, ed = filter_state(buf, x_d, x_m, xd_m)
    kd = buf[B_K]
    bd = buf[B_B]
    md = buf[B_M]
    e1, ed1 = semi_implicit_step(e, ed, df, md, bd, kd, buf[H_DT])  # (40)
    return commit(buf, x_d, e1, ed1, bh, kh, th, 0.0, kd, bd, md, df, contact)


@njit(cache=True)
def aic_step(buf, f_meas, x_m, xd_m, f_d):
    """AIC: estimator (57) + adaptive reference (47), fixed (m, b, k)."""
    ok, contact, bh, kh, th, e_f, x_d, df, e, ed = adaptive_begin(buf, f_meas, x_m, xd_m, f_d)
    if not ok:
        return math.nan
    dt = buf[H_DT]
    kd = buf[A_K]
    bd = buf[A_B]
    md = buf[A_M]
    e1, ed1 = semi_implicit_step(e, ed, df, md, bd, kd, dt)  # (40)
    return commit(buf, x_d, e1, ed1, bh, kh, th, e_f, kd, bd, md, df, contact)


@njit(cache=True)
def avic_step(buf, f_meas, x_m, xd_m, f_d):
    """AVIC: AIC with K_d, B_d from the recurrent network (62) each step, learning online in contact."""
    ok, contact, bh, kh, th, e_f, x_d, df, e, ed = adaptive_begin(buf, f_meas, x_m, xd_m, f_d)
    if not ok:
        return math.nan
    dt = buf[H_DT]
    cfg = buf[V_CFG:V_CFG_END]
    theta = buf[int(buf[V_OFF + VO_THETA]):int(buf[V_OFF + VO_VEL])]
    vel = buf[int(buf[V_OFF + VO_VEL]):int(buf[V_OFF + VO_Z])]
    z = buf[int(buf[V_OFF + VO_Z]):int(buf[V_OFF + VO_WORK])]
    work = buf[int(buf[V_OFF + VO_WORK]):int(buf[V_OFF + VO_END])]
    out = work[int(cfg[R_WOFF + WK_OUT]):int(cfg[R_WOFF + WK_OUT + 1])]
    learn = buf[V_LEARN] != 0.0 and contact
    st = rnn_online_step(cfg, theta, vel, z, work, df, buf[H_DFPREV], e, ed, kh, learn)
    if st != 0:
        buf[H_STATUS] = 2.0
        return math.nan
    kd = out[OUT_KD]
    bd = out[OUT_BD]
    buf[V_KRAW] = out[OUT_KRAW]
    buf[V_BRAW] = out[OUT_BRAW]
    md = cfg[R_MD]
    e1, ed1 = semi_implicit_step(e, ed, df, md, bd, kd, dt)  # (40)
    return commit(buf, x_d, e1, ed1, bh, kh, th, e_f, kd, bd, md, df, contact)


# ----------------------------------------------------------------------------- Python side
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


class _KernelForceController(_ForceControllerBase, KernelForceLaw):
    def __init__(self, dt, impedance=None, estimator=None, rnn=None, x_d=None, learn=True) -> None:
        super().__init__(dt, impedance, estimator, rnn, x_d, learn)
        self.reset(math.nan, math.nan)

    def _fill(self, v) -> None:
        ep = self.estimator
        v.gamma_b[0], v.gamma_k[0], v.gamma_t[0] = ep.gammas
        v.k_min[0], v.threshold[0] = ep.k_min, ep.contact_threshold
        v.b_hat[0], v.k_hat[0], v.theta_hat[0] = ep.b_e0, ep.k_e0, ep.theta0
        if hasattr(v, "m"):
            ip = self.impedance
            v.m[0], v.b[0], v.k[0] = ip.m, ip.b, ip.k
            v.K_d[0], v.B_d[0], v.M_d[0] = ip.k, ip.b, ip.m


class BasicImpedanceController(_KernelForceController):
    """Basic impedance control: fixed x_d (given or ``x_e0 + f_d/k_e0``), fixed (m, b, k) (39)-(41)."""

    kind = "basic"
    layout = BASIC
    compiled_step = basic_step

    def __init__(self, dt: float, impedance: ImpedanceParams | None = None,
                 estimator: EstimatorParams | None = None, x_d: float | None = None) -> None:
        super().__init__(dt, impedance, estimator, None, x_d, False)

    def _fill(self, v) -> None:
        super()._fill(v)
        if self.x_d_fixed is not None:
            v.x_d_fixed_on[0], v.x_d_fixed[0] = 1.0, self.x_d_fixed


class AICController(_KernelForceController):
    """Adaptive impedance control: estimator (57) + adaptive reference (47), fixed (m, b, k)."""

    kind = "aic"
    layout = AIC
    compiled_step = aic_step

    def __init__(self, dt: float, impedance: ImpedanceParams | None = None,
                 estimator: EstimatorParams | None = None) -> None:
        super().__init__(dt, impedance, estimator, None, None, False)


class AVICController(_KernelForceController):
    """Adaptive variable impedance control: AIC with K_d, B_d from the RNN (62) each step."""

    kind = "avic"
    layout = AVIC
    compiled_step = avic_step

    def __init__(self, dt: float, estimator: EstimatorParams | None = None, rnn: RNNParams | None = None,
                 learn: bool = True) -> None:
        super().__init__(dt, None, estimator, rnn if rnn is not None else RNNParams(), None, learn)

    def _dims(self) -> dict:
        rp = self.rnn
        return {"nth": rp.n_theta, "n2": rp.n2, "nwork": work_size(rp)}

    #: the variable fields whose offsets the kernel reads from ``var_off`` (then the buffer's end)
    var_fields = ("theta", "vel", "z", "work")

    def _fill(self, v) -> None:
        super()._fill(v)
        rp = self.rnn
        st = RNNState.initial(rp)
        v.learn[0] = 1.0 if self.learn else 0.0
        v.cfg[:] = rnn_config(rp, k_hat0=self.estimator.k_e0, dt=self.dt)
        v.theta[:] = st.theta
        v.z[:] = st.z
        v.K_d[0], v.B_d[0], v.M_d[0] = rp.K_d0, rp.B_d0, rp.M_d
        b = self.bound
        v.var_off[:] = [b.offset(f) for f in self.var_fields] + [b.size]

    @property
    def theta(self) -> np.ndarray:
        """Current network weights as a copy."""
        return self.views().theta.copy()


LAWS = {"basic": BasicImpedanceController, "aic": AICController, "avic": AVICController,
        "avic_net": AVICNetController}  # AVIC network variants (core/force/avic_net.py)
# AVIC loss readings (issue 8), one file each; imported after AVICController, which they subclass
from core.force.avic_dampmap import AVICDampingMap  # noqa: E402
from core.force.avic_lookahead import AVICLookahead  # noqa: E402
from core.force.avic_refmodel import AVICRefModel  # noqa: E402
from core.force.avic_rtrl import AVICRTRL  # noqa: E402

LAWS.update({c.kind: c for c in (AVICLookahead, AVICRTRL, AVICRefModel, AVICDampingMap)})


def make_force_controller(kind: str, dt: float, **kwargs):
    """``kind`` a key of :data:`LAWS` ("basic", "aic", "avic", the AVIC loss readings) -> controller instance."""
    if kind not in LAWS:
        raise InvalidParameter("kind", kind, "one of " + ", ".join(repr(k) for k in LAWS))
    return LAWS[kind](dt, **kwargs)


def __getattr__(name: str):
    if name == "ReferenceForceController":  # needs torch: imported on first use only
        from core.force.reference import ReferenceForceController
        return ReferenceForceController
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
