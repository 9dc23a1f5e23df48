"""``diff`` / ``run --check`` against a seed-ensemble baseline (issue 19): rows of different seed counts
compare first-seed verdicts (and values as always), the seed-count mismatch is reported but fails
nothing by itself; rows of the same seed count compare their verdicts over seeds."""
from __future__ import annotations

import csv

from paper_repro import diff
from paper_repro.tests.test_manifest_diff import _write  # a claims.csv of rows in a folder


def _row(verdict, first, n, measured="0.8", cid="abstract.force_error"):
    return {"claim_id": cid, "backend": "reference", "variant": "primary", "measured": measured,
            "verdict": verdict, "first_seed_verdict": first, "n_seeds": str(n)}


def test_different_seed_counts_compare_first_seed_verdicts():
    base = [_row("fragile", "reproduced", 20)]  # 20 seeds: fragile over seeds, the first seed reproduces
    one = [_row("reproduced", "reproduced", 1)]  # the CI's 1-seed run
    ch = diff.diff_rows(base, one)
    assert [(c.what, c.key, c.a, c.b) for c in ch] == [("provenance", diff.SEED_KEY, "20", "1")]
    assert diff.failures(ch) == []  # the seed-count mismatch alone fails nothing
    line = diff.summary_line(ch, "base", "run")
    assert "same verdicts" in line and "compared first-seed verdicts" in line and "base ran 20 seed(s)" in line
    # the first seed's verdict changed: that is a failure, named as a first-seed comparison
    ch = diff.diff_rows([_row("reproduced", "deviates", 20)], one)
    f = diff.failures(ch)
    assert [(c.what, c.a, c.b) for c in f] == [("verdict", "deviates", "reproduced")]
    assert "first-seed verdicts" in f[0].detail and "compared first-seed verdicts" in diff.summary_line(ch, "a", "b")
    # values are compared as always (both sides' measured is the first seed's value)
    ch = diff.diff_rows(base, [_row("reproduced", "reproduced", 1, measured="0.9")])
    assert [c.what for c in diff.failures(ch)] == ["value"]


def test_same_seed_count_compares_verdicts_over_seeds():
    ch = diff.diff_rows([_row("fragile", "reproduced", 20)], [_row("reproduced", "reproduced", 20)])
    assert [(c.what, c.a, c.b) for c in ch] == [("verdict", "fragile", "reproduced")]
    assert "first-seed" not in diff.summary_line(ch, "a", "b")
    one = [_row("reproduced", "reproduced", 1)]
    assert diff.diff_rows(one, one) == []
    # older results without the seed columns: one run each, verdicts compared
    plain = [{k: v for k, v in one[0].items() if k not in ("n_seeds", "first_seed_verdict")}]
    assert diff.diff_rows(plain, [{**plain[0], "verdict": "deviates"}])[0].what == "verdict"


def test_diff_cli_exit_status_on_seed_counts(tmp_path, capsys):
    from paper_repro.cli import main

    _write(tmp_path / "a", [_row("fragile", "reproduced", 20)])
    _write(tmp_path / "b", [_row("reproduced", "reproduced", 1)])
    assert main(["diff", str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    out = capsys.readouterr().out
    assert "| provenance | n_seeds | 20 | 1 |" in out and "compared first-seed verdicts" in out
    _write(tmp_path / "c", [_row("deviates", "deviates", 1)])
    assert main(["diff", str(tmp_path / "a"), str(tmp_path / "c")]) == 1


def test_expect_column_holds_only_rows_of_the_same_seed_count():
    """``run --check``'s expect check: a row judged on 1 seed is not held to a 20-seed verdict."""
    from paper_repro.cli import held_to_expect

    r = {**_row("deviates", "deviates", 1), "expected": "reproduced"}
    assert held_to_expect([r], [_row("reproduced", "deviates", 20)]) == []  # its first seed deviated there too
    assert held_to_expect([r], [_row("reproduced", "reproduced", 1)]) == [r]  # same seed count: held
    assert held_to_expect([r], None) == [r]


def test_run_check_against_a_seed_ensemble_baseline(tmp_path, capsys):
    """The CI's ``run --check`` (1 seed) against a baseline of another seed count passes on equal first seeds
    and says it compared first-seed verdicts; a changed first-seed verdict fails."""
    from paper_repro.cli import main

    assert main(["run", "--figure", "fig3", "--jobs", "1", "--out", str(tmp_path / "one"), "--quiet"]) == 0
    with open(tmp_path / "one" / "claims.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    cols = list(rows[0])

    def baseline(name, edit):
        p = tmp_path / f"{name}.csv"
        with open(p, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=cols)
            w.writeheader()
            w.writerows([{**r, **edit(r)} if i == 0 else r for i, r in enumerate(rows)])
        return str(p)

    ens = baseline("ens", lambda r: {"n_seeds": "20", "verdict": "fragile", "first_seed_verdict": r["verdict"]})
    capsys.readouterr()
    assert main(["run", "--figure", "fig3", "--jobs", "1", "--out", str(tmp_path / "two"), "--quiet", "--check",
                 "--baseline", ens]) == 0
    out = capsys.readouterr().out
    assert "check passed: same rows, first-seed verdicts" in out and "compared first-seed verdicts" in out
    flip = {"reproduced": "deviates", "deviates": "reproduced"}
    bad = baseline("bad", lambda r: {"n_seeds": "20", "first_seed_verdict": flip[r["verdict"]]})
    assert main(["run", "--figure", "fig3", "--jobs", "1", "--out", str(tmp_path / "three"), "--quiet", "--check",
                 "--baseline", bad]) == 1
    assert "CHECK FAILED" in capsys.readouterr().err
