"""The tracked size of ``results/`` by folder (issue 22: at most :data:`LIMIT_BYTES` tracked).

``python -m paper_repro.results_size [--tree HEAD|worktree] [PATH]`` prints the bytes git tracks under
``PATH`` (default ``results``), per folder and in total, largest first: ``--tree HEAD`` (the default) reads
the committed tree's blob sizes (``git ls-tree -r -l``), ``--tree worktree`` the sizes on disk of the files
the index tracks (``git ls-files``), i.e. what the next commit would hold after a regeneration.  Exit 1
when the total is above the limit.

``python -m paper_repro.results_size --recode DIR`` rewrites a results folder (a copy: it takes no lock) with
the current writers, exactly: every trace re-encoded (:func:`paper_repro.trace_store.recode`, checked to
decode to the same values), the sweep's big tables as parquet (:func:`paper_repro.sweep.tables.convert`,
checked), every PNG as a palette PNG (:func:`core.png.palette_png`); it prints the bytes before and after.
That is how the projected size of a regeneration is measured without rerunning the run and the sweep.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path, PurePosixPath

from core._io import write_bytes
from core.png import palette_png
from paper_repro import trace_store
from paper_repro.sweep import tables

__all__ = ["LIMIT_BYTES", "tracked_sizes", "by_folder", "recode_folder", "main"]

LIMIT_BYTES = 15_000_000  # issue 22: results/ <= 15 MB tracked
ROOT = Path(__file__).resolve().parents[1]


def _git(*args: str, cwd: Path) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout


def tracked_sizes(path: str = "results", tree: str = "HEAD", repo: Path = ROOT) -> dict[str, int]:
    """{repo-relative file: bytes} of the files git tracks under ``path``: blob sizes of ``tree`` (a commit),
    or, for ``tree == "worktree"``, the on-disk sizes of the files the index tracks (missing files: 0)."""
    if tree == "worktree":
        names = [n for n in _git("ls-files", "-z", "--", path, cwd=repo).split("\0") if n]
        return {n: (os.path.getsize(repo / n) if (repo / n).is_file() else 0) for n in names}
    out = {}
    for line in _git("ls-tree", "-r", "-l", "-z", tree, "--", path, cwd=repo).split("\0"):
        if not line:
            continue
        meta, name = line.split("\t", 1)
        size = meta.split()[3]
        out[name] = int(size) if size.isdigit() else 0  # '-' for a submodule
    return out


def by_folder(sizes: dict[str, int]) -> list[tuple[str, int, int]]:
    """(folder, bytes, files) per folder holding tracked files, largest first (files directly in it)."""
    b, n = Counter(), Counter()
    for name, s in sizes.items():
        d = str(PurePosixPath(name).parent)
        b[d] += s
        n[d] += 1
    return sorted(((d, b[d], n[d]) for d in b), key=lambda x: (-x[1], x[0]))


def _bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def recode_folder(folder) -> tuple[int, int]:
    """(bytes before, bytes after) of rewriting ``folder`` with the current writers (see the module doc)."""
    folder = Path(folder)
    before = _bytes(folder)
    for p in sorted(folder.rglob("*.parquet")):
        if "cache" not in p.relative_to(folder).parts and trace_store.metadata(p):
            trace_store.recode(p)
    for d in sorted({p.parent for p in folder.rglob("robust.csv")}):
        tables.convert(d)
    for p in sorted(folder.rglob("*.png")):
        write_bytes(p, palette_png(p.read_bytes()))
    return before, _bytes(folder)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m paper_repro.results_size", description=__doc__.split("\n\n")[0])
    ap.add_argument("path", nargs="?", default="results")
    ap.add_argument("--tree", default="HEAD", help="a commit (default HEAD) or 'worktree'")
    ap.add_argument("--recode", metavar="DIR", help="rewrite the results folder DIR (a copy) with the current "
                    "writers and print its size before and after")
    a = ap.parse_args(argv)
    if a.recode:
        b0, b1 = recode_folder(a.recode)
        print(f"{a.recode}: {b0 / 1e6:.3f} MB -> {b1 / 1e6:.3f} MB")
        return 0 if b1 <= LIMIT_BYTES else 1
    sizes = tracked_sizes(a.path, a.tree)
    total = sum(sizes.values())
    for d, s, k in by_folder(sizes):
        print(f"{s / 1e6:8.3f} MB  {k:4d} files  {d}/")
    big = sorted(sizes.items(), key=lambda kv: -kv[1])[:5]
    print("largest: " + ", ".join(f"{n} {s / 1e6:.2f} MB" for n, s in big))
    print(f"{total / 1e6:8.3f} MB  {len(sizes):4d} files  total tracked under {a.path}/ ({a.tree}); "
          f"limit {LIMIT_BYTES / 1e6:g} MB")
    return 0 if total <= LIMIT_BYTES else 1


if __name__ == "__main__":
    sys.exit(main())
