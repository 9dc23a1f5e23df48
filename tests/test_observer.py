"""Nonlinear disturbance observer (5)-(11): convergence rate, discretisation, kernel."""
import numpy as np
import pytest
from _twolink import TwoLink

from core.errors import InvalidParameter
from core.params import DOBParams
from core.position import _kernels as K
from core.position.observer import DOBState, dob_estimate, dob_init, dob_lyapunov, dob_update


def test_initial_estimate_is_zero_and_copy_is_deep():
    d = DOBParams(Y=np.array([[3.0, 1.0], [1.0, 2.0]]), dof=2)
    st = dob_init([0.3, -1.2], d)
    np.testing.assert_allclose(dob_estimate(st, [0.3, -1.2], d), 0.0, atol=1e-15)  # one matvec rounding
    c = st.copy()
    c.z[0] += 1.0
    assert c.z[0] != st.z[0]


def _simulate(dt, T, beta=4.0, substeps=4, amp=(2.0, 1.0)):
    """2-link arm under an open-loop sinusoidal torque (ZOH per step, plant RK4 with substeps),
    constant disturbance xi; returns times, V_do (10), bounds (sigma, zeta_M) and params."""
    arm = TwoLink()
    xi = np.array([1.5, -0.8])
    # bounds of M and ||Mdot|| over the state region visited (measured on a fine pre-run below)
    q, qd = np.array([0.3, 0.5]), np.zeros(2)

    def f(q, qd, tau):
        return qd, arm.qdd(q, qd, tau, xi)

    def run(obs=None, d=None):
        qq, vv = q.copy(), qd.copy()
        st = dob_init(vv, d) if d is not None else None
        out = []
        for k in range(int(round(T / dt))):
            t = k * dt
            tau = arm.gravity(qq) + xi + np.array([amp[0] * np.sin(3 * t), amp[1] * np.cos(2 * t)])
            h = dt / substeps
            for _ in range(substeps):
                a1, b1 = f(qq, vv, tau)
                a2, b2 = f(qq + 0.5 * h * a1, vv + 0.5 * h * b1, tau)
                a3, b3 = f(qq + 0.5 * h * a2, vv + 0.5 * h * b2, tau)
                a4, b4 = f(qq + h * a3, vv + h * b3, tau)
                qq = qq + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
                vv = vv + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
            M, nle = arm.terms(qq, vv)
            if d is None:
                out.append((np.linalg.eigvalsh(M)[-1], np.linalg.norm(arm.mass_dot(qq, vv), 2)))
            else:
                xh = dob_update(st, tau, vv, M, nle, dt, d)
                out.append(((k + 1) * dt, dob_lyapunov(xi - xh, M, d)))
        return out

    bounds = np.array(run())
    M0 = arm.mass(q)
    sigma = max(bounds[:, 0].max(), np.linalg.eigvalsh(M0)[-1])
    zeta = bounds[:, 1].max()
    d = DOBParams.from_bounds(sigma, zeta, beta, dof=2)
    V0 = dob_lyapunov(xi, M0, d)  # xi_hat(0) = 0
    rec = np.array(run(d=d))
    return rec[:, 0], rec[:, 1], V0, sigma, zeta, d


def test_lyapunov_decays_at_guaranteed_rate():
    """(10)/(11): V_do(t) <= V_do(0) exp(-rate t) with rate from omega (Mohammadi gain, beta = 10)."""
    floors = {}
    for dt in (1e-3, 5e-4):
        t, V, V0, sigma, zeta, d = _simulate(dt=dt, T=0.6, beta=10.0, substeps=2)
        rate = d.guaranteed_rate(sigma, zeta)
        assert rate == pytest.approx(20.0, rel=1e-12)  # = 2 beta by construction of from_bounds
        floor = V[t > 0.4].max()
        floors[dt] = floor / V0
        # 5 % slack: backward Euler lags exp(-x) by ~x^2/2 per step (x = c dt / sigma ~ 1e-2);
        # `floor` is the O(dt) bias of any scheme that freezes (M, nle) over a step.
        assert np.all(V <= 1.05 * V0 * np.exp(-rate * t) + floor)
        assert np.all(V[t < 0.3] <= V0 * np.exp(-rate * t[t < 0.3]))  # measured margin ~1-2 %
    # the residual is a discretisation effect: V-floor ~ dt^2 (ratio 4 when dt halves; measured 4.0)
    assert 2.5 < floors[1e-3] / floors[5e-4] < 6.0
    assert floors[1e-3] < 2e-3


def test_constant_mass_error_recursion_exact_and_explicit_euler_unstable():
    """1-DOF, constant M, nle = 0, constant xi: backward Euler contracts by M/(M + c dt) exactly;
    explicit Euler (start-of-step values, written out here) has factor 1 - c dt/M."""
    Mv, c, dt, xi, tau = 2.0, 50.0, 0.1, 3.0, 1.0    # c dt / M = 2.5: explicit Euler unstable
    d = DOBParams(c, dof=1)
    qd = np.array([0.0])
    st = dob_init(qd, d)
    z_ex = c * qd[0]
    err, err_ex = [xi], [xi]
    for _ in range(8):
        qd_old = qd[0]
        qd = qd + dt * (tau - xi) / Mv             # exact plant step (constant acceleration)
        xh = dob_update(st, [tau], qd, [[Mv]], [0.0], dt, d)
        err.append(xi - xh[0])
        z_ex = z_ex + dt * c / Mv * (tau + c * qd_old - z_ex)
        err_ex.append(xi - (z_ex - c * qd[0]))
    ratios = np.array(err[1:]) / np.array(err[:-1])
    ratios_ex = np.array(err_ex[1:]) / np.array(err_ex[:-1])
    # 1e-9: cancellation in xi - xi_hat as the error shrinks to ~1e-8 xi
    np.testing.assert_allclose(ratios, Mv / (Mv + c * dt), rtol=1e-9)
    np.testing.assert_allclose(ratios_ex, 1 - c * dt / Mv, rtol=1e-9)
    assert abs(err_ex[-1]) > 20 * abs(err_ex[0])       # explicit Euler diverges: 1.5^8 = 25.6


def test_kernel_equals_reference():
    rng = np.random.default_rng(7)
    scratch = K.make_scratch(6)
    for _ in range(100):
        A = rng.normal(size=(6, 6))
        M = A @ A.T + 6 * np.eye(6)
        B = rng.normal(size=(6, 6))
        d = DOBParams(Y=B @ B.T + 2 * np.eye(6))
        z = rng.normal(size=6)
        tau, qd, nle, F = (rng.normal(size=6) for _ in range(4))
        dt = float(rng.choice([1e-4, 1e-3, 1e-1]))
        st = DOBState(z.copy())
        xr = dob_update(st, tau, qd, M, nle, dt, d, F_hat=F)
        zk, xk = z.copy(), np.zeros(6)
        assert K.dob_implicit_kernel(zk, tau, qd, M, nle, F, np.ascontiguousarray(d.Y), dt, xk, scratch)
        # hand Cholesky vs LAPACK on well-conditioned 6x6: 1e-12 relative to the largest entry
        np.testing.assert_allclose(zk, st.z, rtol=1e-12, atol=1e-12 * np.abs(st.z).max())
        np.testing.assert_allclose(xk, xr, rtol=1e-12, atol=1e-12 * np.abs(xr).max())


def test_kernel_reports_non_pd():
    scratch = K.make_scratch(2)
    z = np.zeros(2)
    ok = K.dob_implicit_kernel(z, np.ones(2), np.zeros(2), -np.eye(2), np.zeros(2), np.zeros(2),
                               np.eye(2), 1e-3, np.zeros(2), scratch)
    assert not ok and np.all(z == 0.0)


def test_shape_validation():
    d = DOBParams(dof=2)
    with pytest.raises(InvalidParameter):
        dob_update(dob_init(np.zeros(2), d), np.zeros(3), np.zeros(2), np.eye(2), np.zeros(2), 1e-3, d)
