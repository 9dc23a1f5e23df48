"""Seconds this process spent compiling numba kernels (issue 21 item 2: ``run`` prints it).

:func:`install` registers one listener on numba's ``numba:compile`` event; nested compilations
(a kernel compiling the kernels it calls) count once, in the outermost.  Loading a kernel from
the on-disk cache is not a compilation and is not counted.  :func:`seconds` is the running total
(per process: a pool worker reports its own, ``paper_repro.pipeline`` adds them up).

:func:`claimed` / :func:`await_claim`: a process that compiles a kernel ahead for another (the cold-start
helper of ``paper_repro.precompile``) claims it, and the other waits for the cached result instead of compiling
the same kernel at the same time (numba's cache is race-safe, but both would pay the compilation).
"""
from __future__ import annotations

import contextlib
import os
import threading
import time

from numba.core import event

__all__ = ["install", "seconds", "kernels", "claimed", "await_claim", "CLAIM_WAIT_S"]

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


# ------------------------------------------------------------------ claims: one compiler per kernel
#: the longest :func:`await_claim` waits for another process's compilation of a kernel
CLAIM_WAIT_S = 300.0


def _claim_file(disp) -> str | None:
    try:
        return disp._cache._cache_file._index_path + ".claim"
    except AttributeError:  # another numba's internals, or no on-disk cache
        return None


@contextlib.contextmanager
def claimed(disp):
    """While the block runs, a file next to ``disp``'s cache index says this process is compiling it (a helper,
    ``paper_repro.precompile``), so that :func:`await_claim` in another process waits instead of compiling the same
    kernel a second time."""
    path = _claim_file(disp)
    made = False
    if path is not None:
        for _ in range(2):
            try:
                os.makedirs(os.path.dirname(path), exist_ok=True)
                with open(path, "x") as f:
                    f.write(str(os.getpid()))
                made = True
                break
            except FileExistsError:  # a live claim stands; a dead process's is removed and taken over
                if _alive(path):
                    break
                with contextlib.suppress(OSError):
                    os.remove(path)
            except OSError:  # not writable: compile anyway, unclaimed
                break
    try:
        yield
    finally:
        if made:
            with contextlib.suppress(OSError):
                os.remove(path)


def _alive(path: str) -> bool:
    try:
        with open(path) as f:
            pid = int(f.read().strip() or 0)
        os.kill(pid, 0)
        return pid != os.getpid()
    except (OSError, ValueError):
        return False


def await_claim(disp) -> float:
    """If another live process claimed ``disp`` (:func:`claimed`) and this process has not compiled it, wait until
    that process's cache index appears or its claim goes (at most :data:`CLAIM_WAIT_S`); returns the seconds waited.
    Warm (the kernel compiled or loaded here already, or no claim file) this is one ``stat``."""
    if disp.overloads:
        return 0.0
    path = _claim_file(disp)
    if path is None or not os.path.exists(path):
        return 0.0
    index = path[:-len(".claim")]
    a = time.perf_counter()
    end = a + CLAIM_WAIT_S
    while time.perf_counter() < end and not os.path.exists(index) and os.path.exists(path) and _alive(path):
        time.sleep(0.1)
    return time.perf_counter() - a
