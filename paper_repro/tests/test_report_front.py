"""REPORT.md's first screen (issue 22 item 4, issue 19 Done-when 1): within the first 60 lines, the headline per
plant (literal and across readings), the key-claims table and the changes since the committed run."""
from __future__ import annotations

import csv
import json
import os
import shutil
from pathlib import Path

import pytest

from paper_repro import diff, manifest, report
from paper_repro.report_pages import FRONT_LINES

RESULTS = Path(os.environ.get("HFPC_RESULTS", Path(__file__).resolve().parents[2] / "results"))


def _sections(lines):
    """{heading: index} of the '## ' headings."""
    return {x: i for i, x in enumerate(lines) if x.startswith("## ")}


def _check_front(folder: Path, swept: bool):
    lines = (folder / "REPORT.md").read_text().splitlines()
    front = lines[:FRONT_LINES]
    h = _sections(front)
    for title in ("## Headline", "## Key claims of the paper", "## Changes since the committed run"):
        assert title in h, f"{title!r} not in the first {FRONT_LINES} lines"
    head = front[h["## Headline"]:h["## Key claims of the paper"]]
    table = [x for x in head if x.startswith("| ")]
    assert table[0].startswith("| plant | literal: reproduced | fragile | deviates | not simulable | across "
                               "readings: reproduced | fragile | deviates | open |")
    assert len(table) >= 2
    key = [x for x in front[h["## Key claims of the paper"]:h["## Changes since the committed run"]]
           if x.startswith("| ")]
    assert key and key[0].startswith("| key claim |")
    assert len(key) <= 2 + 7  # header, rule, one row per key claim (keyclaims.KEY_CLAIMS)
    changes = front[h["## Changes since the committed run"]:]
    assert any(x.startswith("compared with") or x.startswith("No baseline") for x in changes)
    if swept:
        assert "[sweep/keyclaims.md](sweep/keyclaims.md)" in "\n".join(front)
    assert manifest.broken_links(folder) == []


def test_front_page_of_a_folder_without_a_sweep_with_many_changes(tmp_path):
    rows = [{c: "" for c in report.CLAIM_COLUMNS} | r for r in (
        {"claim_id": "abstract.force_error", "source": "abstract", "backend": "reference", "variant": "primary",
         "verdict": "reproduced", "role": "validate", "measured": "0.8", "paper_value": "1", "expected": "reproduced"},
        {"claim_id": "abstract.tracking_error", "source": "abstract", "backend": "reference", "variant": "primary",
         "verdict": "deviates", "role": "validate", "measured": "0.5", "paper_value": "0.4"},
        {"claim_id": "fig3.fal.continuous", "source": "Fig. 3", "backend": "model", "variant": "primary",
         "verdict": "reproduced", "role": "validate", "measured": "0", "paper_value": "0"})]
    (tmp_path / "claims.csv").write_text(report._csv(rows, report.CLAIM_COLUMNS))
    changes = [diff.Change("value", f"row{i}/reference/primary", "1", "2", "beyond tolerance") for i in range(40)]
    (tmp_path / "CHANGES.csv").write_text(diff.to_csv(changes))
    run = {"jobs": 1, "wall_seconds": 1.0, "job_seconds": {}, "choices": {}, "errors": [], "versions": {},
           "removal": [], "compared_with": {"baseline": "base", "line": "compared with base: 40 changes",
                                            "n_changes": 40}}
    (tmp_path / "run.json").write_text(json.dumps(run))
    report.rewrite(tmp_path)
    _check_front(tmp_path, swept=False)
    text = (tmp_path / "REPORT.md").read_text()
    assert "| ... | 28 more |" in text and "[CHANGES.csv](CHANGES.csv)" in text
    head = text.split("## Key claims")[0]
    assert "| reference | 1 | 0 | 1 | 0 | - | - | - | - | - |" in head


@pytest.mark.skipif(not (RESULTS / "sweep" / "robust.csv").is_file(), reason="no committed results with a sweep")
def test_front_page_of_the_committed_results_rebuilt(tmp_path):
    copy = tmp_path / "r"
    shutil.copytree(RESULTS, copy, ignore=shutil.ignore_patterns("traces", "cache", "best", "profiles"))
    (copy / "traces").mkdir()
    report.rewrite(copy)
    _check_front(copy, swept=True)
    lines = (copy / "REPORT.md").read_text().splitlines()
    h = _sections(lines[:FRONT_LINES])
    assert {"## Headline", "## Key claims of the paper", "## Changes since the committed run"} <= set(h)
    # the across-readings counts are those of sweep/robust.csv for the rows the headline counts
    with open(copy / "sweep" / "robust.csv", newline="") as f:
        rob = {(r["claim_id"], r["backend"]): r["robust_verdict"] for r in csv.DictReader(f)}
    from paper_repro.report_headline import ACROSS, front_rows

    with open(copy / "claims.csv", newline="") as f:
        rows = front_rows(list(csv.DictReader(f)))
    ref = [r for r in rows if r["backend"] == "reference" and r["verdict"] != "not-simulable"]
    want = [sum(ACROSS.get(rob.get((r["claim_id"], "reference"), "")) == v for r in ref)
            for v in ("reproduced", "fragile", "deviates", "open")]
    assert "[sweep/keyclaims.md](sweep/keyclaims.md)" in "\n".join(lines[:FRONT_LINES])
    line = next(x for x in lines[:FRONT_LINES] if x.startswith("| reference |"))
    assert [int(c) for c in line.strip("|").split("|")[5:9]] == want


@pytest.mark.skipif(not (RESULTS / "REPORT.md").is_file(), reason="no results folder")
def test_report_of_the_results_folder_opens_with_one_screen():
    """The folder's REPORT.md as written (committed, or the fresh run of ``--results``), not rebuilt."""
    h = _sections((RESULTS / "REPORT.md").read_text().splitlines()[:FRONT_LINES])
    assert {"## Headline", "## Key claims of the paper", "## Changes since the committed run"} <= set(h), sorted(h)
