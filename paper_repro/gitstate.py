"""The committed state of a file (git blob hash at HEAD, dirty or not): the pre-registration entries of
the sweep (space.toml, calibration_set.toml) and of the tolerances (paper_repro/prereg.py)."""
from __future__ import annotations

import subprocess
from pathlib import Path

__all__ = ["blob_hash", "dirty"]


def blob_hash(path: Path) -> str:
    """git blob hash of ``path`` as committed (HEAD), or '' outside a repository."""
    path = Path(path).resolve()
    try:
        return subprocess.run(["git", "rev-parse", f"HEAD:./{path.name}"], cwd=path.parent, capture_output=True,
                              text=True, check=True).stdout.strip()
    except (subprocess.CalledProcessError, FileNotFoundError):
        return ""


def dirty(path: Path) -> bool:
    """True if ``path`` differs from HEAD (or is not committed)."""
    path = Path(path).resolve()
    try:
        r = subprocess.run(["git", "status", "--porcelain", "--", path.name], cwd=path.parent,
                           capture_output=True, text=True, check=True)
    except (subprocess.CalledProcessError, FileNotFoundError):
        return True
    return bool(r.stdout.strip()) or not blob_hash(path)
