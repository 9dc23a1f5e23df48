"""Plant adapters behind one interface and one open registry (Gymnasium ``register`` / ``EnvSpec`` style).

>>> import backends
>>> plant = backends.make("reference", dt=1e-3)          # doctest: +SKIP
>>> backends.available()                                 # doctest: +SKIP
['reference', 'mujoco', 'pybullet', 'dart']

A backend is a :class:`BackendSpec` in the registry: a name, an entry point
``"module:Class"`` (a :class:`~backends.base.Plant` subclass), the simulator module
whose presence makes it available, the pip extra that installs it and the
distribution whose version :func:`versions` reports.  New plants are added with

* :func:`register` (``backends.register("myplant", "mypkg.plant:MyPlant", module="mysim",
  dist="mysim")``), from any module; or
* an entry point in the group ``hfpc.backends`` of a separately installed package
  (``[project.entry-points."hfpc.backends"] myplant = "mypkg.plant:MyPlant"``); its
  entry points are read once, the first time the registry is consulted.

Entries are lazy: a simulator is imported only when its plant is made.  An unknown
name raises :class:`UnknownBackend` with a "Did you mean ...?" hint; a missing
simulator raises :class:`BackendNotInstalled` naming the pip extra (or the
distribution, for a plant that is not part of hfpc-suite).
"""
from __future__ import annotations

import difflib
import importlib
import importlib.metadata
import importlib.util
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from backends import _profiles
from backends.base import (
    BackendNotInstalled,
    Contact,
    Plant,
    PlantDivergence,
    PlantState,
    UnknownBackend,
)
from core.errors import InvalidParameter

__all__ = [
    "register",
    "unregister",
    "registry",
    "registered",
    "available",
    "spec",
    "make",
    "versions",
    "BackendSpec",
    "ENTRY_POINT_GROUP",
    "Plant",
    "PlantState",
    "Contact",
    "PlantDivergence",
    "BackendNotInstalled",
    "UnknownBackend",
]

#: entry-point group read for plants provided by other distributions
ENTRY_POINT_GROUP = "hfpc.backends"


class _NotInstalledElsewhere(BackendNotInstalled):
    """A plant from another distribution whose simulator module is missing (no hfpc-suite extra to name)."""

    def __init__(self, name: str, module: str, dist: str | None) -> None:
        self.name, self.module, self.extra = name, module, None
        what = f"pip install '{dist}'" if dist else f"install the package that provides {module!r}"
        ImportError.__init__(self, f"backend {name!r} needs the Python module {module!r}, which is not installed; "
                             f"{what}")


@dataclass(frozen=True)
class BackendSpec:
    """One registered plant (Gymnasium's ``EnvSpec``).

    ``entry_point`` is ``"module:Class"`` (imported only by :meth:`load`) or the
    Plant class itself; ``module`` is the simulator module whose presence makes the
    backend available (``None``: always available); ``extra`` is the hfpc-suite pip
    extra that installs it; ``dist`` is the distribution whose version
    :func:`versions` reports; ``kwargs`` are default options of :func:`make`;
    ``profiles`` the engine profiles it supports (``backends._profiles``) and ``integrators``
    its other integrators (both read by ``backends.accuracy``).
    """

    name: str
    entry_point: str | Callable[..., Plant]
    module: str | None = None
    extra: str | None = None
    dist: str | None = None
    description: str = ""
    kwargs: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    profiles: tuple = ("normalised",)
    integrators: tuple = ()

    def installed(self) -> bool:
        return _module_installed(self.module)

    def load(self) -> Callable[..., Plant]:
        """The Plant class (imports the simulator)."""
        if not self.installed():
            if self.extra is not None:
                raise BackendNotInstalled(self.name, self.module, self.extra)
            raise _NotInstalledElsewhere(self.name, self.module, self.dist)
        if not isinstance(self.entry_point, str):
            return self.entry_point
        mod_name, attr = self.entry_point.split(":")
        return getattr(importlib.import_module(mod_name), attr)

    def make(self, robot=None, dt: float = 1e-3, contact: Contact | None = None, **options) -> Plant:
        return self.load()(robot, dt, contact, **{**self.kwargs, **options})


_REGISTRY: dict[str, BackendSpec] = {}
_PLUGINS_LOADED = False


def register(name: str, entry_point: str | Callable[..., Plant], *, module: str | None = None,
             extra: str | None = None, dist: str | None = None, description: str = "",
             kwargs: dict | None = None, override: bool = False, profiles: tuple = ("normalised",),
             integrators: tuple = ()) -> BackendSpec:
    """Add a plant to the registry and return its :class:`BackendSpec`.

    ``entry_point``: ``"package.module:PlantClass"`` (imported lazily) or a Plant
    class.  A name already registered raises ``InvalidParameter`` unless
    ``override=True``.
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise InvalidParameter("name", name, "a Python identifier such as 'mujoco'")
    for key, val in (("module", module), ("extra", extra), ("dist", dist)):
        if val is not None and (not isinstance(val, str) or not val):
            raise InvalidParameter(key, val, "None or a non-empty str")
    if isinstance(entry_point, str):
        mod_name, sep, attr = entry_point.partition(":")
        if not (sep and mod_name and attr.isidentifier() and all(p.isidentifier() for p in mod_name.split("."))):
            raise InvalidParameter("entry_point", entry_point, "'package.module:PlantClass'")
    elif not (isinstance(entry_point, type) and issubclass(entry_point, Plant)):
        raise InvalidParameter("entry_point", entry_point, "'package.module:PlantClass' or a subclass of "
                               "backends.base.Plant")
    profiles = tuple(_profiles.check(p) for p in profiles)
    if "normalised" not in profiles:
        raise InvalidParameter("profiles", profiles, "a tuple of profiles that includes 'normalised'")
    if not all(isinstance(i, str) and i for i in integrators):
        raise InvalidParameter("integrators", integrators, "a tuple of non-empty integrator names")
    if name in _REGISTRY and not override:
        raise InvalidParameter("name", name, "a name not registered yet (or override=True)")
    opts = _check_kwargs(name, entry_point, module, kwargs)
    s = BackendSpec(name, entry_point, module, extra, dist, str(description), MappingProxyType(opts), profiles,
                    tuple(integrators))
    _REGISTRY[name] = s
    return s


#: make()'s own arguments: never a registered default option
_RESERVED = ("robot", "dt", "contact")


def _module_installed(module: str | None) -> bool:
    """``module`` importable (None: always); a broken name (missing parent package) is False, never an error."""
    if module is None:
        return True
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def _plant_parameters(entry_point, module) -> dict | None:
    """``{keyword name: default}`` of the Plant's ``__init__`` (``_NO_DEFAULT`` where there is none or it
    is not a literal), without importing a simulator: the signature of a class, else the
    ``def __init__`` of the entry module's source (None: cannot be read, not checked).
    A string entry whose module does not exist is an error when its simulator is installed."""
    import ast
    import inspect

    if not isinstance(entry_point, str):
        params = inspect.signature(entry_point.__init__).parameters.values()
        if any(p.kind is p.VAR_KEYWORD for p in params):
            return None
        return {p.name: (_NO_DEFAULT if p.default is p.empty else p.default) for p in params
                if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD) and p.name != "self"}
    mod_name, _, attr = entry_point.partition(":")
    if not _module_installed(module):
        return None  # another distribution's plant whose simulator is missing: checked at make()
    try:
        spec_ = importlib.util.find_spec(mod_name)
    except (ImportError, ValueError):
        spec_ = None
    if spec_ is None:
        raise InvalidParameter("entry_point", entry_point, "'package.module:PlantClass' with an importable module",
                               f"module {mod_name!r} not found")
    if not spec_.origin or not spec_.origin.endswith(".py"):
        return None
    try:
        tree = ast.parse(open(spec_.origin, encoding="utf-8").read())
    except (OSError, SyntaxError, UnicodeDecodeError):
        return None
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name == attr:
            for f in node.body:
                if isinstance(f, ast.FunctionDef) and f.name == "__init__":
                    if f.args.kwarg is not None:
                        return None
                    pos = f.args.args
                    defaults = [None] * (len(pos) - len(f.args.defaults)) + list(f.args.defaults)
                    pairs = [*zip(pos, defaults), *zip(f.args.kwonlyargs, f.args.kw_defaults)]
                    return {a.arg: _literal(d) for a, d in pairs if a.arg != "self"}
            return None  # __init__ inherited: not read here
    raise InvalidParameter("entry_point", entry_point, "'package.module:PlantClass' naming a class of the module",
                           f"no class {attr!r} in {spec_.origin}")


_NO_DEFAULT = object()


def _literal(node):
    import ast

    if node is None:
        return _NO_DEFAULT
    try:
        return ast.literal_eval(node)
    except (ValueError, TypeError, SyntaxError):
        return _NO_DEFAULT


def _check_value(key: str, value, default) -> None:
    """A registered default option has the type of the plant's own default (bool, a real number, a str)."""
    import math

    if isinstance(default, bool):
        ok, what = isinstance(value, bool), "True or False"
    elif isinstance(default, (int, float)):
        ok = (not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
              and (isinstance(value, int) or not isinstance(default, int)))
        what = "an integer" if isinstance(default, int) else "a finite real number"
    elif isinstance(default, str):
        ok, what = isinstance(value, str), "a str"
    else:
        return  # None or a non-literal default: checked by the plant at make()
    if not ok:
        raise InvalidParameter(f"kwargs[{key!r}]", value, what, f"the plant's default is {default!r}")
    if key == "profile":
        _profiles.check(value)


def _import_plant(entry_point: str):
    """The Plant class of an installed string entry (imports its module: only for registered ``kwargs``)."""
    mod_name, _, attr = entry_point.partition(":")
    try:
        cls = getattr(importlib.import_module(mod_name), attr)
    except Exception as exc:  # noqa: BLE001 - any import-time failure of the entry's module is this one line
        raise InvalidParameter("entry_point", entry_point, "'package.module:PlantClass' that imports",
                               f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}") from None
    if not (isinstance(cls, type) and issubclass(cls, Plant)):
        raise InvalidParameter("entry_point", entry_point, "'package.module:PlantClass' naming a subclass of "
                               "backends.base.Plant", f"{attr} is {cls!r}")
    return cls


def _check_kwargs(name: str, entry_point, module, kwargs) -> dict:
    """Registered default options: a dict of known keyword names (not make()'s robot/dt/contact) whose values
    pass the plant's own checks.  Names come from the Plant's signature; values get the type of the plant's
    default and then the plant's :meth:`~backends.base.Plant.check_options` (the checks ``make()`` runs, so
    a keyword whose default is None is checked too).  With ``kwargs`` and an installed simulator the entry's
    module is imported here; a plugin whose simulator is missing gets the names and default types only."""
    if kwargs is not None and isinstance(entry_point, str) and _module_installed(module):
        _plant_parameters(entry_point, module)  # the entry resolves to a class of a module (without importing)
        entry_point = _import_plant(entry_point)
    known = _plant_parameters(entry_point, module)  # also: a string entry resolves to a class of a module
    if kwargs is None:
        return {}
    if not isinstance(kwargs, dict) or not all(isinstance(k, str) for k in kwargs):
        raise InvalidParameter("kwargs", kwargs, "None or a dict of keyword names to default values")
    clash = sorted(set(kwargs) & set(_RESERVED))
    if clash:
        raise InvalidParameter("kwargs", kwargs, "options other than robot, dt and contact (give those to "
                               "backends.make)", f"{', '.join(clash)} given")
    if known is not None:
        unknown = sorted(set(kwargs) - set(known))
        if unknown:
            raise InvalidParameter("kwargs", kwargs, f"keyword names of {name!r}'s plant: "
                                   + ", ".join(sorted(set(known) - set(_RESERVED))), f"unknown {', '.join(unknown)}")
        for k, v in kwargs.items():
            _check_value(k, v, known[k])
    if not isinstance(entry_point, str):
        entry_point.check_options(**kwargs)  # make()'s own checks: InvalidParameter naming the option
    return dict(kwargs)


def unregister(name: str) -> BackendSpec:
    """Remove ``name`` from the registry (tests, plugins replacing a plant); returns its spec."""
    s = spec(name)
    del _REGISTRY[name]
    return s


def _load_plugins() -> None:
    """Register the ``hfpc.backends`` entry points of installed distributions (once)."""
    global _PLUGINS_LOADED
    if _PLUGINS_LOADED:
        return
    _PLUGINS_LOADED = True
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        dist = ep.dist.name if getattr(ep, "dist", None) is not None else None
        if ep.name in _REGISTRY:
            warnings.warn(f"entry point {ep.name!r} = {ep.value!r} ({ENTRY_POINT_GROUP}, from {dist}) ignored: "
                          f"backend {ep.name!r} is already registered", stacklevel=3)
            continue
        try:  # a broken plugin is named once and left out; it never breaks the other plants
            register(ep.name, ep.value, module=ep.value.split(":")[0].split(".")[0], dist=dist,
                     description=f"plugin from {dist}" if dist else "plugin")
        except InvalidParameter as exc:
            warnings.warn(f"entry point {ep.name!r} = {ep.value!r} ({ENTRY_POINT_GROUP}, from {dist}) ignored: {exc}",
                          stacklevel=3)


def registry() -> MappingProxyType:
    """Read-only view ``name -> BackendSpec`` of every registered backend, installed or not."""
    _load_plugins()
    return MappingProxyType(_REGISTRY)


def registered() -> list[str]:
    """Every backend name, installed or not, in registration order."""
    return list(registry())


def spec(name: str) -> BackendSpec:
    if not isinstance(name, str):
        raise UnknownBackend(f"backend name must be a str, got {name!r}")
    reg = registry()
    try:
        return reg[name]
    except KeyError:
        close = difflib.get_close_matches(name.lower(), reg, n=2, cutoff=0.4)
        hint = f" Did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
        raise UnknownBackend(f"unknown backend {name!r}.{hint} Registered: {', '.join(reg)}") from None


def available() -> list[str]:
    """Names of the backends whose simulator is installed, in registry order."""
    return [n for n, s in registry().items() if s.installed()]


def make(name: str, robot=None, dt: float = 1e-3, contact: Contact | None = None, **options: Any) -> Plant:
    """Build the plant ``name`` for the URDF ``robot`` (default: the project's arm).

    ``options`` are the backend's own keyword arguments (``friction=``,
    ``sensor=``, ...); an unknown one raises ``TypeError``.  ``"mujoco@native"`` is
    ``make("mujoco", ..., profile="native")`` (the plant names of ``paper_repro run --profile``).
    """
    if isinstance(name, str) and _profiles.SEP in name:
        name, profile = _profiles.split(name)
        if "profile" in options and options["profile"] != profile:
            raise InvalidParameter("profile", options["profile"], f"{profile!r}, the profile named in the plant name")
        options["profile"] = profile
    return spec(name).make(robot, dt, contact, **options)


def versions(name: str) -> dict:
    """``{distribution: version}`` of the engine behind ``name``, from its spec (without building a plant)."""
    s = spec(name)
    if not s.installed() or s.dist is None:
        return {}
    try:
        return {s.dist: importlib.metadata.version(s.dist)}
    except importlib.metadata.PackageNotFoundError:
        return {s.dist: "unknown"}


register("reference", "backends.reference.rigid6:ReferencePlant", dist="pin",
         description="Pinocchio ABA, semi-implicit Euler (embedded default)")
_ALL = ("normalised", "native", "defaults")
register("mujoco", "backends.mujoco_plant:MujocoPlant", module="mujoco", extra="mujoco", dist="mujoco",
         description="MuJoCo", profiles=_ALL, integrators=("implicitfast", "RK4"))
register("pybullet", "backends.pybullet_plant:PyBulletPlant", module="pybullet", extra="pybullet", dist="pybullet",
         description="PyBullet", profiles=_ALL)
register("dart", "backends.dart_plant:DartPlant", module="dartpy", extra="dart", dist="dartpy",
         description="DART (dartpy)", profiles=_ALL)
