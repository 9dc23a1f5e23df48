"""The plant's contact description (:class:`Contact`), its state record (:class:`PlantState`) and the
plane test the adapters' native contact needs (:func:`is_plane`); re-exported by :mod:`backends.base`."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core._validate import as_float
from core.errors import InvalidParameter

__all__ = ["Contact", "PlantState", "is_plane"]


def is_plane(surface) -> bool:
    """Exactly a core.force.contact Plane / InclinedPlane (by name: importing core.force imports torch)."""
    t = type(surface)
    return t.__module__ == "core.force.contact" and t.__name__ in ("Plane", "InclinedPlane")



@dataclass(frozen=True)
class PlantState:
    t: float
    q: np.ndarray
    qd: np.ndarray


@dataclass(frozen=True)
class Contact:
    """Workpiece contact.

    ``surface`` is any object with ``contact_wrench(p, v, k_e, b_e) -> force on the
    workpiece (3,)`` and ``signed_distance(p) -> penetration (m, > 0 in contact)``
    (``core.force.contact.Plane``, ``InclinedPlane``, ``SplineSurface``).
    ``mode='analytic'``: spring-damper (38) computed here, identical on every
    engine.  ``mode='native'``: the engine's own soft contact with stiffness and
    damping mapped from ``k_e`` and ``b_e`` (see docs/BACKENDS.md and docs/backends/).
    """

    surface: object
    k_e: float = 3500.0
    b_e: float = 0.0
    mode: str = "analytic"

    def __post_init__(self) -> None:
        for name in ("k_e", "b_e"):
            v = as_float(name, getattr(self, name))
            if v < 0 or (name == "k_e" and v == 0):
                raise InvalidParameter(name, v, f"{'k_e > 0' if name == 'k_e' else 'b_e >= 0'}")
            object.__setattr__(self, name, v)
        if self.mode not in ("analytic", "native"):
            raise InvalidParameter("mode", self.mode, "'analytic' or 'native'")
        for meth in ("contact_wrench", "signed_distance"):
            if not callable(getattr(self.surface, meth, None)):
                raise InvalidParameter("surface", self.surface, f"an object with a {meth}() method")
