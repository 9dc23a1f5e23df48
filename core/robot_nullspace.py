"""The posture target of the hybrid controller's null-space task on an arm with more than 6 joints.

Rule (ours, not the paper's; :mod:`core.hybrid` step 6): from the start pose, descend the
contact-compliance index ``c(q)`` on the start tool pose's self-motion manifold (gradient projection,
Liegeois 1977: steps ``-(I - J^+ J) grad c``, each projected back onto the tool pose by Newton) until
``c`` stops decreasing, a joint comes within ``margin`` of its limit, or the arc length reaches
``max_arc``; the configuration reached is ``q_post``.

``c(q) = |P J Y^-1 J^T w|``: ``w = (n, 0)`` the nominal contact wrench direction (the normal force
the hybrid controller regulates, at the tool point), ``Y`` the joint laws' disturbance-observer gain
(:class:`core.params.DOBParams`) and ``P`` the position-controlled task directions (the tangential
position, in m, and the three rotations, in rad; the normal is force-controlled).  Why this index:
with the DOB joint laws a contact torque ``tau = J^T w`` is estimated at the observer's rate, and the
integral of the joint acceleration it drives before the estimate catches up is ``Y^-1 tau`` whatever
``M(q)``; the tool's transient deflection is that joint motion mapped by ``J``.  Along the Panda's
grinding start manifold ``c`` and the simulated peak rotation error have the same shape
(docs/ROBOT.md, "n > 6").
"""
from __future__ import annotations

import numpy as np

from core._linalg import log3
from core.errors import InvalidParameter
from core.model import RobotModel

__all__ = ["compliance_index", "compliance_posture", "MARGIN", "MAX_ARC", "STEP"]

#: rad kept inside every joint limit (the margin of the Fig. 8 home poses, docs/ROBOT.md)
MARGIN = 0.15
#: joint-space length (rad) of one descent step, and the longest arc walked
STEP, MAX_ARC = 0.01, 1.0


def compliance_index(model: RobotModel, q, normal, Yinv) -> float:
    """``|P J Y^-1 J^T w|``, ``w = (normal, 0)`` (see the module doc)."""
    nrm = np.asarray(normal, dtype=float)
    J = model.jacobian(q)
    c = J @ (Yinv @ (J[:3].T @ nrm))
    t = c[:3] - (c[:3] @ nrm) * nrm
    return float(np.sqrt(t @ t + c[3:] @ c[3:]))


def _grad(model, q, normal, Yinv, h=1e-6):
    g = np.zeros(q.size)
    for k in range(q.size):
        e = np.zeros(q.size)
        e[k] = h
        g[k] = (compliance_index(model, q + e, normal, Yinv) - compliance_index(model, q - e, normal, Yinv)) / (2 * h)
    return g


def _onto_pose(model, q, p0, R0):
    e3 = np.zeros(3)
    for _ in range(20):
        p, R = model.fk(q)
        log3(R0 @ R.T, e3)
        err = np.concatenate([p0 - p, e3])
        if np.linalg.norm(err) < 1e-12:
            break
        q = q + np.linalg.pinv(model.jacobian(q)) @ err
    return q


def compliance_posture(model: RobotModel, q0, normal, Y, *, margin: float = MARGIN, step: float = STEP,
                       max_arc: float = MAX_ARC) -> np.ndarray:
    """The null-space task's posture target ``q_post`` for the start pose ``q0`` (the module doc's rule)."""
    q = np.asarray(q0, dtype=float).copy()
    if model.dof <= 6 or q.shape != (model.dof,):
        raise InvalidParameter("q0", q0, f"a configuration of an arm with more than 6 joints ({model.dof} here)")
    Yinv = np.linalg.inv(np.asarray(Y, dtype=float))
    p0, R0 = model.fk(q)
    lo, hi = model.lower + margin, model.upper - margin
    c = compliance_index(model, q, normal, Yinv)
    arc = 0.0
    while arc + step <= max_arc + 1e-12:
        J = model.jacobian(q)
        d = -(np.eye(q.size) - np.linalg.pinv(J) @ J) @ _grad(model, q, normal, Yinv)
        nd = float(np.linalg.norm(d))
        if nd < 1e-12:
            break
        qn = _onto_pose(model, q + step * d / nd, p0, R0)
        cn = compliance_index(model, qn, normal, Yinv)
        if cn >= c or np.any(qn < lo) or np.any(qn > hi):
            break
        q, c, arc = qn, cn, arc + step
    return q
