"""Module rule of the developers' guide: at most 500 lines per module in core, backends, paper_repro
and property_tests (import cycles: tests/test_import_map.py)."""
from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 500
PACKAGES = ("core", "backends", "paper_repro", "property_tests")


def _long(root: Path, pkg: str) -> dict:
    return {str(p.relative_to(root)): n for p in sorted((root / pkg).rglob("*.py"))
            if "__pycache__" not in p.parts and (n := len(p.read_text().splitlines())) > MAX_LINES}


@pytest.mark.parametrize("pkg", PACKAGES)
def test_modules_have_at_most_500_lines(pkg):
    assert _long(ROOT, pkg) == {}, f"modules over {MAX_LINES} lines"


def test_the_rule_sees_a_long_module(tmp_path):
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "long.py").write_text("x = 1\n" * (MAX_LINES + 1))
    (tmp_path / "pkg" / "short.py").write_text("x = 1\n" * MAX_LINES)
    assert _long(tmp_path, "pkg") == {"pkg/long.py": MAX_LINES + 1}
