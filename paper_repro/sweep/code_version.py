"""The sweep's code version: a hash of every source file the measured numbers depend on (its cache key and
the traces' provenance).  Kept apart from :mod:`paper_repro.sweep.engine` so that the trace store can
import it without a cycle."""
from __future__ import annotations

import hashlib
from pathlib import Path

from paper_repro.executor import ROOT

__all__ = ["code_version"]

#: what the measured numbers depend on (the verdict side, claims.csv and the report code, is not cached)
_CODE = ("core", "backends", "paper_repro/scenarios", "paper_repro/measure.py", "paper_repro/calibration.py",
         "paper_repro/data/calibration.json", "paper_repro/sweep/apply.py", "paper_repro/sweep/laws.py",
         "paper_repro/sweep/engine.py", "paper_repro/robot_task.py", "paper_repro/removal.py", "paper_repro/seeds.py",
         "paper_repro/windows.py")


def code_version(root: Path = ROOT) -> str:
    """Hash of the source files the measured numbers depend on (tests excluded)."""
    h = hashlib.sha256()
    files = []
    for name in _CODE:
        p = root / name
        files += sorted(x for x in p.rglob("*.py") if "tests" not in x.relative_to(root).parts) if p.is_dir() else [p]
    for p in files:
        h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:12]
