"""Property 2: reaching.  With a matched disturbance below the robust gain, ``|s|``
enters the boundary layer ``|s| <= phi`` within the bound (35)/(36) computed from the gains.

Derivation used (equations.md (27)-(36)): on ``edd = a + d`` the NFTSMC law gives
``sdot = -Lambda (m s + n fal(s) - d)``, ``Lambda = k2 gamma2 |ed|^(gamma2-1)``.  With
``kappa = h`` and ``|d| <= rho (m phi + n phi^h)``, for ``|s| >= phi``:
``dV/dt <= -(1-rho) Lambda (m s^2 + n |s|^(1+h))``, so (36) holds with
``lambda1 = (1-rho) m Lambda_min``, ``lambda2 = (1-rho) n Lambda_min``, where
``Lambda_min`` is the minimum of Lambda over the reaching phase (the paper's
``lambda = min phi``; it is taken a posteriori from the trajectory, and the bound is
vacuous (infinite) when ed crosses 0 -- the gap noted under (32)).
"""
from __future__ import annotations

import math

import _sim
import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from strategies import bounded_disturbances, budget, floats, nftsmc_gains

from core.theory import nftsmc_reaching_time

DT = 1e-4
T_CAP = 10.0


@budget(ci=30, dev=150)
@given(nftsmc_gains(dof=1, K=(0.2, 10.0), mn=(0.5, 50.0), phi=(1e-3, 0.1), gamma1_max=6.0, h=(0.2, 0.9),
                    kappa_eq_h=True),
       floats(-1.0, 1.0), floats(-1.0, 1.0), floats(0.0, 0.9), st.data())
def test_enters_boundary_layer_within_36(p, e0, ed0, rho, data):
    """First time ``|s| <= phi`` is at most the (36) bound plus ``2 dt`` (dt = 1e-4).
    Region: gains of ``nftsmc_gains(K in [0.2, 10], m, n in [0.5, 50], phi in [1e-3, 0.1],
    gamma1 <= 6, h = kappa in [0.2, 0.9])``, |e0|, |ed0| <= 1, rho in [0, 0.9],
    smooth disturbances ``sum a_i sin(w_i t + p_i)`` with ``sum|a_i| <= d_max``."""
    m, n, h, phi = (float(getattr(p, a)[0]) for a in ("m", "n", "h", "phi"))
    d_max = rho * (m * phi + n * phi ** h)
    dist = data.draw(bounded_disturbances(d_max))
    t, e, ed, s, u = _sim.run(p, e0, ed0, DT, T_CAP, dist)
    assert len(t) == int(round(T_CAP / DT)) + 1, "diverged"
    inside = np.flatnonzero(np.abs(s) <= phi)
    k_hit = int(inside[0]) if inside.size else len(t) - 1
    if k_hit == 0:
        return
    lam = float(p.k2[0] * p.gamma2[0]) * np.abs(ed[:k_hit + 1]) ** (float(p.gamma2[0]) - 1.0)
    lam_min = float(np.min(lam))
    if lam_min <= 0.0:
        bound = math.inf
    else:
        bound = nftsmc_reaching_time([s[0]], (1 - rho) * m * lam_min, (1 - rho) * n * lam_min, h)
    if inside.size:
        assert t[k_hit] <= bound + 2 * DT, (t[k_hit], bound)
    else:
        assert bound >= T_CAP, (bound, "did not reach the layer in T_CAP")
