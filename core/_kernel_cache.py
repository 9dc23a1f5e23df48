"""numba's on-disk kernel cache, keyed on the content of every kernel source (not only each kernel's own file).

numba's ``cache=True`` checks only the timestamp and size of the file that defines a kernel.  A kernel that
calls kernels of other files (the whole-run loop of ``core/compiled_loop.py`` inlines the hybrid stages of
``core/_hybrid_kernel.py``, the rigid-body terms of ``core/_rbd.py``, the laws' steps ...) would keep running
the old code of those files from a warm cache, with no error.  So the suite keys the cache on the content of
all of them, by layer (a package's kernels may call only its own and the lower layers', ``LAYERS``):
:func:`ensure_fresh` (run when ``core`` is imported) hashes, for each package, every ``.py`` file of it and of
the layers below, and when that digest differs from the package's stamp left by the last check, deletes the
package's cache files (the ``.nbi`` index and ``.nbc`` data files numba wrote for its sources, wherever
numba's cache locators put them: ``__pycache__`` beside the source, ``NUMBA_CACHE_DIR``, or the user-wide
cache) and writes the new stamp.  Those kernels then compile once, as on a fresh clone; an edit of
``paper_repro`` leaves ``core``'s kernels cached.  Costs ~20 ms per import.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["source_digest", "ensure_fresh", "STAMP_NAME", "LAYERS"]

ROOT = Path(__file__).resolve().parent.parent
#: the packages, lowest first: each may import (and its kernels call) only itself and those before it
LAYERS = ("core", "backends", "paper_repro", "property_tests")
STAMP_NAME = "hfpc-kernel-sources.sha256"


def _sources(packages) -> list[Path]:
    return sorted(p for pkg in packages for p in (ROOT / pkg).rglob("*.py") if "__pycache__" not in p.parts)


def source_digest(packages=LAYERS) -> str:
    """sha256 over the relative path and bytes of every ``.py`` file of ``packages``."""
    h = hashlib.sha256()
    for p in _sources(packages):
        h.update(p.relative_to(ROOT).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def _cache_dirs(py_file: Path) -> list[Path]:
    """Every directory numba's source-file locators may use for ``py_file``'s kernels."""
    from numba.core import caching, config

    def probe():  # a stand-in function: the locators read only its first line number
        pass

    out = [py_file.parent / "__pycache__"]
    for cls in (caching.UserProvidedCacheLocator, caching.UserWideCacheLocator):
        if cls is caching.UserProvidedCacheLocator and not config.CACHE_DIR:
            continue
        try:
            out.append(Path(cls(probe, str(py_file)).get_cache_path()))
        except Exception:  # noqa: BLE001 - a locator that cannot serve this file has no files to delete
            pass
    return out


def _stamp_path(package: str) -> Path:
    """The package's stamp, one per source tree: an installed copy and a checkout sharing ``NUMBA_CACHE_DIR``
    (a tox environment's tests that start ``PYTHONPATH=checkout`` subprocesses) each keep their own, instead of
    overwriting each other's and purging each other's kernels on every alternation."""
    from numba.core import config

    tree = hashlib.sha256(str(ROOT).encode()).hexdigest()[:12]
    base = Path(config.CACHE_DIR) if config.CACHE_DIR else ROOT / package / "__pycache__"
    return base / f"{package}.{tree}.{STAMP_NAME}"


def ensure_fresh() -> tuple[str, ...]:
    """Delete the numba cache files of every package whose sources or lower layers changed since the last
    check (module doc); returns those packages.  Never fails an import: an unwritable cache is numba's concern."""
    purged = []
    files = {pkg: [] for pkg in LAYERS}
    for p in _sources(LAYERS):
        files[p.relative_to(ROOT).parts[0]].append(p)
    h = hashlib.sha256()
    for pkg in LAYERS:  # one pass: after each package, h holds the digest of it and the layers below
        for p in files[pkg]:
            h.update(p.relative_to(ROOT).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
        if not (ROOT / pkg).is_dir():
            continue
        digest = h.copy().hexdigest()
        try:
            stamp = _stamp_path(pkg)
            if stamp.is_file() and stamp.read_text().strip() == digest:
                continue
            for src in files[pkg]:
                for d in {p for p in _cache_dirs(src) if p.is_dir()}:
                    for f in d.glob(src.stem + ".*.nb[ic]"):
                        f.unlink(missing_ok=True)
            stamp.parent.mkdir(parents=True, exist_ok=True)
            tmp = stamp.with_name(f"{stamp.name}.{os.getpid()}.tmp")
            tmp.write_text(digest + "\n")
            os.replace(tmp, stamp)
            purged.append(pkg)
        except OSError:
            continue
    return tuple(purged)
