"""results/ stays small (issue 22): the committed tree's tracked results/ is at most 15 MB.

Reads the blob sizes of the files the committed tree (HEAD) tracks under results/ (`git ls-tree -l`), so an
untracked or ignored file (profiles traces, the sweep cache) never counts and a committed one always does.
`python -m paper_repro.results_size` prints the sizes by folder."""
from __future__ import annotations

import shutil
import subprocess

import pytest

from paper_repro import results_size


def _tracked():
    if shutil.which("git") is None:
        return {}
    try:
        return results_size.tracked_sizes("results", "HEAD")
    except subprocess.CalledProcessError:  # not a git checkout (an sdist, a tarball)
        return {}


def test_by_folder_sums_files_per_folder():
    rows = results_size.by_folder({"results/a.csv": 5, "results/sweep/b.parquet": 7, "results/sweep/c.png": 4})
    assert rows == [("results/sweep", 11, 2), ("results", 5, 1)]


def test_committed_results_are_at_most_15_mb():
    sizes = _tracked()
    if not sizes:
        pytest.skip("no git checkout with a committed results/")
    total = sum(sizes.values())
    top = ", ".join(f"{d} {b / 1e6:.2f} MB" for d, b, _ in results_size.by_folder(sizes)[:4])
    assert total <= results_size.LIMIT_BYTES, f"results/ tracks {total / 1e6:.2f} MB (> 15 MB): {top}"
