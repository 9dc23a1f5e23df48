"""Contact changes between steps (a moving or stiffening workpiece), for analytic and native contact."""
from __future__ import annotations

import dataclasses

import numpy as np

from backends._contact import is_plane
from core.errors import InvalidParameter

__all__ = ["change", "same_plane_point"]


def change(plant, old, new):
    """The contact ``plant`` uses from now on, after ``plant.contact = new``.

    Analytic contact changes freely.  The engine's own (native) contact is built with
    the plant, so under a profile that uses it (``native``, ``defaults``) an analytic
    ``Contact`` is switched to native, as at construction, and the change goes to the
    adapter's ``_engine_set_contact`` (a new k_e, b_e or point of the same plane).
    Switching native contact on or off mid-run is an ``InvalidParameter``, never
    silently ignored (the engine's contact geometry would stay where it was).
    """
    if (new is not None and new.mode == "analytic" and plant.native_contact_supported
            and getattr(plant, "profile", "normalised") != "normalised"):
        new = dataclasses.replace(new, mode="native")
    was = old is not None and old.mode == "native"
    now = new is not None and new.mode == "native"
    if was != now:
        built = "native" if was else "analytic or None"
        raise InvalidParameter("contact", "native" if now else (None if new is None else new.mode),
                               f"a contact of the kind the plant was built with ({built}): the engine's own "
                               f"contact on {plant.name!r} is created with the plant")
    if now:
        apply = getattr(plant, "_engine_set_contact", None)
        if apply is None:
            raise InvalidParameter("contact", new, f"the contact the plant was built with ({plant.name!r} cannot "
                                   "change its native contact mid-run)")
        apply(new)
    return new


def same_plane_point(old, new) -> np.ndarray:
    """The new plane's point, after checking that it is a plane with the old one's normal."""
    if not (is_plane(new.surface) and is_plane(old.surface)):
        raise InvalidParameter("contact", type(new.surface).__name__, "a Plane / InclinedPlane (native contact)")
    n0 = np.asarray(old.surface.normal(old.surface.point), dtype=np.float64)
    n1 = np.asarray(new.surface.normal(new.surface.point), dtype=np.float64)
    if not np.allclose(n0, n1, rtol=0.0, atol=1e-12):
        raise InvalidParameter("contact", n1.tolist(), f"a plane with the normal {n0.tolist()} of the one the plant "
                               "was built with (a native workpiece can move along it and stiffen, not turn)")
    return np.asarray(new.surface.point, dtype=np.float64)
