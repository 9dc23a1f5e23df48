"""README command 1's code path on a clone-like copy (issue 21 item 1): the default ``run`` exits 0, never
replaces the committed results it cannot recompute, says where it wrote, and prints the comparison line.

The copy holds what a fresh clone has of ``results/`` (its ``claims.csv`` and ``run.json``); the run is
``python -m paper_repro run --figure fig3`` (a subset, so the default folder cannot be recomputed) from the
copy's root, in this process (the compiled kernels' cache is reused)."""
from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import pytest

from paper_repro import _cli_checks as chk
from paper_repro.cli import main

ROOT = Path(__file__).resolve().parents[2]


def _digest(folder: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(folder)).encode() + p.read_bytes())
    return h.hexdigest()


@pytest.mark.skipif(not (ROOT / "results" / "run.json").is_file(), reason="no committed results")
def test_default_run_on_a_clone_like_copy_keeps_results_and_compares(tmp_path, monkeypatch, capsys):
    clone = tmp_path / "clone"
    (clone / "results").mkdir(parents=True)
    for f in ("claims.csv", "run.json"):
        shutil.copy2(ROOT / "results" / f, clone / "results" / f)
    before = _digest(clone / "results")
    monkeypatch.chdir(clone)
    monkeypatch.setattr(chk, "REPO_RESULTS", clone / "results")
    monkeypatch.setattr(chk, "OWN_RESULTS", clone / "results-run")
    assert main(["run", "--figure", "fig3", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert _digest(clone / "results") == before  # the committed results are never destroyed
    assert f"writing {clone / 'results-run'}/ instead" in out
    line = next(ln for ln in out.splitlines() if ln.startswith("compared with "))
    assert str(clone / "results" / "claims.csv") in line
    assert line.split(" (listed in ")[0] in (clone / "results-run" / "REPORT.md").read_text()  # same line in REPORT
    # an explicit --out that would lose data is still refused
    assert main(["run", "--figure", "fig3", "--out", "results", "--quiet"]) == 2
    assert "would not recompute" in capsys.readouterr().err


def test_a_run_with_fewer_seeds_never_replaces_a_seed_ensemble(tmp_path):
    """A folder holding an N-seed ensemble (n_seeds in claims.csv) is not recomputed by a run with fewer seeds:
    the default run writes results-run/ (would_shrink), an explicit --out is refused naming the seed counts."""
    folder = tmp_path / "results"
    folder.mkdir()
    (folder / "run.json").write_text('{"job_seconds": {"fig3/model/fig3": 0.1}}')
    (folder / "claims.csv").write_text("claim_id,backend,variant,verdict,n_seeds\nfig3.x,model,primary,reproduced,20\n"
                                       "fig3.y,model,primary,reproduced,\n")
    planned = [("fig3", "model", "fig3")]
    assert chk.seeds_of(folder) == 20
    assert chk.would_shrink(folder, planned, 1) and not chk.would_shrink(folder, planned, 20)
    with pytest.raises(chk.CliError, match="holds a 20-seed ensemble"):
        chk.refuse_shrinking(folder, planned, False, 5)
    chk.refuse_shrinking(folder, planned, False, 20)
    chk.refuse_shrinking(folder, planned, True, 1)  # --force replaces it
