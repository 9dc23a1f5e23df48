"""The stability guarantees of Secs. 2-3, measured on deterministic scenarios (issue 15 item 2).

Each guarantee is run once, from fixed initial conditions, and compared with the closed form of
:mod:`core.theory` (never re-derived here).  The hypothesis campaign that probes the same
guarantee over random gains is named in each claim row.

* **Reaching (35)/(36)** (P02): the 1-DOF NFTSMC loop ``edd = u`` (unit inertia, the project's
  compiled law, control held over each 0.1 ms step, semi-implicit Euler) with P02's in-region
  explicit example (gamma1 = 2, gamma2 = 1.5, K1 = K2 = 1, m = n = 1, h = kappa = 0.5,
  phi = 0.01), e(0) = 1, ed(0) = -0.5: first time ``|s| <= phi`` against
  :func:`core.theory.nftsmc_reaching_time` with ``lambda_i = {m, n} Lambda_min``, Lambda_min the
  minimum of :func:`core.theory.surface_gain` up to entry (the paper's ``lambda = min phi``).
* **Sliding (37)** (P03): the Fig. 7 gains (gamma1 = 3, gamma2 = 1.5, K1 = 6, K2 = 5, m = n = 1,
  h = 0.1, sig^h reaching law) started ON s = 0 from e(0) = 1: first time ``|e| <= 1e-3``
  against :func:`core.theory.sliding_time` (t_s = 7.047 s).
* **Observer "finite time"** (P07): the DOB (5)-(11) (implicit update, Y = 20 I, unit inertia,
  constant disturbance 10 N m): the log-decay rate of ``|xi_tilde| / |xi_tilde(0)|`` over its
  last decade before 1e-12 divided by that over its first decade after 1e-1 (1 for exponential
  decay; >= 10 for any finite-time decay ``(t_f - t)^p``, p <= 10).
* **Global asymptotic stability** (P04): the 1-DOF loop with the Fig. 8 gains from 40 starts,
  e(0) in {+-0.3, +-1, +-3, +-10} rad x ed(0) in {-10, -3, 0, 3, 10} rad/s, 15 s: max |e| over
  [14, 15] s.  Finite evidence shows convergence from these starts within 15 s; it cannot show
  convergence from every start (global) or for t -> inf (asymptotic).
* **Estimator (54)-(59)** (P08): the adaptive law Bdot = -P^-1 A^T A B (literal gains of (57);
  variant Gamma = P) fed the Fig. 10 environment (k_e = 3500 N/m, x_e = 0.055 m, b_e = 0) along
  a persistently exciting in-contact path, depth 5 mm + 4 mm sin(2 pi t), 30 s at 0.2 ms:
  V(30 s) / V(0) of the Lyapunov function (54).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
from numba import njit

from core.force.estimator import EstimatorState, estimator_update, lyapunov_V
from core.force.params import EstimatorParams
from core.params import DOBParams, NFTSMCParams
from core.position import dob_init, dob_update
from core.position._kernels import make_scratch, nftsmc_kernel
from core.theory import layer_step_gain, nftsmc_reaching_time, sliding_time, surface_gain
from paper_repro.scenarios.common import Result
from paper_repro.scenarios.suite import SUITE, Outputs, Trace

FIGURES = ("theory",)
CLAIMS = ("theory.reaching_time_35", "theory.sliding_time_37", "theory.observer_finite_time",
          "theory.global_asymptotic", "theory.estimator_asymptotic")
DT = 1e-4
#: P02's explicit in-region example (property_tests/test_p02_reaching.py, PAPERLIKE)
REACH = dict(gamma1=2.0, gamma2=1.5, K1=1.0, K2=1.0, m=1.0, n=1.0, h=0.5, kappa=0.5, phi=0.01, dof=1)
REACH_E0, REACH_ED0, REACH_T = 1.0, -0.5, 3.0
SLIDE_E0, SLIDE_TOL = 1.0, 1e-3
GAS_STRIDE = 10  # store every 10th 0.1 ms step of the GAS runs (1 ms)
GAS_E0 = (-10.0, -3.0, -1.0, -0.3, 0.3, 1.0, 3.0, 10.0)
GAS_ED0 = (-10.0, -3.0, 0.0, 3.0, 10.0)
GAS_T, GAS_WINDOW = 15.0, 1.0
DOB_Y, DOB_XI, DOB_DT, DOB_T = 20.0, 10.0, 1e-3, 3.0
KE, BE, XE = 3500.0, 0.0, 0.055
EST_DEPTH, EST_AMP, EST_HZ, EST_DT, EST_T = 0.005, 0.004, 1.0, 2e-4, 30.0


def jobs(backends6):
    return [("model", "theory")]


@njit(cache=True)
def _loop(P, mode, e0, ed0, dt, steps, E, ED, S, scratch):
    """1-DOF NFTSMC loop ``edd = u``: the compiled law (M = 1, nle = 0, xi_hat = 0), semi-implicit Euler."""
    e = np.array([e0])
    ed = np.array([ed0])
    z = np.zeros(1)
    M = np.ones((1, 1))
    s = np.zeros(1)
    tau = np.zeros(1)
    for k in range(steps + 1):
        nftsmc_kernel(e, ed, z, M, z, z, P, mode, s, tau, scratch)
        E[k] = e[0]
        ED[k] = ed[0]
        S[k] = s[0]
        ed[0] += dt * tau[0]
        e[0] += dt * ed[0]
        if not (math.isfinite(e[0]) and math.isfinite(ed[0])):
            for j in range(k + 1, steps + 1):
                E[j] = math.nan
                ED[j] = math.nan
                S[j] = math.nan
            return k
    return steps


def simulate(p: NFTSMCParams, e0: float, ed0: float, dt: float, T: float):
    """(t, e, ed, s) of the 1-DOF NFTSMC loop (NaN after a divergence)."""
    steps = int(round(T / dt))
    E, ED, S = (np.empty(steps + 1) for _ in range(3))
    _loop(np.ascontiguousarray(p.packed()), p.switching_code, float(e0), float(ed0), dt, steps, E, ED, S,
          make_scratch(1))
    return np.arange(steps + 1) * dt, E, ED, S


def _reaching(r):
    p = NFTSMCParams(**REACH)
    t, e, ed, s = simulate(p, REACH_E0, REACH_ED0, DT, REACH_T)
    phi, m, n, h = (float(getattr(p, a)[0]) for a in ("phi", "m", "n", "h"))
    k = int(np.flatnonzero(np.abs(s) <= phi)[0])
    lam = surface_gain(ed[:k + 1], p.k2[0], p.gamma2[0])
    lam_min = float(np.min(lam))
    bound = nftsmc_reaching_time([s[0]], m * lam_min, n * lam_min, h)
    nu = float(np.max(layer_step_gain(DT, lam, m, n, float(p.kappa[0]), phi)))
    tr = r.add_trace("theory_reaching", pd.DataFrame({"t": t, "e": e, "ed": ed, "s": s}))
    r.measure("theory.reaching_time_35", "model", tr, "s", "first_entry", scenario="theory",
              label="t(|s| <= phi) - bound (36) [s]", threshold=phi, offset=bound)
    r.info["reaching"] = {"bound_36_s": bound, "Lambda_min": lam_min, "nu_max": nu, "s0": float(s[0])}


def _sliding(r):
    p = NFTSMCParams.paper_fig7()
    g1, g2, K1, K2 = (float(getattr(p, a)[0]) for a in ("gamma1", "gamma2", "K1", "K2"))
    ts = sliding_time(SLIDE_E0, K1, K2, g1, g2)
    a = abs(SLIDE_E0)
    ed0 = -math.copysign(((a + K1 * a ** g1) / K2) ** (1.0 / g2), SLIDE_E0)  # on s = 0 of (13)
    t, e, ed, s = simulate(p, SLIDE_E0, ed0, DT, 1.05 * ts + 0.05)
    tr = r.add_trace("theory_sliding", pd.DataFrame({"t": t, "e": e, "ed": ed, "s": s}))
    r.measure("theory.sliding_time_37", "model", tr, "e", "first_entry", scenario="theory",
              label="t(|e| <= 1e-3) - t_s (37) [s]", threshold=SLIDE_TOL, offset=ts)
    r.info["sliding"] = {"t_s_37": ts, "max_abs_s": float(np.max(np.abs(s)))}


def _observer(r):
    p = DOBParams(Y=DOB_Y, dof=1)
    st = dob_init(np.zeros(1), p)
    qd = np.zeros(1)
    M, nle, xi = np.ones((1, 1)), np.zeros(1), np.array([DOB_XI])
    steps = int(round(DOB_T / DOB_DT))
    rel = np.empty(steps + 1)
    rel[0] = 1.0  # xi_hat(0) = 0
    for k in range(1, steps + 1):
        tau = np.array([math.sin(0.7 * k * DOB_DT)])  # any input: the error dynamics do not depend on it
        qd = qd + DOB_DT * (tau - nle - xi)  # plant consistent with the observer's backward Euler (P07)
        xi_hat = dob_update(st, tau, qd, M, nle, DOB_DT, p)
        rel[k] = abs(float(xi[0] - xi_hat[0])) / DOB_XI
    t = np.arange(steps + 1) * DOB_DT
    tr = r.add_trace("theory_observer", pd.DataFrame({"t": t, "xi_tilde_rel": rel}))
    r.measure("theory.observer_finite_time", "model", tr, "xi_tilde_rel", "decay_rate_ratio", scenario="theory",
              label="log-decay rate, last decade / first decade", hi=1e-1, lo=1e-12)
    zero = np.flatnonzero(rel == 0.0)
    r.info["observer"] = {"guaranteed_rate_11": p.guaranteed_rate(1.0, 0.0),
                          "fitted_rate": float(-np.polyfit(t[(rel < 1e-1) & (rel > 1e-12)],
                                                           np.log(rel[(rel < 1e-1) & (rel > 1e-12)]), 1)[0]),
                          "min_rel_error": float(rel.min()),
                          # round-off, not convergence: xi_hat = z - Y qd cancels to exactly 0 once the true
                          # error is below eps |Y qd| (|Y qd| grows with t here), far below the 1e-12 level used
                          "first_rounded_to_zero_s": float(t[zero[0]]) if zero.size else None}


def _gas(r):
    p = NFTSMCParams.paper_fig8(dof=1)
    cols, names = {}, []
    t = None
    for i, e0 in enumerate(GAS_E0):
        for j, ed0 in enumerate(GAS_ED0):
            with np.errstate(all="ignore"):
                t, e, _, _ = simulate(p, e0, ed0, DT, GAS_T)
            name = f"e_{i}_{j}"
            cols[name] = e[::GAS_STRIDE]
            names.append(name)
    # stored at 1 ms (the experiment's control step): 40 runs at 0.1 ms were 33 MB of results/; |e| decays
    # smoothly on [14, 15] s, so the 1 ms samples give its maximum there to far below the 1e-3 rad tolerance
    tr = r.add_trace("theory_gas", pd.DataFrame({"t": t[::GAS_STRIDE], **cols}))
    r.measure("theory.global_asymptotic", "model", tr, tuple(names), "max_abs_error", combine="max",
              scenario="theory", label="max over 40 starts of max |e| on [14, 15] s [rad] (1 ms samples)",
              t0=GAS_T - GAS_WINDOW)
    r.info["gas_starts"] = {"e0": list(GAS_E0), "ed0": list(GAS_ED0)}


def _estimator(r, convention, variant):
    p = EstimatorParams(gain_convention=convention)
    st = EstimatorState.initial(p)
    steps = int(round(EST_T / EST_DT))
    w = 2.0 * math.pi * EST_HZ
    V = np.empty(steps + 1)
    V[0] = lyapunov_V(st, p, BE, KE, XE)
    ef = np.empty(steps + 1)
    ef[0] = math.nan
    for k in range(steps):
        tk = k * EST_DT
        depth = EST_DEPTH + EST_AMP * math.sin(w * tk)
        xd = EST_AMP * w * math.cos(w * tk)
        estimator_update(st, p, EST_DT, BE * xd + KE * depth, XE + depth, xd)  # exact (38) measurement
        V[k + 1] = lyapunov_V(st, p, BE, KE, XE)
        ef[k + 1] = st.e_f
    t = np.arange(steps + 1) * EST_DT
    tr = r.add_trace(f"theory_estimator_{convention}", pd.DataFrame({"t": t, "V_rel": V / V[0], "e_f": ef}))
    r.measure("theory.estimator_asymptotic", "model", tr, "V_rel", "value_at", scenario="theory",
              label="V(30 s) / V(0) of (54)", variant=variant, at=EST_T)
    r.info.setdefault("estimator", {})[convention] = {
        "V_final_rel": float(V[-1] / V[0]), "max_step_increase_rel": float(np.max(np.diff(V)) / V[0]),
        "k_hat_final": st.k_hat, "x_e_hat_final": st.x_e_hat, "b_hat_final": st.b_hat,
        "mean_abs_e_f_last_1s": float(np.mean(np.abs(ef[t >= EST_T - 1.0])))}


@SUITE.add(figures=FIGURES, jobs=jobs, claims=CLAIMS, cost=4.0,
           outputs=Outputs(traces=(Trace("theory_reaching", every=2), "theory_sliding",
                                   Trace("theory_observer", every=2),
                                   Trace("theory_gas", every=10), Trace("theory_estimator_inverse", every=10),
                                   Trace("theory_estimator_direct", every=10))))
def run(backend, part, ctx) -> Result:
    r = Result()
    _reaching(r)
    _sliding(r)
    _observer(r)
    _gas(r)
    _estimator(r, "inverse", "primary")
    _estimator(r, "direct", "direct")
    bullets = " ".join(__doc__.split("\n\n", 2)[2].split())  # the docstring's list, one line
    r.info["choices"] = {"theory": bullets.replace("* **", "").replace("**", "")}
    return r
