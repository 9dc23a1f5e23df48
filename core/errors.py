"""Typed errors of hfpc-suite.

Every error raised for bad user input is a subclass of ``ValueError`` or
``TypeError`` and names the offending parameter, its value and what is allowed,
in the style of Hypothesis' ``internal/validation.py``.
"""
from __future__ import annotations

from typing import Any

__all__ = [
    "HfpcError",
    "InvalidParameter",
    "InvalidShape",
    "SimulationDiverged",
    "TaskOutOfReach",
]


class HfpcError(Exception):
    """Base class of every error raised on purpose by hfpc-suite."""


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 120 else text[:117] + "..."


class InvalidParameter(HfpcError, ValueError):
    """A parameter is outside its allowed range (or not finite, or badly shaped).

    Attributes
    ----------
    name : str
        The parameter's name, as the user spelled it (e.g. ``"gamma2"``).
    value : object
        The value that was given.
    allowed : str
        A human-readable statement of the allowed range, e.g. ``"1 < gamma2 < 2"``.
    """

    def __init__(self, name: str, value: Any, allowed: str, detail: str = "") -> None:
        self.name = name
        self.value = value
        self.allowed = allowed
        msg = f"invalid {name}={_short(value)}: allowed {allowed}"
        if detail:
            msg += f" ({detail})"
        super().__init__(msg)


class InvalidShape(InvalidParameter):
    """An array parameter has the wrong shape."""


class TaskOutOfReach(InvalidParameter):
    """A task target that a robot's tool frame cannot reach (raised before any simulation).

    Names the robot (URDF path), the tool frame, the target point (m, world) and the
    reach (m, from the first joint's origin)."""

    def __init__(self, robot: str, frame: str, target: Any, reach: float, detail: str = "") -> None:
        self.robot, self.frame, self.reach = robot, frame, float(reach)
        super().__init__("task target", target, f"a point that tool frame {frame!r} of {robot} can reach "
                         f"(reach {self.reach:.3f} m from its first joint)", detail)


class SimulationDiverged(HfpcError, RuntimeError):
    """A simulated quantity became non-finite or left its physical envelope.

    Raised instead of silently returning NaN.  ``backends`` subclasses this as
    ``PlantDivergence``.
    """

    def __init__(self, what: str, t: float | None = None, detail: str = "") -> None:
        self.what = what
        self.t = t
        msg = f"simulation diverged: {what}"
        if t is not None:
            msg += f" at t={t:.6g} s"
        if detail:
            msg += f" ({detail})"
        super().__init__(msg)
