"""Named layouts over flat float64 buffers (after dm_control's ``mujoco/index.py``).

Compiled kernels share state through flat ``float64`` buffers.  A :class:`Layout`
declares the fields of one buffer, in order, with their shapes; shapes may use
symbolic sizes (``"n"``, ``("n", 3, 3)``, ``"n*n"``) bound later with
:meth:`Layout.bind`.  Offsets are computed once, in one place:

* Python code gets named numpy views: ``views = bound.views(buf)``, ``views.q_d``;
* numba kernels get the bound offsets as an ``int64`` array ``off`` and the
  field's *index* as a compile-time constant (``Q_D = LAYOUT.index("q_d")``), and
  read ``buf[off[Q_D]:off[Q_D + 1]]`` (see :func:`field`, :func:`field2`).
  A layout without symbols also gives plain compile-time offsets
  (:meth:`Layout.offset`).

No literal offset into a shared buffer appears outside a layout declaration; a
test (``tests/test_layouts.py``) scans the kernels for them.
"""
from __future__ import annotations

import math
import re
from types import SimpleNamespace

import numpy as np
from numba import njit

from core.errors import InvalidParameter

__all__ = ["Layout", "BoundLayout", "field", "field2", "field3", "stack_offsets"]

_SYMBOL = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_EXPR = re.compile(r"^[A-Za-z0-9_ *+()]+$")


def _dim(name: str, d, dims: dict) -> int:
    """One dimension: an int, a symbol or a product/sum expression of symbols and ints."""
    if isinstance(d, (int, np.integer)) and not isinstance(d, bool):
        v = int(d)
    elif isinstance(d, str) and _EXPR.match(d):
        try:
            v = eval(d, {"__builtins__": {}}, dict(dims))  # noqa: S307 - restricted: symbols, ints, * + ( )
        except NameError as exc:
            raise InvalidParameter(f"layout {name!r} size", d, f"symbols bound in bind(): {sorted(dims)}") from exc
        if not isinstance(v, int):
            raise InvalidParameter(f"layout {name!r} size", d, "an integer expression")
    else:
        raise InvalidParameter(f"layout {name!r} size", d, "an int or an expression of symbols such as 'n*n'")
    if v < 0:
        raise InvalidParameter(f"layout {name!r} size", v, ">= 0")
    return v


class Layout:
    """An ordered declaration ``[(name, shape), ...]`` of the fields of one flat buffer.

    ``shape`` is an int, a symbolic size (``"n"``, ``"n*n"``) or a tuple of them.
    """

    def __init__(self, name: str, fields) -> None:
        self.name = str(name)
        self.fields: tuple[tuple[str, tuple], ...] = ()
        seen = set()
        out = []
        for item in fields:
            if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str)):
                raise InvalidParameter(f"layout {self.name!r} field", item, "a (name, shape) pair")
            fname, shape = item
            if not _SYMBOL.match(fname) or fname in seen:
                raise InvalidParameter(f"layout {self.name!r} field name", fname, "a unique identifier")
            seen.add(fname)
            shape = tuple(shape) if isinstance(shape, (tuple, list)) else (shape,)
            out.append((fname, shape))
        self.fields = tuple(out)
        self._index = {f: i for i, (f, _) in enumerate(self.fields)}
        self._bound: dict = {}

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f for f, _ in self.fields)

    def index(self, fname: str) -> int:
        """Position of a field in the order (for ``off[i]:off[i + 1]`` inside kernels)."""
        try:
            return self._index[fname]
        except KeyError:
            raise InvalidParameter(f"layout {self.name!r} field", fname, f"one of {list(self._index)}") from None

    def indices(self, *fnames: str) -> tuple[int, ...]:
        return tuple(self.index(f) for f in fnames)

    def bind(self, **dims: int) -> BoundLayout:
        """Bind the symbolic sizes and compute the offsets (memoised: a BoundLayout is immutable, its
        offsets read-only; a per-step caller such as the RNN's forward pass binds the same sizes again)."""
        key = tuple(sorted(dims.items()))
        try:
            return self._bound[key]
        except (KeyError, TypeError):
            pass
        b = self._bind(dims)
        try:
            self._bound[key] = b
        except TypeError:  # unhashable sizes: rejected by _bind already
            pass
        return b

    def _bind(self, dims: dict) -> BoundLayout:
        for k, v in dims.items():
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 0:
                raise InvalidParameter(f"layout {self.name!r} symbol {k}", v, "an integer >= 0")
        dims = {k: int(v) for k, v in dims.items()}
        shapes = []
        starts = [0]
        for fname, shape in self.fields:
            s = tuple(_dim(f"{self.name}.{fname}", d, dims) for d in shape)
            shapes.append(s)
            starts.append(starts[-1] + math.prod(s))
        return BoundLayout(self, dims, tuple(shapes), np.asarray(starts, dtype=np.int64))

    def offset(self, fname: str) -> int:
        """Compile-time offset of a field preceded only by fixed-size fields.

        Scalar headers at the start of a buffer get plain integer offsets this way
        (``H_FN = LAYOUT.offset("f_n")``, then ``buf[H_FN]`` in a kernel), even when
        later fields have symbolic sizes.
        """
        i = self.index(fname)
        o = 0
        for f, shape in self.fields[:i]:
            if not all(isinstance(d, (int, np.integer)) and not isinstance(d, bool) for d in shape):
                raise InvalidParameter(f"layout {self.name!r} field {fname!r}", f"after symbolic field {f!r}",
                                       "a field preceded only by fixed-size fields (or use bind())")
            o += math.prod(int(d) for d in shape)
        return o

    def offsets(self, *fnames: str) -> tuple[int, ...]:
        return tuple(self.offset(f) for f in fnames)

    def __repr__(self) -> str:
        return f"Layout({self.name!r}, {list(self.fields)!r})"


class BoundLayout:
    """A :class:`Layout` with its sizes bound: offsets, total size, named views."""

    def __init__(self, layout: Layout, dims: dict, shapes: tuple, off: np.ndarray) -> None:
        self.layout = layout
        self.dims = dims
        self.shapes = shapes
        self.off = off
        self.off.setflags(write=False)
        self.size = int(off[-1])

    def slice(self, fname: str) -> slice:
        i = self.layout.index(fname)
        return slice(int(self.off[i]), int(self.off[i + 1]))

    def offset(self, fname: str) -> int:
        return int(self.off[self.layout.index(fname)])

    def shape(self, fname: str) -> tuple:
        return self.shapes[self.layout.index(fname)]

    def alloc(self) -> np.ndarray:
        return np.zeros(self.size)

    def check(self, buf: np.ndarray) -> None:
        if not isinstance(buf, np.ndarray) or buf.dtype != np.float64 or buf.ndim != 1 or buf.shape[0] != self.size:
            raise InvalidParameter(f"{self.layout.name} buffer", getattr(buf, "shape", buf),
                                   f"a 1-D float64 array of size {self.size}")

    def view(self, buf: np.ndarray, fname: str) -> np.ndarray:
        """The named field of ``buf`` as a view with its declared shape (scalars: shape (1,))."""
        i = self.layout.index(fname)
        v = buf[int(self.off[i]):int(self.off[i + 1])]
        s = self.shapes[i]
        return v.reshape(s) if len(s) > 1 else v

    def views(self, buf: np.ndarray) -> SimpleNamespace:
        """Every field of ``buf`` as a named view."""
        self.check(buf)
        return SimpleNamespace(**{f: self.view(buf, f) for f in self.layout.names})

    def __repr__(self) -> str:
        return f"BoundLayout({self.layout.name!r}, {self.dims}, size={self.size})"


@njit(cache=True, inline="always")
def field(buf, off, i):
    """Field ``i`` of ``buf`` (1-D view) given the bound offsets ``off``."""
    return buf[off[i]:off[i + 1]]


@njit(cache=True, inline="always")
def field2(buf, off, i, rows, cols):
    """Field ``i`` of ``buf`` as a (rows, cols) view."""
    return buf[off[i]:off[i + 1]].reshape((rows, cols))


@njit(cache=True, inline="always")
def field3(buf, off, i, a, b, c):
    """Field ``i`` of ``buf`` as an (a, b, c) view."""
    return buf[off[i]:off[i + 1]].reshape((a, b, c))


def stack_offsets(*bound: BoundLayout) -> np.ndarray:
    """One read-only ``(len(bound), max fields + 1)`` int64 table of bound offsets.

    A kernel that reads several buffers takes this single argument and picks the
    row of each buffer by a module constant (``field(HS, OFF[ROW_HS], I)``): one
    argument instead of one per buffer, because numba's per-argument dispatch cost
    is what dominates a microsecond-scale call.  Rows are padded with their last offset.
    """
    width = max(b.off.shape[0] for b in bound)
    out = np.empty((len(bound), width), dtype=np.int64)
    for k, b in enumerate(bound):
        out[k, :b.off.shape[0]] = b.off
        out[k, b.off.shape[0]:] = b.off[-1]
    out.setflags(write=False)
    return out
