"""Seconds this process spent compiling numba kernels (issue 21 item 2: ``run`` prints it).

:func:`install` registers one listener on numba's ``numba:compile`` event; nested compilations
(a kernel compiling the kernels it calls) count once, in the outermost.  Loading a kernel from
the on-disk cache is not a compilation and is not counted.  :func:`seconds` is the running total
(per process: a pool worker reports its own, ``paper_repro.pipeline`` adds them up).
"""
from __future__ import annotations

import threading
import time

from numba.core import event

__all__ = ["install", "seconds", "kernels"]

_STATE = {"installed": False, "depth": 0, "t0": 0.0, "total": 0.0, "count": 0}
_LOCK = threading.Lock()


class _Timer(event.Listener):
    def on_start(self, ev) -> None:
        with _LOCK:
            if _STATE["depth"] == 0:
                _STATE["t0"] = time.perf_counter()
            _STATE["depth"] += 1

    def on_end(self, ev) -> None:
        with _LOCK:
            _STATE["depth"] -= 1
            _STATE["count"] += 1
            if _STATE["depth"] == 0:
                _STATE["total"] += time.perf_counter() - _STATE["t0"]


def install() -> None:
    """Start counting (idempotent)."""
    with _LOCK:
        if _STATE["installed"]:
            return
        _STATE["installed"] = True
    event.register("numba:compile", _Timer())


def seconds() -> float:
    """Wall seconds spent in (outermost) numba compilations since :func:`install`."""
    return float(_STATE["total"])


def kernels() -> int:
    """Kernel specialisations compiled since :func:`install` (nested ones included)."""
    return int(_STATE["count"])
