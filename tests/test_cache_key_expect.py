"""The sweep cache key (paper_repro.sweep.cache.code_version) leaves out the ``expect`` column of claims.csv
(a record of the last run for ``run --check``, read by no job), and keeps every other column: a tolerance
edit is still a new key."""
from __future__ import annotations

import csv
import io
import shutil
from pathlib import Path

from paper_repro.sweep.cache import code_version

ROOT = Path(__file__).resolve().parents[1]


def _copy(tmp_path: Path) -> Path:
    root = tmp_path / "repo"
    for pkg in ("core", "backends", "paper_repro"):
        shutil.copytree(ROOT / pkg, root / pkg, ignore=shutil.ignore_patterns("__pycache__", "tests", "*.nbi",
                                                                              "*.nbc"))
    return root


def _edit(path: Path, column: str, value: str) -> None:
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    rows[0][column] = value
    out = io.StringIO()
    w = csv.DictWriter(out, fieldnames=list(rows[0].keys()), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    path.write_text(out.getvalue())


def test_expect_is_not_an_input_but_a_tolerance_is(tmp_path):
    root = _copy(tmp_path)
    claims = root / "paper_repro" / "claims.csv"
    before = code_version(root)
    _edit(claims, "expect", "fragile")
    assert code_version(root) == before, "recording expect changed the cache key"
    _edit(claims, "tolerance", "abs:123")
    assert code_version(root) != before, "a tolerance edit kept the cache key"
