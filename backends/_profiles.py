"""Engine profiles: how much of an engine's own behaviour a plant keeps.

* ``"normalised"`` (default): today's behaviour. Every engine is normalised to the
  same semi-implicit Euler, no engine damping or friction, and analytic contact
  unless ``Contact(mode="native")`` is asked for.
* ``"native"``: the normalised engine, but with its own joint friction
  (``native_friction=True``) and its own contact on the task surface: an analytic
  ``Contact`` is switched to ``mode="native"``.
* ``"defaults"``: the engine as a new user would configure it. Its default
  integrator, solver settings, damping, joint limits and collision are kept, with
  contact on. Only what torque control at ``dt`` needs is set. Each adapter's
  ``engine_settings()`` reads the values back, and docs/BACKENDS.md lists them.
"""
from __future__ import annotations

import dataclasses

from core.errors import InvalidParameter

PROFILES = ("normalised", "native", "defaults")


SEP = "@"  # "mujoco@native": the plant name of an engine under a profile (backends.make, paper_repro --profile)


class UnknownProfile(InvalidParameter):
    """No engine profile of that name; the message lists the profiles and suggests a close match."""


def check(profile) -> str:
    """``profile`` if it is one of :data:`PROFILES`, else :class:`UnknownProfile` with a "did you mean" hint."""
    if isinstance(profile, str) and profile in PROFILES:
        return profile
    import difflib

    close = difflib.get_close_matches(str(profile).lower(), PROFILES, n=1, cutoff=0.5)
    raise UnknownProfile("profile", profile, " or ".join(repr(p) for p in PROFILES),
                         f"did you mean {close[0]!r}?" if close else "")


def split(name: str) -> tuple[str, str | None]:
    """``"mujoco@native"`` -> ``("mujoco", "native")``; ``"mujoco"`` -> ``("mujoco", None)``."""
    engine, sep, profile = name.partition(SEP)
    return (engine, check(profile)) if sep else (engine, None)


def plant_name(engine: str, profile: str) -> str:
    """The plant name of ``engine`` under ``profile`` (``normalised`` is the bare engine name)."""
    return engine if check(profile) == "normalised" else f"{engine}{SEP}{profile}"


def resolve(profile, contact, native_friction):
    """(profile, contact, native_friction) after applying ``profile``.

    ``native_friction=None`` means "as the profile says" (False for normalised,
    True otherwise); an explicit value that contradicts the profile is an error.
    """
    check(profile)
    if native_friction is not None and not isinstance(native_friction, bool):
        raise InvalidParameter("native_friction", native_friction, "None, True or False")
    want = profile != "normalised"
    if native_friction is None:
        native_friction = want
    elif profile != "normalised" and native_friction is False:
        raise InvalidParameter("native_friction", native_friction, f"None or True with profile={profile!r} "
                               "(the engine's own friction is part of that profile)")
    if want and contact is not None and getattr(contact, "mode", None) == "analytic":
        contact = dataclasses.replace(contact, mode="native")
    return profile, contact, native_friction
