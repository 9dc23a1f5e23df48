"""Plant adapters behind one interface and one registry (Gymnasium-style).

>>> import backends
>>> plant = backends.make("reference", dt=1e-3)          # doctest: +SKIP
>>> backends.available()                                 # doctest: +SKIP
['reference', 'mujoco', 'pybullet', 'dart']

Entries are lazy: a simulator is imported only when its plant is made.  An
unknown name raises :class:`UnknownBackend` with a "Did you mean ...?" hint; a
missing simulator raises :class:`BackendNotInstalled` naming the pip extra.
"""
from __future__ import annotations

import difflib
import importlib
import importlib.util
from dataclasses import dataclass

from backends.base import (
    BackendNotInstalled,
    Contact,
    Plant,
    PlantDivergence,
    PlantState,
    UnknownBackend,
)

__all__ = [
    "make",
    "available",
    "registered",
    "spec",
    "Plant",
    "PlantState",
    "Contact",
    "PlantDivergence",
    "BackendNotInstalled",
    "UnknownBackend",
]


@dataclass(frozen=True)
class BackendSpec:
    name: str
    entry_point: str  # "module:Class"
    module: str | None  # simulator module whose presence makes the backend available
    extra: str | None  # pip extra that installs it
    description: str


_REGISTRY: dict[str, BackendSpec] = {
    s.name: s
    for s in (
        BackendSpec("reference", "backends.reference.rigid6:ReferencePlant", None, None,
                    "Pinocchio ABA, semi-implicit Euler (embedded default)"),
        BackendSpec("mujoco", "backends.mujoco_plant:MujocoPlant", "mujoco", "mujoco", "MuJoCo"),
        BackendSpec("pybullet", "backends.pybullet_plant:PyBulletPlant", "pybullet", "pybullet", "PyBullet"),
        BackendSpec("dart", "backends.dart_plant:DartPlant", "dartpy", "dart", "DART (dartpy)"),
    )
}


def registered() -> list[str]:
    """Every backend name, installed or not."""
    return list(_REGISTRY)


def spec(name: str) -> BackendSpec:
    if not isinstance(name, str):
        raise UnknownBackend(f"backend name must be a str, got {name!r}")
    try:
        return _REGISTRY[name]
    except KeyError:
        close = difflib.get_close_matches(name.lower(), _REGISTRY, n=2, cutoff=0.4)
        hint = f" Did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
        raise UnknownBackend(f"unknown backend {name!r}.{hint} Registered: {', '.join(_REGISTRY)}") from None


def _installed(s: BackendSpec) -> bool:
    return s.module is None or importlib.util.find_spec(s.module) is not None


def available() -> list[str]:
    """Names of the backends whose simulator is installed, in registry order."""
    return [n for n, s in _REGISTRY.items() if _installed(s)]


def _load(s: BackendSpec):
    if not _installed(s):
        raise BackendNotInstalled(s.name, s.module, s.extra)
    mod_name, cls_name = s.entry_point.split(":")
    return getattr(importlib.import_module(mod_name), cls_name)


def make(name: str, robot=None, dt: float = 1e-3, contact: Contact | None = None, **options) -> Plant:
    """Build the plant ``name`` for the URDF ``robot`` (default: the project's arm).

    ``options`` are the backend's own keyword arguments (``friction=``,
    ``sensor=``, ...); an unknown one raises ``TypeError``.
    """
    cls = _load(spec(name))
    return cls(robot, dt, contact, **options)


def versions(name: str) -> dict:
    """Versions of the engine behind ``name`` (without building a plant)."""
    s = spec(name)
    if not _installed(s):
        return {}
    if s.module is None:
        import pinocchio

        return {"pinocchio": pinocchio.__version__}
    from importlib.metadata import PackageNotFoundError, version

    dist = {"dartpy": "dartpy", "mujoco": "mujoco", "pybullet": "pybullet"}[s.module]
    try:
        return {dist: version(dist)}
    except PackageNotFoundError:  # pragma: no cover
        return {dist: "unknown"}
