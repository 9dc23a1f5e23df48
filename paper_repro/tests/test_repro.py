"""Reproduction checks: registry, recomputation from traces, determinism, expected verdicts."""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest

from paper_repro import calibration, scenarios
from paper_repro.audit import audit
from paper_repro.measure import Measurement, evaluate, read_trace, write_trace
from paper_repro.pipeline import claim_rows
from paper_repro.registry import load_claims
from paper_repro.scenarios.context import RunContext
from paper_repro.verdict import judge

#: the results folder under test: the fresh run given by ``--results``/``HFPC_RESULTS`` (see conftest.py),
#: else the committed one
RESULTS = Path(os.environ.get("HFPC_RESULTS") or Path(__file__).resolve().parents[2] / "results")
EXPLICIT = bool(os.environ.get("HFPC_RESULTS"))


def test_registry_loads_and_covers_the_issue():
    ids = {c.claim_id for c in load_claims()}
    for must in ("fig10a.aic.max", "fig10a.avic.ss_error", "fig10d.avic.max", "fig7.nftsmc.fastest",
                 "fig8.nftsmc_vs_smc.faster_pct", "abstract.pid_improvement", "conclusion.smc_improvement",
                 "fig15.aic.peak", "fig17.joints34.largest", "abstract.roughness", "conclusion.latency",
                 "table1.network", "conclusion.adjust_62pct"):
        assert must in ids


def test_calibration_subset_is_not_validated():
    cal = calibration.load()
    for cid in cal["subset"]:
        c = next(c for c in load_claims() if c.claim_id == cid)
        assert c.role == "calibrate"


def test_calibration_cheap_recompute():
    cal = calibration.load()
    best = cal["conventions"]["inverse"]
    J, mx, st = calibration.objective(best["b"], best["k"], best["x_e0"], "inverse", best["k_e0"])
    assert J == best["objective"] and mx == best["max"] and st == best["settling"]


def test_audit_finds_the_known_inconsistencies():
    items = {a["item"]: a["consistent"] for a in audit()}
    assert items["Fig. 10a ss-error reduction"] is False
    assert items["Tracking error unit"] is False
    assert items["Surface roughness"] is False
    assert items["Fig. 10a overshoot reduction"] is True


def test_determinism_and_exact_roundtrip(tmp_path):
    """Same inputs -> bitwise-identical traces; the stored trace is what the measurement used."""
    mod = scenarios.module("fig5_impedance_sweep")
    r1 = mod.run("force1d", "impedance_sweep", RunContext())
    r2 = mod.run("force1d", "impedance_sweep", RunContext())
    stored = {}
    for k in r1.traces:
        assert r1.traces[k].equals(r2.traces[k])
        p = tmp_path / f"{k}.csv"
        stored[k] = write_trace(r1.traces[k], p)
        # 10 significant digits: relative round-off 5e-11 of each value (plus 1e-300 for zeros)
        a, b = stored[k].to_numpy(), r1.traces[k].to_numpy()
        assert (abs(a - b) <= 5e-10 * abs(b) + 1e-300).all()
        assert stored[k].equals(read_trace(p))  # re-reading the file gives the same numbers
    for m in r1.measurements:
        assert evaluate(stored[m.trace], m) == evaluate(read_trace(tmp_path / f"{m.trace}.csv"), m)


def test_model_claims_expected_verdicts():
    res = []
    for name in ("fig3", "fig5_activation", "fig5_impedance_sweep"):
        mod = scenarios.module(name)
        for be, part in mod.jobs([]):
            r = mod.run(be, part, RunContext())
            res.append({"rows": [{"m": m, "value": evaluate(r.traces[m.trace], m)} for m in r.measurements]})
    rows = claim_rows(res)
    bad = [r for r in rows if r["expected"] in ("reproduced", "deviates") and r["verdict"] != r["expected"]]
    assert not bad, bad


def _results_rows():
    p = RESULTS / "claims.csv"
    if not p.exists():
        if EXPLICIT:
            pytest.fail(f"HFPC_RESULTS={RESULTS} holds no claims.csv")
        pytest.skip("no committed results/")
    import csv

    with open(p, newline="") as f:
        return list(csv.DictReader(f))


def test_committed_rows_recompute_exactly_from_traces():
    rows = [r for r in _results_rows() if r["trace"]]
    sample = rows[:: max(1, len(rows) // 40)]
    cache = {}
    for r in sample:
        rec = json.loads(r["recipe"])
        m = Measurement(r["claim_id"], r["backend"], "", tuple(r["signal"].split(";")), rec["metric"], rec["kwargs"],
                        rec["combine"], scale=rec["scale"])
        if r["trace"] not in cache:
            cache[r["trace"]] = read_trace(RESULTS / r["trace"])
        v = evaluate(cache[r["trace"]], m)
        assert repr(v) == r["measured"] or (math.isnan(v) and r["measured"] == ""), r


def test_committed_verdicts_match_expectations():
    """The first seed's verdict is the registry's judgement of the stored value; the row's verdict is the
    declared rule over every seed of seeds.csv (issue 19; one seed: the same verdict).  ``expect`` records the
    committed run's verdicts (over its seeds): a results folder of another seed count (the paper env's 1-seed
    run under ``--results``) is held, where the committed row expects reproduced, to that row's first-seed
    verdict instead (like with like, as ``run --check`` does)."""
    import csv

    from paper_repro.diff import seed_count
    from paper_repro.seeds import ensemble_verdict

    committed = {}
    repo = Path(__file__).resolve().parents[2] / "results" / "claims.csv"
    if repo.is_file():
        with open(repo, newline="") as f:
            committed = {(r["claim_id"], r["backend"], r["variant"]): r for r in csv.DictReader(f)}

    claims = {c.claim_id: c for c in load_claims()}
    per_seed = {}
    if (RESULTS / "seeds.csv").is_file():
        with open(RESULTS / "seeds.csv", newline="") as f:
            for s in csv.DictReader(f):
                per_seed.setdefault((s["claim_id"], s["backend"], s["variant"], s["trace"]), []).append(s["measured"])
    for r in _results_rows():
        c = claims[r["claim_id"]]
        first = r.get("first_seed_verdict") or r["verdict"]
        if r["measured"]:
            assert judge(c, float(r["measured"])) == first, r
        key = (r["claim_id"], r["backend"], r["variant"], r["trace"].rpartition("/")[2].removesuffix(".parquet"))
        if key in per_seed and r["verdict"] != "not-simulable":
            vs = [judge(c, float(v) if v else math.nan) for v in per_seed[key]]
            assert ensemble_verdict(vs) == r["verdict"], r
        b = committed.get((r["claim_id"], r["backend"], r["variant"]))
        if b is not None and seed_count(b) != seed_count(r) and b.get("first_seed_verdict"):
            if b["verdict"] == "reproduced" and r["expected"] == "reproduced":
                assert first == b["first_seed_verdict"], (r, b)
        elif r["expected"] == "reproduced":
            assert r["verdict"] == "reproduced", r


def test_plan_selects_by_figure_and_rejects_unknown_ids():
    from core.errors import InvalidParameter
    from paper_repro.pipeline import figure_ids, plan

    assert {"fig3", "fig10", "fig15", "fig18"} <= set(figure_ids())
    mods = {j[0] for j in plan(["fig10c", "fig15"], ["reference"])}
    assert mods == {"fig10", "grinding"}
    with pytest.raises(InvalidParameter, match="figure='grinding'.*allowed one of fig10"):
        plan(["grinding"], ["reference"])  # a scenario module name, not a figure id
    with pytest.raises(InvalidParameter, match="did you mean 'fig9'"):
        plan(["fig19"], ["reference"])


def test_cli_repeated_figure_flags_accumulate_and_bad_ids_exit_2(tmp_path, capsys):
    from paper_repro.cli import main

    out = tmp_path / "r"
    assert main(["run", "--figure", "fig3", "--figure", "fig99", "--out", str(out), "--quiet"]) == 2
    assert "fig99" in capsys.readouterr().err and not out.exists()
    assert main(["run", "--figure", "fig3", "--figure", "fig7", "--out", str(out), "--quiet"]) == 0
    rows = (out / "claims.csv").read_text()
    assert "fig3.fal.continuous" in rows and "fig7.nftsmc.steepest" in rows


def test_audit_flags_are_computed_not_literals():
    """Every ``consistent`` flag of audit.py is an expression over the paper's numbers, or None
    (nothing to compute with); no literal True/False (issue 11, Tests 8)."""
    import ast

    src = (Path(__file__).resolve().parents[1] / "audit.py").read_text()
    calls = [n for n in ast.walk(ast.parse(src)) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "add"]
    assert len(calls) == len(audit()) >= 20
    literal = [ast.literal_eval(c.args[0]) for c in calls
               if isinstance(c.args[3], ast.Constant) and isinstance(c.args[3].value, bool)]
    assert literal == []
    assert all(a["consistent"] in (True, False, None) for a in audit())


def test_headline_counts_exclude_calibration_and_count_identical_plants_once():
    from paper_repro.report import headline_counts

    def row(cid, be, verdict, measured="1.0", role="validate", variant="primary"):
        return {"claim_id": cid, "backend": be, "verdict": verdict, "measured": measured, "role": role,
                "variant": variant}

    rows = [row("a", b, "reproduced") for b in ("reference", "mujoco", "pybullet", "dart")]  # identical: once
    rows += [row("b", "reference", "deviates", "1.0"), row("b", "mujoco", "deviates", "2.0")]  # differ: twice
    rows += [row("c", "force1d", "deviates", role="calibrate"), row("d", "force1d", "reproduced", role="calibrate-"
                                                                                                       "derived")]
    rows += [row("e", "none", "not-simulable", ""), row("a", "reference", "deviates", variant="reciprocal")]
    assert headline_counts(rows) == {"reproduced": 1, "deviates": 2, "not-simulable": 1}


def test_results_folder_follows_hfpc_results(monkeypatch, tmp_path):
    import importlib

    import paper_repro.tests.test_repro as mod

    monkeypatch.setenv("HFPC_RESULTS", str(tmp_path))
    try:
        assert importlib.reload(mod).RESULTS == tmp_path and mod.EXPLICIT
    finally:
        monkeypatch.delenv("HFPC_RESULTS")
        importlib.reload(mod)
