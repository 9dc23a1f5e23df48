"""Helpers of the DART adapter: option validation and the native-contact workpiece."""
from __future__ import annotations

import numpy as np

from core._validate import as_float
from core.errors import InvalidParameter

DETECTORS = ("dart", "ode", "fcl", "bullet")


def _flag(name: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidParameter(name, value, "True or False")
    return bool(value)


def check_options(*, joint_limits, native_friction, collision_detector, workpiece_mass):
    jl = _flag("joint_limits", joint_limits)
    nf = _flag("native_friction", native_friction)
    if not isinstance(collision_detector, str) or collision_detector not in DETECTORS:
        raise InvalidParameter("collision_detector", collision_detector, " or ".join(repr(d) for d in DETECTORS))
    m = as_float("workpiece_mass", workpiece_mass)
    if not (1e-4 <= m <= 100.0):
        raise InvalidParameter("workpiece_mass", workpiece_mass, "1e-4 <= workpiece_mass <= 100 kg")
    return jl, nf, collision_detector, m


class NativeWorkpiece:  # filled in below
    pass
