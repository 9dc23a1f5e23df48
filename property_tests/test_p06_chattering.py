"""Property 6: chattering.  With ``fal`` (25) the torque chattering index
(:func:`core.metrics.chattering_index`, mean |second difference|) is below that with
``sgn``, and bounded by ``B(phi, dt) = 4 (m phi + n phi^kappa)`` plus the index of the
smooth disturbance compensation (``dt^2 max|d''|``): inside the boundary layer the
reaching term is at most ``m phi + n phi^kappa`` in magnitude.

1-DOF loop of ``_sim`` (kernel law, edd = a + d), 3 s, index over the last 1 s.
"""
from __future__ import annotations

import dataclasses

import _sim
import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from strategies import bounded_disturbances, budget, floats, log_floats, nftsmc_gains

from core.metrics import chattering_index


def _ci(p, e0, ed0, dt, dist):
    t, e, ed, s, u = _sim.run(p, e0, ed0, dt, 3.0, dist)
    assert len(t) == int(round(3.0 / dt)) + 1, "diverged"
    w = t >= 2.0
    return chattering_index(t[w], u[w]), s[w]


@budget(ci=20, dev=100)
@given(nftsmc_gains(dof=1, K=(0.5, 10.0), mn=(1.0, 20.0), phi=(0.005, 0.1), gamma1_max=6.0),
       log_floats(1e-4, 1e-3), floats(-1.0, 1.0), floats(-1.0, 1.0), st.data())
def test_fal_chatters_less_than_sgn(p, dt, e0, ed0, data):
    """``CI(fal) < CI(sgn)`` (equal only when both are 0: no error, no disturbance) and
    ``CI(fal) <= 4 (m phi + n phi^kappa) + dt^2 sum|a_i| w_i^2``.
    Region: dt in [1e-4, 1e-3], phi in [0.005, 0.1], m, n in [1, 20], K in [0.5, 10],
    gamma1 <= 6, disturbance amplitude <= 0.5 (m phi + n phi^kappa)."""
    m, n, kap, phi = (float(getattr(p, a)[0]) for a in ("m", "n", "kappa", "phi"))
    dist = data.draw(bounded_disturbances(0.5 * (m * phi + n * phi ** kap)))
    ci_fal, _ = _ci(p, e0, ed0, dt, dist)
    ci_sgn, _ = _ci(dataclasses.replace(p, switching="sgn"), e0, ed0, dt, dist)
    a, w, _ = dist
    smooth = dt * dt * float(np.sum(np.abs(a) * w * w))
    assert ci_fal < ci_sgn or ci_sgn == 0.0 == ci_fal, (ci_fal, ci_sgn)
    assert ci_fal <= 4 * (m * phi + n * phi ** kap) + smooth, (ci_fal, m * phi + n * phi ** kap)
