"""Compiled 1-DOF closed loops used by the reaching / sliding / chattering properties.

Double integrator ``edd = a + d(t)`` (unit inertia, matched disturbance), NFTSMC law
from the project's kernel (:func:`core.position._kernels.nftsmc_kernel`, M = 1, nle = 0,
xi_hat = 0, qdd_d = 0, so the torque is the commanded error acceleration ``a``), control
held over each step, semi-implicit Euler: ``ed += dt (a + d)``, ``e += dt ed``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from core.position._kernels import make_scratch, nftsmc_kernel


@njit(cache=True)
def simulate(P, mode, e0, ed0, dt, steps, da, dw, dp, E, ED, S, U, scratch):
    e = np.zeros(1)
    ed = np.zeros(1)
    z = np.zeros(1)
    M = np.ones((1, 1))
    s = np.zeros(1)
    tau = np.zeros(1)
    e[0] = e0
    ed[0] = ed0
    for k in range(steps + 1):
        nftsmc_kernel(e, ed, z, M, z, z, P, mode, s, tau, scratch)
        E[k] = e[0]
        ED[k] = ed[0]
        S[k] = s[0]
        U[k] = tau[0]
        t = k * dt
        d = 0.0
        for i in range(da.shape[0]):
            d += da[i] * math.sin(dw[i] * t + dp[i])
        ed[0] += dt * (tau[0] + d)
        e[0] += dt * ed[0]
        if not (math.isfinite(e[0]) and math.isfinite(ed[0])):
            return k
    return steps


def run(params, e0, ed0, dt, T, dist=None):
    """Arrays (t, e, ed, s, u) of the 1-DOF loop; ``dist = (a, w, p)`` harmonics."""
    steps = int(round(T / dt))
    E, ED, S, U = (np.zeros(steps + 1) for _ in range(4))
    a, w, p = dist if dist is not None else (np.zeros(1), np.zeros(1), np.zeros(1))
    last = simulate(np.ascontiguousarray(params.packed()), params.switching_code, float(e0), float(ed0), dt, steps,
                    np.asarray(a, float), np.asarray(w, float), np.asarray(p, float), E, ED, S, U, make_scratch(1))
    n = last + 1
    return np.arange(n) * dt, E[:n], ED[:n], S[:n], U[:n]
