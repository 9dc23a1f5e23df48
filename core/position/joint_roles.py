"""The paper's per-joint 6-vectors on an arm with n joints: the joint-role rule (issue 24, docs/ROBOT.md).

The paper's gains, disturbances and friction are written for its 6-joint arm (base, shoulder,
elbow, three wrist joints).  On an arm with ``n`` joints, joint ``i`` (0-based, from the base to
the wrist) takes the value of the paper's joint

    role(i, n) = ceil(5 i / (n - 1) - 1/2)          (n > 1; role(0, 1) = 0)

i.e. the paper joint at the nearest relative position along the chain, ties going to the base
side.  n = 6 is the identity (nothing changes).  n = 7 (Panda, Kinova Gen3):
``(0, 1, 2, 2, 3, 4, 5)`` (the extra upper-arm roll joint takes the elbow's values);
n = 5: ``(0, 1, 2, 4, 5)``.  A robot profile file (``--robot-profile``,
``paper_repro.robot_options``) may give ``roles`` instead.

:func:`extend` applies the roles to a vector, to a frozen parameter dataclass of
:mod:`core.params` (``NFTSMCParams``, ``DOBParams`` (diagonal ``Y`` only), ``PIDParams``,
``SMCParams``) or to :class:`core.plant_models.FrictionParams`: every per-joint 6-vector ``v``
becomes ``v[roles]`` and ``dof`` becomes ``n``.  With the identity roles the object itself is
returned (bitwise the 6-joint run).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from core.errors import InvalidParameter

__all__ = ["PAPER_DOF", "role_rule", "check_roles", "extend"]

PAPER_DOF = 6
_IDENTITY = tuple(range(PAPER_DOF))


def role_rule(n: int) -> tuple[int, ...]:
    """The paper joint (0..5) whose values joint ``i`` of an ``n``-joint arm takes (module doc)."""
    if not isinstance(n, int) or n < 1:
        raise InvalidParameter("dof", n, "an integer >= 1")
    if n == 1:
        return (0,)
    return tuple(int(math.ceil((PAPER_DOF - 1) * i / (n - 1) - 0.5)) for i in range(n))


def check_roles(roles, n: int) -> tuple[int, ...]:
    """``roles`` validated for an ``n``-joint arm: n integers in 0..5."""
    try:
        r = tuple(int(x) for x in roles)
        ok = len(r) == n and all(float(x) == int(x) for x in roles) and all(0 <= x < PAPER_DOF for x in r)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InvalidParameter("roles", roles, f"{n} integers in 0..{PAPER_DOF - 1} (the paper joint of each of the "
                               f"robot's {n} joints, base to wrist)")
    return r


def _vec(name, v, roles):
    a = np.asarray(v)
    if a.ndim == 1 and a.shape[0] == PAPER_DOF:
        return a[list(roles)].copy()
    if a.ndim == 2 and a.shape == (PAPER_DOF, PAPER_DOF):
        d = np.diag(a)
        if not np.array_equal(a, np.diag(d)):
            raise InvalidParameter(name, "a full matrix", "a diagonal matrix (only a diagonal extends by joint role)")
        return np.diag(d[list(roles)])
    return v


def extend(obj, roles):
    """``obj`` (a 6-vector or a per-joint parameter dataclass) on the arm of ``roles`` (module doc)."""
    roles = tuple(roles)
    if roles == _IDENTITY:
        return obj
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        kw = {}
        for f in dataclasses.fields(obj):
            if not f.init:
                continue
            kw[f.name] = len(roles) if f.name == "dof" else _vec(f.name, getattr(obj, f.name), roles)
        if "dof" not in kw:
            raise InvalidParameter("params", obj, "a per-joint parameter dataclass with a dof field")
        if obj.dof != PAPER_DOF:
            raise InvalidParameter("params", obj, f"the paper's {PAPER_DOF}-joint parameters")
        return type(obj)(**kw)
    a = np.asarray(obj, dtype=float)
    if a.shape != (PAPER_DOF,):
        raise InvalidParameter("vector", obj, f"a per-joint {PAPER_DOF}-vector")
    return a[list(roles)].copy()
