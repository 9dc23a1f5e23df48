"""Numbers quoted in README.md come from the results (issue 21 item 4).

README.md holds generated blocks between ``<!-- results:NAME -->`` and ``<!-- /results:NAME -->``; each is
:func:`snippet` of the committed ``results/``.  ``python -m paper_repro.readme_numbers --write`` rewrites them
after a regeneration; ``tests/test_readme_numbers.py`` fails when a block differs from the results.
"""
from __future__ import annotations

import csv
import re
import sys
from pathlib import Path

from paper_repro.report import headline_counts

__all__ = ["snippet", "blocks", "render_readme", "NAMES", "main"]

ROOT = Path(__file__).resolve().parents[1]
#: the key claims quoted in the README's summary (on the reference plant, primary variant)
QUOTED = ("abstract.tracking_error", "abstract.force_error", "abstract.pid_improvement", "conclusion.adjust_62pct")
NAMES = ("summary",)


def _rows(results: Path) -> list[dict]:
    with open(Path(results) / "claims.csv", newline="") as f:
        return list(csv.DictReader(f))


def _fmt(v: str) -> str:
    try:
        return f"{float(v):.3g}"
    except ValueError:
        return v or "-"


def snippet(name: str, results: Path = ROOT / "results") -> str:
    """The generated text of block ``name`` from the results folder ``results``."""
    if name != "summary":
        raise KeyError(name)
    rows = _rows(results)
    hc = headline_counts(rows)
    L = [f"Distinct validation results of the committed run: **{hc['reproduced']} reproduced**, "
         f"{hc['deviates']} deviate, {hc['not-simulable']} not simulable (`results/REPORT.md`, headline).", "",
         "| claim | paper | measured (reference plant) | verdict |", "|---|---|---|---|"]
    by = {(r["claim_id"], r["backend"], r["variant"]): r for r in rows}
    for cid in QUOTED:
        r = by.get((cid, "reference", "primary"))
        if r is not None:
            L.append(f"| `{cid}` | {_fmt(r['paper_value'])} {r['unit']} | {_fmt(r['measured'])} {r['unit']} | "
                     f"{r['verdict']} |")
    return "\n".join(L)


_BLOCK = re.compile(r"<!-- results:(\w+) -->\n(.*?)\n?<!-- /results:\1 -->", re.S)


def blocks(text: str) -> dict[str, str]:
    return {m.group(1): m.group(2) for m in _BLOCK.finditer(text)}


def render_readme(text: str, results: Path = ROOT / "results") -> str:
    return _BLOCK.sub(lambda m: f"<!-- results:{m.group(1)} -->\n{snippet(m.group(1), results)}\n"
                                f"<!-- /results:{m.group(1)} -->", text)


def main(argv=None) -> int:
    """``python -m paper_repro.readme_numbers [--write]``: exit 1 when a generated block is stale (0: current)."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m paper_repro.readme_numbers", allow_abbrev=False,
                                 description="Check (exit 1 when stale) or --write the generated blocks of README.md "
                                             "from the committed results/.")
    ap.add_argument("--write", action="store_true", help="rewrite the blocks")
    a = ap.parse_args(argv)
    readme = ROOT / "README.md"
    new = render_readme(readme.read_text())
    if a.write:
        readme.write_text(new)
        print(f"rewrote the generated blocks of {readme}")
        return 0
    return 0 if new == readme.read_text() else 1


if __name__ == "__main__":
    sys.exit(main())
