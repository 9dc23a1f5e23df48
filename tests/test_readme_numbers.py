"""Every generated block of README.md equals what the committed results give (issue 21 item 4)."""
from pathlib import Path

import pytest

from paper_repro.readme_numbers import NAMES, ROOT, blocks, snippet


@pytest.mark.skipif(not (ROOT / "results" / "claims.csv").is_file(), reason="no committed results")
def test_readme_numbers_come_from_the_results():
    have = blocks((ROOT / "README.md").read_text())
    assert set(have) == set(NAMES)
    for name in NAMES:
        assert have[name] == snippet(name), (f"README block {name!r} is stale: "
                                             "`python -m paper_repro.readme_numbers --write`")


def test_block_parser(tmp_path: Path):
    assert blocks("a\n<!-- results:x -->\nB\n<!-- /results:x -->\n") == {"x": "B"}
