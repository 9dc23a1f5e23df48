"""The one atomic file writer and the one folder swap of the suite.

* :func:`write_bytes` / :func:`write_text` / :func:`write_json` / :func:`write_with`: a file is written
  to a temporary file in its folder and moved into place with ``os.replace``, so an interrupted
  write never leaves a half-written file or destroys the previous one.
* :func:`staged` (a context manager): a command writing a *folder* writes into a temporary folder
  next to it (``.NAME.tmp-*``) and :meth:`Stage.commit` swaps it in whole (rename the old folder
  aside, rename the new one in, delete the old one; SIGINT/SIGTERM are held back for those few
  renames).  The commit refuses, unless ``force``, to drop a top-level entry of the old folder the
  new set does not hold (:class:`WouldLose`, naming the entries; the new set is then kept and
  named).  A folder is locked for its writer's whole life (:func:`output_lock`: ``.NAME.lock``
  next to it, holding the writer's pid and host); a second writer gets :class:`OutputLocked` naming it.
  A lock of this host whose pid is gone (a killed writer) is taken over; a lock written on another host
  (a shared filesystem) is refused with one line naming the host, pid and lock file and how to remove
  it, never broken (its pid cannot be checked from here).

Used by ``run`` (paper_repro.pipeline), ``run --reading`` (sweep/best_run.py), ``sweep``
(sweep/run.py, its cache entries and outputs), ``profiles``, the benchmarks' ``--json`` files and
the calibration cache.
"""
from __future__ import annotations

import contextlib
import json
import os
import shlex
import shutil
import signal
import socket
import tempfile
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

from core.errors import HfpcError

__all__ = ["write_json", "write_text", "write_bytes", "write_with", "staged", "Stage", "output_lock",
           "OutputLocked", "WouldLose", "publish_mode"]


class OutputLocked(HfpcError, RuntimeError):
    """Another live process is writing the same output folder."""


class WouldLose(HfpcError, ValueError):
    """Replacing the folder would drop (or shrink) what this command did not write; ``--force`` allows it."""


def write_with(path, write: Callable[[str], None]) -> None:
    """``write(tmp_path)`` fills a temporary file next to ``path``, which then replaces ``path`` atomically.
    (For writers that want a file name: ``DataFrame.to_csv``, ``Figure.savefig``.)  The temporary name
    keeps ``path``'s suffix so format-guessing writers see it."""
    path = os.fspath(path)
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=f".{os.path.basename(path)}.", suffix=".tmp" + os.path.splitext(path)[1])
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a published file is 0644 by default
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_bytes(path, data: bytes) -> None:
    def w(tmp):
        with open(tmp, "wb") as f:
            f.write(data)
    write_with(path, w)


def write_text(path, text: str, newline: str | None = None) -> None:
    def w(tmp):
        with open(tmp, "w", newline=newline) as f:
            f.write(text)
    write_with(path, w)


def write_json(path, data, indent: int | None = 2, default=None) -> None:
    """``json.dump(data, indent=indent, sort_keys=True)`` + newline to ``path``, atomically."""
    def w(tmp):
        with open(tmp, "w") as f:
            json.dump(data, f, indent=indent, sort_keys=True, default=default)
            f.write("\n")
    write_with(path, w)


def _umask() -> int:
    um = os.umask(0)
    os.umask(um)
    return um


def publish_mode(folder) -> None:
    """mkdtemp creates 0700: every folder of a published set gets 0777 & ~umask (0755 by default)."""
    mode = 0o777 & ~_umask()
    for d in (Path(folder), *(p for p in Path(folder).rglob("*") if p.is_dir() and not p.is_symlink())):
        os.chmod(d, mode)


# ------------------------------------------------------------------ locks
def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, another user's
        return True
    return True


def lock_path(out) -> Path:
    out = Path(out).absolute()
    return out.with_name(f".{out.name}.lock")


@contextlib.contextmanager
def output_lock(out, what: str = "") -> Iterator[Path]:
    """Hold ``.NAME.lock`` next to ``out`` (pid and command inside) while the block runs.  Re-entrant
    within one process (``profiles`` holds its folder while ``run`` writes a sub-folder)."""
    p = lock_path(out)
    p.parent.mkdir(parents=True, exist_ok=True)
    key = str(p)
    if _HELD.get(key):
        _HELD[key] += 1
        try:
            yield p
        finally:
            _HELD[key] -= 1
        return
    for _ in range(3):
        try:
            fd = os.open(p, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                holder = json.loads(p.read_text() or "{}")
            except (OSError, ValueError):
                holder = {}
            pid, host = holder.get("pid"), holder.get("host")
            if isinstance(host, str) and host and host != _HOST:  # its pid cannot be checked from here
                raise OutputLocked(f"{str(Path(out))!r} is locked by pid {pid} on host {host!r}"
                                   + (f" ({holder['command']})" if holder.get("command") else "")
                                   + f", not this host ({_HOST!r}), so it is never broken from here; if that "
                                     f"writer is gone, remove the lock file: rm {shlex.quote(str(p))}") from None
            if isinstance(pid, int) and pid != os.getpid() and _alive(pid):
                raise OutputLocked(f"{str(Path(out))!r} is being written by another process (pid {pid}"
                                   + (f", {holder['command']}" if holder.get("command") else "")
                                   + f"; lock file {str(p)!r}): wait for it, or remove the lock file if that "
                                     "process is gone") from None
            with contextlib.suppress(FileNotFoundError):  # a writer that died: take its lock over
                p.unlink()
            continue
        with os.fdopen(fd, "w") as f:
            json.dump({"pid": os.getpid(), "host": _HOST, "command": what}, f)
        break
    else:  # pragma: no cover - three races in a row
        raise OutputLocked(f"could not take the lock {str(p)!r} of {str(Path(out))!r}")
    _HELD[key] = 1
    try:
        yield p
    finally:
        _HELD.pop(key, None)
        with contextlib.suppress(FileNotFoundError):
            p.unlink()


_HELD: dict[str, int] = {}
#: the host a lock names: a lock of another host is refused (its pid means nothing here), never broken
_HOST = socket.gethostname()


# ------------------------------------------------------------------ the folder swap
class Stage:
    """The temporary folder of :func:`staged`; write into :attr:`path`, then :meth:`commit`."""

    def __init__(self, out: Path, path: Path, force: bool, carry: tuple) -> None:
        self.out, self.path, self.force, self.carry = out, path, force, carry
        self.committed = False
        self.kept = False

    def lost(self) -> list[str]:
        """Top-level entries of the current folder the new set does not hold (carried ones excepted)."""
        if not self.out.is_dir():
            return []
        new = {p.name for p in self.path.iterdir()}
        return sorted(p.name + ("/" if p.is_dir() else "") for p in self.out.iterdir()
                      if p.name not in new and p.name not in self.carry)

    def commit(self) -> None:
        if self.out.exists() and not self.out.is_dir():
            raise WouldLose(f"{str(self.out)!r} is an existing file, not a folder; refusing to replace it")
        lost = self.lost()
        if lost and not self.force:
            self.kept = True
            more = f" and {len(lost) - 6} more" if len(lost) > 6 else ""
            raise WouldLose(f"replacing {str(self.out)!r} would delete {', '.join(lost[:6])}{more}, which this "
                            f"command did not write; the new set is kept in {str(self.path)!r}; give another "
                            "--out, or --force")
        publish_mode(self.path)
        old = self.out.with_name(f".{self.out.name}.old-{os.getpid()}")
        with _signals_held():
            if self.out.is_dir():
                for name in self.carry:  # e.g. the sweep's cache: moved into the new set, not rewritten
                    if (self.out / name).exists() and not (self.path / name).exists():
                        os.replace(self.out / name, self.path / name)
                os.replace(self.out, old)
            os.replace(self.path, self.out)
            self.committed = True
        shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def _signals_held():
    """SIGINT and SIGTERM wait until the renames of a swap are done (main thread, POSIX)."""
    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not threading.main_thread():
        yield
        return
    sigs = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def staged(out, *, force: bool = False, what: str = "", carry: tuple = ()) -> Iterator[Stage]:
    """Lock ``out``, give a temporary folder next to it; the caller fills it and calls ``commit()``.
    Without a commit (an error, an interrupt) the temporary folder is removed and ``out`` is untouched.
    ``carry``: names of ``out`` moved into the new set at the swap (not counted as lost)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with output_lock(out, what):
        st = Stage(out, Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent)), force, tuple(carry))
        try:
            yield st
        finally:
            if not st.committed and not st.kept:
                shutil.rmtree(st.path, ignore_errors=True)
