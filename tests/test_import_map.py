"""The import map of the tree, read from the AST (issue 23): no import cycle between the files of
``paper_repro``, ``core/force`` and ``backends``, and few function-local imports of project modules
in ``paper_repro`` (each with a comment saying why).

Every ``import`` / ``from ... import`` statement counts (top level and inside functions), except the
ones under ``if __name__ == "__main__":`` (a script's entry, not an import of the module) and under
``if TYPE_CHECKING:``.  ``from pkg import name`` is an edge to ``pkg/name.py`` when that is a module,
else to ``pkg`` itself.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROJECT = ("core", "backends", "paper_repro", "property_tests")
#: the packages whose files must form no import cycle
ACYCLIC = ("paper_repro", "core/force", "backends")
#: function-local imports of project modules allowed in paper_repro (issue 23: from 159 to at most 20)
MAX_LOCAL = 20


def _files(pkg: str) -> list[Path]:
    return sorted(p for p in (ROOT / pkg).rglob("*.py") if "tests" not in p.relative_to(ROOT).parts)


def _module(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _skipped_blocks(tree) -> set[int]:
    """ids of the statements under ``if __name__ == "__main__":`` or ``if TYPE_CHECKING:``."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If):
            src = ast.unparse(node.test)
            if src in ("__name__ == '__main__'", "TYPE_CHECKING", "typing.TYPE_CHECKING"):
                out.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    return out


def imports(path: Path):
    """[(imported module, lineno, local: inside a function)] of the project imports of one file."""
    tree = ast.parse(path.read_text(), str(path))
    skip = _skipped_blocks(tree)
    local = {id(n) for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))
             for n in ast.walk(f)}
    me = _module(path)
    pkg = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                base = ".".join([*up, base] if base else up)
            names = [f"{base}.{a.name}" for a in node.names] + [base]
        else:
            continue
        names = [n for n in names if n.split(".")[0] in PROJECT]
        if names:
            out.append((names, node.lineno, id(node) in local))
    return out


def _resolve(names, known: dict[str, Path]) -> set[Path]:
    """The files of ``known`` a statement imports: ``pkg.mod`` if it is a module, else ``pkg``."""
    hit = [n for n in names if n in known]
    if not hit:
        return set()
    sub = [n for n in hit if n != names[-1]]  # ``from pkg import mod`` names a submodule
    return {known[n] for n in (sub or hit)}


def import_graph(pkgs) -> dict[Path, set[Path]]:
    known = {_module(p): p for pkg in pkgs for p in _files(pkg)}
    graph = {p: set() for p in known.values()}
    for p in graph:
        for names, _, _ in imports(p):
            graph[p] |= _resolve(names, known) - {p}
    return graph


def cycles(graph) -> list[list[Path]]:
    """The strongly connected components with more than one file (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _names(comp) -> list[str]:
    return [str(p.relative_to(ROOT)) for p in comp]


#: the packages whose cycles another change of issue 23 opens (core/force rooms and law registry; backends/base.py
#: <-> _contact_change.py): strict xfail, so the test fails (XPASS) once they are open and the mark must go
_OPENED_ELSEWHERE = pytest.mark.xfail(strict=True, reason="issue 23, core side: the core/force cycle (controllers -> "
                                      "avic_* -> avic_common -> controllers, controllers <-> reference) and "
                                      "backends/base.py <-> _contact_change.py are opened on another branch")


@pytest.mark.parametrize("pkg", ["paper_repro", pytest.param("core/force", marks=_OPENED_ELSEWHERE),
                                 pytest.param("backends", marks=_OPENED_ELSEWHERE)])
def test_no_import_cycle_between_files(pkg):
    found = cycles(import_graph((pkg,)))
    assert not found, f"import cycles in {pkg}: " + "; ".join(" <-> ".join(_names(c)) for c in found)


@_OPENED_ELSEWHERE
def test_no_import_cycle_across_the_three_packages():
    found = cycles(import_graph(ACYCLIC))
    assert not found, "import cycles: " + "; ".join(" <-> ".join(_names(c)) for c in found)


def local_imports(pkg="paper_repro"):
    """[(file, line)] of the function-local imports of project modules in ``pkg``."""
    return [(p, line) for p in _files(pkg) for _, line, local in imports(p) if local]


def test_few_function_local_project_imports_each_with_a_reason():
    found = local_imports()
    assert len(found) <= MAX_LOCAL, f"{len(found)} function-local project imports in paper_repro (at most " \
        f"{MAX_LOCAL}): " + ", ".join(f"{p.relative_to(ROOT)}:{n}" for p, n in found)
    for p, n in found:
        lines = p.read_text().splitlines()
        here = " ".join(lines[max(0, n - 2):n + 1])  # the line, or the one above it, says why
        assert "#" in here, f"{p.relative_to(ROOT)}:{n}: a function-local import without a '# why' comment"


def test_the_cycle_finder_finds_a_cycle(tmp_path):
    a, b, c = tmp_path / "a.py", tmp_path / "b.py", tmp_path / "c.py"
    assert cycles({a: {b}, b: {a}, c: {a}}) == [sorted([a, b])]
    assert cycles({a: {b}, b: {c}, c: set()}) == []
