"""numba's disk cache is keyed on the content of every kernel source (core/_kernel_cache.py).

The end-to-end case in a subprocess: a cached kernel ``f`` (file a.py) that calls ``g`` (file b.py); ``g``
changes; numba alone keeps returning the old ``g``'s value from the cache, :func:`ensure_fresh` makes the next
process compile the new one.
"""
from __future__ import annotations

import ast
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from core import _kernel_cache as kc

CHILD = textwrap.dedent("""
    import sys
    from pathlib import Path
    root = Path(sys.argv[1])
    sys.path.insert(0, str(root))
    if sys.argv[2] == "guard":
        from core import _kernel_cache as kc
        kc.ROOT, kc.LAYERS = root, ("pkg",)
        kc.ensure_fresh()
    from pkg.a import f
    print(f(1.0))
""")


def _write(root: Path, g_value: float) -> None:
    pkg = root / "pkg"
    pkg.mkdir(exist_ok=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "b.py").write_text(f"from numba import njit\n\n\n@njit(cache=True)\ndef g(x):\n    return x + {g_value}\n")
    (pkg / "a.py").write_text("from numba import njit\n\nfrom pkg.b import g\n\n\n@njit(cache=True)\n"
                              "def f(x):\n    return g(x) * 2.0\n")


def _run(root: Path, mode: str) -> str:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}  # the in-tree __pycache__ cache
    env["PYTHONPATH"] = str(Path(kc.__file__).resolve().parent.parent)
    out = subprocess.run([sys.executable, "-c", CHILD, str(root), mode], env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_a_changed_callee_in_another_file_is_recompiled(tmp_path):
    for mode, after in (("plain", "4.0"), ("guard", "22.0")):  # f(1) = (1 + g) * 2: g = 1, then g = 10
        root = tmp_path / mode
        root.mkdir()
        _write(root, 1.0)
        assert _run(root, mode) == "4.0"
        assert list((root / "pkg" / "__pycache__").glob("a.*.nbi"))  # f's cache written
        _write(root, 10.0)  # b.py changes; a.py does not
        assert _run(root, mode) == after, mode  # plain numba: the stale 4.0 from a.py's cache


def test_stamp_skips_an_unchanged_tree_and_deletes_only_the_changed_layers_kernels(tmp_path, monkeypatch):
    low, high = tmp_path / "low", tmp_path / "high"
    for d in (low, high):
        (d / "__pycache__").mkdir(parents=True)
        (d / "m.py").write_text("x = 1\n")
    monkeypatch.setattr(kc, "ROOT", tmp_path)
    monkeypatch.setattr(kc, "LAYERS", ("low", "high"))
    monkeypatch.setattr(kc, "_stamp_path", lambda pkg: tmp_path / f"{pkg}.stamp")
    k_low, k_high = low / "__pycache__" / "m.k-3.py311.nbi", high / "__pycache__" / "m.k-3.py311.nbc"
    other = low / "__pycache__" / "mx.k-3.py311.nbi"  # mx.py is not a source: not this tree's kernel
    for f in (k_low, k_high, other):
        f.write_text("")
    assert kc.ensure_fresh() == ("low", "high") and not k_low.exists() and not k_high.exists() and other.exists()
    k_low.write_text("")
    k_high.write_text("")
    assert kc.ensure_fresh() == () and k_low.exists() and k_high.exists()  # same sources: nothing deleted
    (high / "m.py").write_text("x = 2\n")  # the upper layer changes: only its kernels go
    assert kc.ensure_fresh() == ("high",) and k_low.exists() and not k_high.exists()
    (low / "m.py").write_text("x = 2\n")  # the lower layer changes: both (the upper may call it)
    k_high.write_text("")
    assert kc.ensure_fresh() == ("low", "high") and not k_low.exists() and not k_high.exists()


def test_every_numba_kernel_lives_in_a_hashed_layer():
    """Every package of this checkout that imports numba is one of LAYERS (else its kernels' callees could go
    stale in numba's cache)."""
    repo = Path(__file__).resolve().parent.parent
    found = []
    for pkg in sorted(d for d in repo.iterdir() if (d / "__init__.py").is_file() or d.name in kc.LAYERS):
        if pkg.name in kc.LAYERS or pkg.name == "tests":
            continue
        for p in pkg.rglob("*.py"):
            tree = ast.parse(p.read_text())
            if any(isinstance(n, (ast.Import, ast.ImportFrom)) and "numba" in ast.dump(n) for n in ast.walk(tree)):
                found.append(p.relative_to(repo).as_posix())
    assert not found, f"numba kernels outside {kc.LAYERS}: {found} (add the package to core._kernel_cache.LAYERS)"
    assert all((repo / pkg).is_dir() for pkg in kc.LAYERS)


def test_two_trees_keep_their_own_stamps(tmp_path, monkeypatch):
    """An installed copy and a checkout of the same sources with one NUMBA_CACHE_DIR: checking one tree does not
    make the other look changed (no purge on every alternation)."""
    trees = []
    for name in ("site", "checkout"):
        root = tmp_path / name
        (root / "pkg").mkdir(parents=True)
        (root / "pkg" / "m.py").write_text("x = 1\n" if name == "site" else "x = 1\n# a checkout-only line\n")
        trees.append(root)
    monkeypatch.setattr(kc, "LAYERS", ("pkg",))
    from numba.core import config

    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path / "numba"))
    for root in trees:
        monkeypatch.setattr(kc, "ROOT", root)
        assert kc.ensure_fresh() == ("pkg",)  # first check of each tree
    for root in trees * 2:
        monkeypatch.setattr(kc, "ROOT", root)
        assert kc.ensure_fresh() == (), root  # then never again while its sources stay the same
