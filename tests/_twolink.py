"""Analytic 2-link planar arm (vertical plane) for position-loop tests.

Standard point-mass-at-link-centre model (Spong, Hutchinson & Vidyasagar):
``M qdd + C(q, qd) qd + G(q) = tau`` with Christoffel-symbol ``C`` so that
``Mdot - 2C`` is skew-symmetric.  Provides the ``terms(q, qd) -> (M, nle)`` method
the controller expects, plus ``mass_dot`` and a forward-dynamics helper.
"""
from __future__ import annotations

import numpy as np


class TwoLink:
    dof = 2

    def __init__(self, m1=1.0, m2=0.8, l1=0.5, l2=0.4, I1=0.02, I2=0.015, g=9.81):
        self.m1, self.m2, self.l1, self.l2, self.I1, self.I2, self.g = m1, m2, l1, l2, I1, I2, g
        self.lc1, self.lc2 = 0.5 * l1, 0.5 * l2
        self.a = I1 + I2 + m1 * self.lc1 ** 2 + m2 * (l1 ** 2 + self.lc2 ** 2)
        self.b = m2 * l1 * self.lc2
        self.d = I2 + m2 * self.lc2 ** 2

    def mass(self, q):
        c2 = np.cos(q[1])
        return np.array([[self.a + 2 * self.b * c2, self.d + self.b * c2],
                         [self.d + self.b * c2, self.d]])

    def mass_dot(self, q, qd):
        s2 = np.sin(q[1])
        x = -self.b * s2 * qd[1]
        return np.array([[2 * x, x], [x, 0.0]])

    def coriolis(self, q, qd):
        hh = -self.b * np.sin(q[1])
        return np.array([[hh * qd[1], hh * (qd[0] + qd[1])], [-hh * qd[0], 0.0]])

    def gravity(self, q):
        g, m1, m2 = self.g, self.m1, self.m2
        g1 = (m1 * self.lc1 + m2 * self.l1) * g * np.cos(q[0]) + m2 * self.lc2 * g * np.cos(q[0] + q[1])
        g2 = m2 * self.lc2 * g * np.cos(q[0] + q[1])
        return np.array([g1, g2])

    def terms(self, q, qd):
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        return self.mass(q), self.coriolis(q, qd) @ qd + self.gravity(q)

    def qdd(self, q, qd, tau, xi=None):
        """Forward dynamics of ``M qdd + C qd + G + xi = tau``."""
        M, nle = self.terms(q, qd)
        rhs = np.asarray(tau, dtype=float) - nle
        if xi is not None:
            rhs = rhs - xi
        return np.linalg.solve(M, rhs)
