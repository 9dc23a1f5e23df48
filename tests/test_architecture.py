"""Layering rules: core/ never imports a simulator; nothing imports paper_repro."""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SIMULATORS = {"pybullet", "pybullet_data", "mujoco", "dartpy", "dart"}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    mods: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            mods.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            mods.add(node.module.split(".")[0])
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", "")) in (
                "import_module", "__import__"):
            for arg in node.args[:1]:
                if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                    mods.add(arg.value.split(".")[0])
    return mods


def _py_files(pkg: str) -> list[Path]:
    return sorted((ROOT / pkg).rglob("*.py"))


def test_core_has_python_files():
    assert len(_py_files("core")) >= 5


@pytest.mark.parametrize("path", _py_files("core"), ids=lambda p: str(p.relative_to(ROOT)))
def test_core_never_imports_a_simulator(path):
    assert not (_imports(path) & SIMULATORS), f"{path} imports a simulator"


@pytest.mark.parametrize("pkg", ["core", "backends"])
def test_nothing_depends_on_paper_repro(pkg):
    offenders = [p for p in _py_files(pkg) if "paper_repro" in _imports(p) or "property_tests" in _imports(p)]
    assert offenders == []


def test_backends_do_not_import_paper_or_property_tests():
    for p in _py_files("backends"):
        assert not (_imports(p) & {"paper_repro", "property_tests"})


def test_importing_core_loads_no_simulator():
    mods = sorted(p.relative_to(ROOT).with_suffix("").as_posix().replace("/", ".") for p in _py_files("core")
                  if p.name != "__main__.py")
    mods = [m[:-len(".__init__")] if m.endswith(".__init__") else m for m in mods]
    code = ("import sys\n" + "".join(f"import {m}\n" for m in mods)
            + f"bad = sorted(set(m.split('.')[0] for m in sys.modules) & set({sorted(SIMULATORS)!r}))\n"
            + "print(','.join(bad))\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == ""


@pytest.mark.skipif(not __import__("os").environ.get("HFPC_FORBID_SIMULATORS"),
                    reason="only in the simulator-free tox environment (HFPC_FORBID_SIMULATORS=1)")
def test_environment_really_has_no_simulator():
    """The `core` tox environment proves core and the reference plants work with no simulator installed."""
    import importlib.util

    import backends

    assert [m for m in ("mujoco", "pybullet", "dartpy") if importlib.util.find_spec(m)] == []
    assert backends.available() == ["reference"]
