"""The force-law registry: every law registers itself once, every law table is derived from it.

A law file ends with one ``register(cls, twin=..., sweep=...)`` call (or uses it as a class
decorator).  The entry carries

* ``kind``: the name :func:`core.force.controllers.make_force_controller` knows it by;
* ``cls``: the :class:`core.force.law.KernelForceLaw` subclass (``compiled_step``, ``layout``);
* ``twin``: ``"module:attribute"`` of its readable twin (imported on use: the twins need torch);
* ``sweep``: the reading options that select it, ``{axis: {option: law parameters or None}}``
  (``paper_repro.sweep.apply`` reads them through :func:`sweep_options`).

Derived from it (no hand-kept table anywhere else): ``LAWS`` of :mod:`core.force.controllers`
(:data:`LAWS`, a live read-only view), the laws the fused hybrid kernel runs
(:func:`core._hybrid_kernel.fused_step`: any registered law) and the laws the compiled 1-DOF
loop runs (``backends.reference.force1d_kernel.law_of``: any registered law).

**How a kernel takes the law** (measured, see docs/ARCHITECTURE.md "Layouts and laws"): a numba
dispatcher passed as an argument is typed by identity (recompiled in every process, 7.5 us per
call); a first-class ``FunctionType`` argument is cached but costs ~70 us per call from Python
(the dispatcher -> address conversion).  So :func:`specialise` builds, per registered law, its
own copy of a kernel *template* in which the global name ``_FORCE_STEP`` is the law's compiled
step: a direct call (no dispatch, no flag), cached on disk by numba under a name made of the
law's kind and a digest of its step's code (a changed step gets a new cache entry).
"""
from __future__ import annotations

import hashlib
import re
import types
from collections.abc import Mapping
from dataclasses import dataclass, field

from core.errors import InvalidParameter

__all__ = ["LawEntry", "register", "unregister", "entry", "entry_of", "LAWS", "sweep_options", "specialise",
           "twin_class", "FORCE_STEP_NAME"]

#: the global name a kernel template calls the law's compiled step by (see :func:`specialise`)
FORCE_STEP_NAME = "_FORCE_STEP"


def _own_step(cls):
    for c in cls.__mro__:
        if "compiled_step" in vars(c):
            return vars(c)["compiled_step"]
    return None


@dataclass(frozen=True)
class LawEntry:
    """One registered force law (see the module docstring)."""

    kind: str
    cls: type
    twin: str | None = None
    sweep: Mapping = field(default_factory=dict)

    @property
    def step(self):
        """The law's compiled step (a numba dispatcher), or None for a family entry (``avic_net``)."""
        return _own_step(self.cls)


_REGISTRY: dict[str, LawEntry] = {}


def register(cls=None, *, twin: str | None = None, sweep: Mapping | None = None):
    """Register the force-law class ``cls`` under ``cls.kind`` (usable as a decorator, with or without
    keywords).  Registering the same class again is a no-op; another class under a taken kind raises."""
    if cls is None:
        return lambda c: register(c, twin=twin, sweep=sweep)
    kind = getattr(cls, "kind", None)
    if not isinstance(kind, str) or not kind:
        raise InvalidParameter("kind", kind, "a non-empty str class attribute of the law")
    step = _own_step(cls)
    if step is not None and not hasattr(step, "py_func"):
        raise InvalidParameter("compiled_step", step, "a numba njit function (buf, f_meas, x_m, xd_m, f_d) -> x_c")
    sw = {} if sweep is None else {str(a): dict(o) for a, o in dict(sweep).items()}
    for axis, opts in sw.items():
        for opt in opts:
            other = _by_option(axis, opt)
            if other is not None and other.kind != kind:
                raise InvalidParameter(f"sweep[{axis!r}][{opt!r}]", kind, f"an option no other law takes "
                                       f"({other.kind!r} has it)")
    old = _REGISTRY.get(kind)
    if old is not None:
        if old.cls is not cls:
            raise InvalidParameter("kind", kind, "a kind not registered yet (taken by "
                                   f"{old.cls.__module__}.{old.cls.__qualname__})")
        return cls
    _REGISTRY[kind] = LawEntry(kind, cls, twin, types.MappingProxyType(sw))
    return cls


def unregister(kind: str) -> LawEntry:
    """Remove ``kind`` from the registry (tests, plugins replacing a law); returns its entry."""
    return _REGISTRY.pop(entry(kind).kind)


def _by_option(axis: str, option: str) -> LawEntry | None:
    for e in _REGISTRY.values():
        if option in e.sweep.get(axis, {}):
            return e
    return None


def entry(kind: str) -> LawEntry:
    """The entry of ``kind`` (InvalidParameter naming the registered kinds otherwise)."""
    if kind not in _REGISTRY:
        raise InvalidParameter("kind", kind, "one of " + ", ".join(repr(k) for k in _REGISTRY))
    return _REGISTRY[kind]


def entry_of(law) -> LawEntry | None:
    """The entry of the law instance ``law`` if its exact class is registered with a compiled step, else None."""
    e = _REGISTRY.get(getattr(type(law), "kind", None))
    if e is None or e.cls is not type(law) or e.step is None:
        return None
    return e


class _Laws(Mapping):
    """``kind -> law class`` of every registered law (read-only, live: a law registered later appears)."""

    def __getitem__(self, kind):
        return _REGISTRY[kind].cls

    def __iter__(self):
        return iter(_REGISTRY)

    def __len__(self):
        return len(_REGISTRY)

    def __repr__(self):
        return f"LAWS({', '.join(_REGISTRY)})"


LAWS = _Laws()


def sweep_options(axis: str) -> dict:
    """``{option: (kind, law parameters or None)}`` of the sweep axis ``axis`` over the registered laws."""
    return {opt: (e.kind, par) for e in _REGISTRY.values() for opt, par in e.sweep.get(axis, {}).items()}


def twin_class(kind: str):
    """The readable twin of ``kind`` (imported now: it may need torch), or None if none is registered."""
    import importlib

    e = entry(kind)
    if e.twin is None:
        return None
    mod, _, attr = e.twin.partition(":")
    return getattr(importlib.import_module(mod), attr)


def _digest(step) -> str:
    code = step.py_func.__code__
    h = hashlib.sha256()
    for part in (step.py_func.__module__, step.py_func.__qualname__, code.co_code, repr(code.co_consts),
                 repr(code.co_names)):
        h.update(part if isinstance(part, bytes) else part.encode())
    return h.hexdigest()[:12]


_SPECIALISED: dict = {}


def specialise(template, law: LawEntry, *, step=None, name: str = FORCE_STEP_NAME, **jit_options):
    """The numba-compiled copy of the Python function ``template`` in which the global ``name``
    (default ``_FORCE_STEP``) is ``step`` (default: ``law``'s compiled step; a kernel that calls another
    law-specialised kernel passes that one); one per (template, law, step), kept for the process,
    cached on disk by numba."""
    from numba import njit

    step = law.step if step is None else step
    if step is None:
        raise InvalidParameter("law", law.kind, "a registered law with a compiled step")
    key = (template, law.kind, step)
    if key not in _SPECIALISED:
        g = dict(template.__globals__)
        g[name] = step
        f = types.FunctionType(template.__code__, g, template.__name__, template.__defaults__,
                               template.__closure__)
        # the cache file's name: numba keys it on the qualname (globals are not in its index key)
        f.__qualname__ = f"{template.__qualname__}__{re.sub(r'[^0-9A-Za-z_]', '_', law.kind)}_{_digest(step)}"
        f.__module__ = template.__module__
        f.__doc__ = template.__doc__
        _SPECIALISED[key] = njit(cache=True, **jit_options)(f)
    return _SPECIALISED[key]
