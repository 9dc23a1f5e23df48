"""Reference 6-DOF rigid-body plant: Pinocchio ABA at a fixed step.

Integration: semi-implicit (symplectic) Euler, ``qd += dt * qdd; q += dt * qd``,
the same scheme MuJoCo ("Euler"), PyBullet and DART use, so that trajectories of
all four plants can be compared step for step.  ``substeps`` splits each control
step into equal sub-steps with the torque held (zero-order hold).

The state is the suite's joint vector (angles; see :mod:`core.model`): a
continuous joint's angle is integrated directly and mapped to Pinocchio's
``(cos, sin)`` only for the ABA call, so it is never wrapped.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from backends.base import Plant
from core._validate import check_int
from core.errors import InvalidParameter

__all__ = ["ReferencePlant"]


class ReferencePlant(Plant):
    name = "reference"
    native_contact_supported = False

    def __init__(self, robot=None, dt: float = 1e-3, contact=None, *, friction=None, sensor=None,
                 substeps: int = 1, qd_max: float = 100.0, gravity=(0.0, 0.0, -9.81),
                 tool_frame: str | None = None, profile: str = "normalised") -> None:
        self.check_options(profile=profile, substeps=substeps)
        self.profile = profile
        super().__init__(robot, dt, contact, friction=friction, sensor=sensor, qd_max=qd_max, gravity=gravity,
                         tool_frame=tool_frame)
        self.substeps = int(substeps)
        self._pm = self.model.model
        self._pd = self._pm.createData()
        self._q = np.zeros(self.dof)
        self._qd = np.zeros(self.dof)

    @classmethod
    def check_options(cls, **options) -> None:
        """``profile`` is 'normalised' only, ``substeps`` an integer in [1, 1000] (and the base options)."""
        if "profile" in options and options["profile"] != "normalised":
            raise InvalidParameter("profile", options["profile"], "'normalised' (the reference plant is Pinocchio's "
                                   "ABA with semi-implicit Euler: it has no engine defaults, engine friction or "
                                   "native contact)")
        if "substeps" in options:
            check_int("substeps", options["substeps"], 1, 1000)
        super().check_options(**options)

    def _engine_reset(self, q, qd) -> None:
        self._q[:] = q
        self._qd[:] = qd

    def _engine_step(self, tau_total) -> None:
        h = self.dt / self.substeps
        cont = self.model.continuous
        if self.substeps == 1 and not cont:  # the same operations, fewer Python steps (the per-step callback)
            qd = self._qd
            qd += h * pin.aba(self._pm, self._pd, self._q, qd, tau_total)
            self._q += h * qd
            return
        for _ in range(self.substeps):
            qp = self.model.to_pinocchio(self._q) if cont else self._q
            qdd = pin.aba(self._pm, self._pd, qp, self._qd, tau_total)
            self._qd += h * qdd
            self._q += h * self._qd

    def _engine_q_qd(self):
        return self._q, self._qd

    def _engine_mass_matrix(self, q):
        return self.model.mass(q)

    def _engine_gravity(self, q):
        return self.model.gravity(q)

    def _engine_inverse_dynamics(self, q, qd, qdd):
        return self.model.inverse_dynamics(q, qd, qdd)

    def _engine_snapshot(self):
        return (self._q.copy(), self._qd.copy())

    def _engine_restore(self, snap) -> None:
        self._q[:] = snap[0]
        self._qd[:] = snap[1]

    def raw_step(self, tau_total) -> None:
        """The engine's own step alone (for ``backends.bench``): one ABA + Euler update, no adapter work."""
        self._engine_step(tau_total)

    def versions(self) -> dict:
        return {"pinocchio": pin.__version__}
