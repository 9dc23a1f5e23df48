"""Property 4: closed loop DOB-NFTSMC (25) on the 6-DOF reference plant.

Random valid gains and bounded disturbances never diverge and the tracking error stays
below a bound computed from them.  The loop starts on the reference (e = ed = 0,
xi_hat(0) = xi(0) = 0) and holds q_d; the disturbance torque ramps in with rate <= r.

Bound (stated, computed before the run):
1. DOB residual (9)-(11) with ``Y = c I``, ``Mdot ~ 0`` at the held pose:
   ``|xi~| <= X := sqrt(sigma/sigma_min) sigma r / c``  (see test_p07);
2. acceleration residual ``|M^-1 xi~|_inf <= D := X / sigma_min``;
3. ``sdot = -Lambda (m s + n fal(s) - d)``: ``|s_i|`` never leaves ``[0, S_i]`` with
   ``m S + n fal(S) = D`` (s starts at 0);
4. ``|s| <= S`` keeps ``|e_i| <= E_i`` with ``E + k1 E^gamma1 = S`` (the sliding relation
   (13): where ``|e| + k1|e|^g1 > S``, ed has the sign of -e).
Asserted: ``max_t |e_i(t)| <= E_i + A_i`` with the discretisation allowance
``A_i = 1e-6 + 20 dt^2 (1 + k1 g1) / (k2 g2)``: as gamma2 -> 2 the equivalent control
``sig^(2-g2)(ed) / (k2 g2)`` becomes sign-like near ed = 0 and, held over a step, drives a
limit cycle of amplitude O(dt^2 / (k2 g2)) from round-off (counterexample found by
hypothesis, kept below: gamma2 = 1.984, zero disturbance, |e_6| = 1.7e-6 > 1e-6).
``S`` is bracketed in ``[0, D/m]`` (``m S <= D``): the fuzz profile found a steep ramp
(6.4 N m in 55 ms, c = 20.5) with ``D > 1e6``, beyond the first fixed bracket ``[0, 1e6]``
(a bug of the test, kept below; the bound is then loose but still the stated one).
"""
from __future__ import annotations

import functools

import numpy as np
import pytest
from _coverage import Tally, assert_nontrivial
from hypothesis import event, example, given
from hypothesis import strategies as st
from scipy.optimize import brentq
from strategies import budget, budgeted_disturbances, floats, log_floats, nftsmc_gains

import backends
from core.model import RobotModel
from core.params import DOBParams, NFTSMCParams
from core.position.controller import DOBTrackingController
from core.runner import Disturbance, run_closed_loop
from core.theory import layer_step_gain, surface_gain

DT = 1e-3
T = 0.5
Q0 = np.array([0.0, -1.2, 1.5, -0.3, 1.2, 0.0])


@functools.cache
def _setup():
    return backends.make("reference", dt=DT), RobotModel()


def _fal(s, kappa, phi):
    return s * phi ** (kappa - 1.0) if s <= phi else s ** kappa


@functools.cache
def _sigmas():
    """(sigma_min, sigma) of M(Q0) with 1 % margins, as used by the bound."""
    lam = np.linalg.eigvalsh(RobotModel().mass(Q0))
    return float(lam[0]) * 0.99, float(lam[-1]) * 1.01


def _kappa():
    """``D = kappa r / c``: ``kappa = sqrt(sigma / sigma_min) sigma / sigma_min`` (steps 1-2)."""
    smin, sigma = _sigmas()
    return float(np.sqrt(sigma / smin) * sigma / smin)


KAPPA = _kappa()


def _bound(p, c, tau_d, ramp):
    """Per-joint bound ``E_i`` of the module docstring (steps 1-4) and allowance ``A_i``."""
    smin, sigma = _sigmas()
    r = float(np.linalg.norm(tau_d)) / ramp
    X = np.sqrt(sigma / smin) * sigma * r / c
    D = X / smin
    E, A = np.zeros(6), np.zeros(6)
    for i in range(6):
        m, n, kap, phi = (float(getattr(p, a)[i]) for a in ("m", "n", "kappa", "phi"))
        S = brentq(lambda s, m=m, n=n, kap=kap, phi=phi: m * s + n * _fal(s, kap, phi) - D, 0.0, D / m) \
            if D > 0 else 0.0
        k1, g1 = float(p.k1[i]), float(p.gamma1[i])
        E[i] = brentq(lambda x, k1=k1, g1=g1, S=S: x + k1 * x ** g1 - S, 0.0, S) if S > 0 else 0.0
        A[i] = 1e-6 + 20 * DT * DT * (1 + k1 * g1) / (float(p.k2[i]) * float(p.gamma2[i]))
    return E, A, D


#: bounds at or above pi rad say nothing about a joint error (vacuous branch)
VACUOUS_BOUND = np.pi
#: region: layer step gain nu <= 1 on every joint over the run, as in P2 and P6 (counterexample below)
NU_MAX = 1.0
#: fuzz-short counterexample (seed 680252191): nu ~ 5 on joint 3, the layer repels
LAYER_REPELS = NFTSMCParams(gamma1=2.0, gamma2=[1.5, 1.5, 1.03125, 1.5, 1.5, 1.5], K1=1.0,
                            K2=[1.0, 1.0, 10.0, 1.0, 1.0, 1.0], m=1.0, n=[1.0, 1.0, 10.0, 1.0, 1.0, 1.0], h=0.5,
                            kappa=[0.5, 0.5, 0.0625, 0.5, 0.5, 0.5], phi=0.01)


def _nu(p, qd):
    """Largest layer step gain ``nu = dt Lambda (m + n phi^(kappa-1))`` of each joint over a run
    (:func:`core.theory.layer_step_gain`, ``ed = qd`` since the reference is held)."""
    return np.array([float(np.max(layer_step_gain(DT, surface_gain(qd[:, i], p.k2[i], p.gamma2[i]), p.m[i],
                                                   p.n[i], p.kappa[i], p.phi[i]))) for i in range(6)])


def _run(p, c, tau_d, ramp):
    plant, model = _setup()
    ctrl = DOBTrackingController(model, "nftsmc", p, DOBParams(Y=c, dof=6),
                                 reference=lambda t: (Q0, np.zeros(6), np.zeros(6)))
    df = run_closed_loop(plant, ctrl, T, Q0, disturbances=(Disturbance(0.0, 10.0, tau=tau_d, ramp=ramp),))
    return df[[f"q{i + 1}" for i in range(6)]].to_numpy(), df[[f"qd{i + 1}" for i in range(6)]].to_numpy()
TRACKING = Tally("test_tracking_error_below_computed_bound")
_GAINS = NFTSMCParams(gamma1=2.0, gamma2=1.5, K1=1.0, K2=1.0, m=1.0, n=1.0, h=0.5, kappa=0.5, phi=0.01)
#: the gain region of both properties (strategies.nftsmc_gains arguments)
GAIN_REGION = dict(dof=6, K=(0.5, 10.0), mn=(1.0, 50.0), phi=(1e-3, 0.05), gamma1_max=6.0)
#: ceiling of the drawn budget D: with m >= 1, S <= D / m <= D; with k1 = K1 >= 0.5 and gamma1 > 1,
#: E < pi whenever S < pi + 0.5 pi = 4.71; 4.5 leaves room for the allowance A_i <= 2.5e-3 rad
#: (checked by test_budget_ceiling_keeps_every_bound_below_pi on the region's worst corners)
D_MAX = 4.5
#: budget range: D from 1e-4 (bounds ~ 1e-4 rad) to D_MAX (bounds up to ~1.5 rad)
BUDGET = (1e-4, D_MAX)


@budget(ci=20, dev=60, fuzz=10_000)
@example(NFTSMCParams(gamma1=2.0, gamma2=[1.5] * 5 + [1.984375], K1=1.0, K2=1.0, m=1.0, n=1.0, h=0.5,
                     kappa=0.5, phi=0.01), (100.0, [0.0] * 6, 0.125))
@example(_GAINS, (500.0, [0.0, 0.0, 0.0, 0.0, 4e-4, 5e-4], 0.2))
@given(nftsmc_gains(**GAIN_REGION), budgeted_disturbances(KAPPA, BUDGET))
def test_tracking_error_below_computed_bound(p, dist):
    """Region (where the stated bound is informative): gains of ``nftsmc_gains(dof=6, K in [0.5, 10],
    m, n in [1, 50], phi in [1e-3, 0.05], gamma1 <= 6)``, Y = c I with c in [20, 500], a constant
    disturbance torque of any direction ramped in over 0.05-0.2 s whose budget
    ``D = kappa |tau_d| / (ramp c)`` is log-uniform in [1e-4, 4.5] rad/s^2 (``kappa`` = 1.8e5 at Q0:
    sigma_min(M) = 1.3e-3 kg m^2, the wrist-3 inertia), i.e. |tau_d| <= 2.6e-3 N m; pose Q0 held,
    0.5 s at dt = 1 ms.  With D <= 4.5 every joint bound is below pi rad (``D_MAX``), so the
    bound says something on every draw; larger disturbances, where it cannot, are
    :func:`test_never_diverges_under_large_disturbances`.  The bound is claimed while the layer
    step gain ``nu <= 1`` on every joint over the run (as in P2 and P6: for ``nu >= 2`` the
    sampled layer repels; counterexample below).  Events: ``not claimed`` (nu > 1) and
    ``vacuous`` (a bound >= pi rad: kept as a guard, D_MAX excludes it) are trivial examples;
    the ratio max_i err_i / (E_i + A_i) is logged (``target``); ``test_nontrivial_fraction``
    asserts >= 80 % checked."""
    c, tau_d, ramp = dist
    tau_d = np.asarray(tau_d, dtype=np.float64)
    E, A, _ = _bound(p, c, tau_d, ramp)  # computed before the run
    q, qd = _run(p, c, tau_d, ramp)
    assert np.all(np.isfinite(q))
    err = np.max(np.abs(q - Q0), axis=0)
    if np.max(_nu(p, qd)) > NU_MAX:
        TRACKING.skip("not claimed: layer step gain nu > 1 on some joint (outside the region)")
        return
    if np.max(E + A) >= VACUOUS_BOUND:
        TRACKING.skip("vacuous: a joint bound E_i + A_i >= pi rad")
    else:
        TRACKING.check("checked: every joint bound < pi rad")
        TRACKING.slack(float(np.max(err / (E + A))), 1.0, "P04 max_i err_i / bound_i")
    for i in range(6):
        assert err[i] <= E[i] + A[i], (i, err[i], E[i], A[i])


@budget(ci=8, dev=30, fuzz=2_000)
@given(nftsmc_gains(**GAIN_REGION), log_floats(20.0, 500.0), st.lists(floats(-5.0, 5.0), min_size=6, max_size=6),
       floats(0.05, 0.2))
def test_never_diverges_under_large_disturbances(p, c, tau_d, ramp):
    """The earlier, wider region: |tau_d,i| <= 5 N m (same gains, c and ramps).  Claimed: the loop
    never diverges (finite state over the run, checked on every draw), and the error stays below
    the bound ``E_i + A_i`` where ``nu <= 1``.  Here the bound chain is vacuous on most draws
    (event ``large disturbance: bound >= pi rad``: about 90 % in the ci profile); that is why the
    bound property above is drawn in its informative region instead."""
    tau_d = np.array(tau_d)
    E, A, _ = _bound(p, c, tau_d, ramp)
    q, qd = _run(p, c, tau_d, ramp)
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(qd))
    if np.max(_nu(p, qd)) > NU_MAX:
        event("large disturbance: bound not claimed (nu > 1)")
        return
    event("large disturbance: bound >= pi rad" if np.max(E + A) >= VACUOUS_BOUND
          else "large disturbance: bound < pi rad")
    err = np.max(np.abs(q - Q0), axis=0)
    assert np.all(err <= E + A), (err, E + A)


def test_budget_ceiling_keeps_every_bound_below_pi():
    """D_MAX is inside the informative region for every gain set of GAIN_REGION: the largest E (m = n = 1,
    K1 = 0.5, gamma1 just above gamma2 >= 1.01) plus the largest allowance A (K1 = 10, gamma1 = 6,
    K2 = 0.5, gamma2 = 1.01) stays below pi rad at the ceiling."""
    worst_e = NFTSMCParams(gamma1=1.0201, gamma2=1.01, K1=0.5, K2=0.5, m=1.0, n=1.0, h=0.5, kappa=0.95,
                           phi=0.05)
    worst_a = NFTSMCParams(gamma1=6.0, gamma2=1.01, K1=10.0, K2=0.5, m=1.0, n=1.0, h=0.5, kappa=0.95, phi=0.05)
    c, ramp = 100.0, 0.1
    tau = np.zeros(6)
    tau[0] = D_MAX * c * ramp / KAPPA
    E, _, D = _bound(worst_e, c, tau, ramp)
    _, A, _ = _bound(worst_a, c, tau, ramp)
    assert D == pytest.approx(D_MAX, rel=1e-12)  # the strategy's budget is the bound's D
    assert np.max(E) + np.max(A) < VACUOUS_BOUND, (E, A)
    assert np.max(E) > 1.0  # and the ceiling is not far inside: bounds of order 1 rad are sampled


def test_bound_bracket_beyond_1e6():
    """Regression of the test bug found by the fuzz profile (module docstring): c = 20.5,
    tau_d = (0, 0, 0, 0, 4, 5) N m ramped in 55 ms gives D > 1e6, beyond the first fixed
    bracket [0, 1e6] of the S root; with the [0, D/m] bracket every root is found.  The
    bound is then about 1,000 rad (vacuous), so this case is no longer a property example;
    the property keeps the same direction, 1e-4 of the size, at c = 500, ramp 0.2 s as
    ``@example``, where the bound is informative."""
    tau_d = np.array([0.0, 0.0, 0.0, 0.0, 4.0, 5.0])
    E, A, D = _bound(_GAINS, 20.53525026457146, tau_d, 0.0546875)
    assert D > 1e6
    assert np.all(np.isfinite(E)) and np.all(E > 100.0)
    # E solves E + k1 E^gamma1 = S with S the root of m S + n fal(S) = D (m = n = 1, phi = 0.01)
    S = E + E ** 2.0
    np.testing.assert_allclose(S + S ** 0.5, D, rtol=1e-9)
    E_ok, A_ok, _ = _bound(_GAINS, 500.0, 1e-4 * tau_d, 0.2)
    assert np.max(E_ok + A_ok) < VACUOUS_BOUND


def test_outside_region_the_layer_repels():
    """Counterexample found by the fuzz-short profile (seed 680252191, via the ``target`` on
    err / bound): no disturbance, joint 3 with gamma2 = 1.031, K2 = 10, n = 10, kappa = 0.0625,
    phi = 0.01, c = 100.  The layer gain ``n phi^(kappa-1)`` is 750, so ``nu`` is about 5 > 2:
    the sampled layer repels (the P2/P6 mechanism) and round-off grows into a cycle with
    |e_3| = 1.5e-5 rad, above the bound 0 + A = 6.8e-6 rad.  The property is claimed for
    ``nu <= 1`` only."""
    E, A, _ = _bound(LAYER_REPELS, 100.0, np.zeros(6), 0.125)
    q, qd = _run(LAYER_REPELS, 100.0, np.zeros(6), 0.125)
    err = np.max(np.abs(q - Q0), axis=0)
    nu = _nu(LAYER_REPELS, qd)
    assert nu[2] > 2.0 and err[2] > E[2] + A[2], (nu, err, E + A)


def test_nontrivial_fraction():
    """At least 80 % of the examples of ``test_tracking_error_below_computed_bound`` checked the bound
    (the others are its vacuous branches, each recorded as an event)."""
    assert_nontrivial(TRACKING)
