"""The sweep's code version: the cache key and the traces' provenance.  It is
:func:`paper_repro.sweep.cache.code_version`, the content of every input a job can read (every module and data
file of core/, backends/ and paper_repro/, URDFs and meshes, and the installed engine and numerics versions).
Kept apart from :mod:`paper_repro.sweep.engine` so that the trace store can import it without a cycle."""
from __future__ import annotations

from pathlib import Path

from paper_repro.executor import ROOT
from paper_repro.sweep.cache import code_version as _key

__all__ = ["code_version"]


def code_version(root: Path | None = None) -> str:
    """The content hash of every input a job can read (:func:`paper_repro.sweep.cache.code_version`)."""
    return _key(ROOT if root is None else root)
