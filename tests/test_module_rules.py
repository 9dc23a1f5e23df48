"""Module rules of the developers' guide: at most 500 lines per module, and no import cycle between
the files of ``core`` and ``backends`` (read from the AST: function-local imports count too).

An import ``from a.b import c`` is an edge to the module ``a/b/c.py`` when that file exists, else to
``a/b.py`` or ``a/b/__init__.py``; a package's ``__init__`` is *not* counted as imported by every
import of one of its submodules (Python runs it, but it is not a reference of the importing file)."""
from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 500
LINE_PACKAGES = ("core", "backends", "paper_repro", "property_tests")
ACYCLIC_PACKAGES = ("core", "backends")


def _files(pkg: str) -> list[Path]:
    return sorted(p for p in (ROOT / pkg).rglob("*.py") if "__pycache__" not in p.parts)


@pytest.mark.parametrize("pkg", LINE_PACKAGES)
def test_modules_have_at_most_500_lines(pkg):
    long = {str(p.relative_to(ROOT)): n for p in _files(pkg) if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert long == {}, f"modules over {MAX_LINES} lines: {long}"


def _module_file(dotted: str) -> Path | None:
    base = ROOT.joinpath(*dotted.split("."))
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    return None


def _edges(path: Path, packages: tuple) -> set[Path]:
    out: set[Path] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{a.name}" if _module_file(f"{node.module}.{a.name}") else node.module
                     for a in node.names]
        for name in names:
            if name.split(".")[0] in packages:
                f = _module_file(name)
                if f is not None and f != path:
                    out.add(f)
    return out


def _cycles(packages: tuple) -> list[list[str]]:
    graph = {p: _edges(p, packages) for pkg in packages for p in _files(pkg)}
    index: dict = {}
    low: dict = {}
    stack: list = []
    on: set = set()
    found: list = []
    counter = [0]

    def strong(v):  # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(str(w.relative_to(ROOT)))
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in graph:
        if v not in index:
            strong(v)
    return found


def test_no_import_cycle_between_files():
    assert _cycles(ACYCLIC_PACKAGES) == []


def test_cycle_finder_sees_a_cycle(tmp_path, monkeypatch):
    pkg = tmp_path / "cyc"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from cyc.b import g\n")
    (pkg / "b.py").write_text("from cyc import a\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    assert _cycles(("cyc",)) == [["cyc/a.py", "cyc/b.py"]]
