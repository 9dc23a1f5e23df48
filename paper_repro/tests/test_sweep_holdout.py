"""Issue 20 + issue 19 item 3: calibration set by rule, held-out verdicts, measured axis reach (synthetic rows)."""
from __future__ import annotations

import pandas as pd
import pytest

from paper_repro.registry import load_claims
from paper_repro.sweep import calset, holdout, reach, verdicts
from paper_repro.sweep.space import load_space, oat

SPACE = load_space()
CLAIMS = load_claims()
BYID = {c.claim_id: c for c in CLAIMS}
LIT = SPACE.literal()
JOB = "fig10/force1d"


def _rows(values: dict, backend="force1d", job=JOB) -> pd.DataFrame:
    out = []
    for r, d in values.items():
        for cid, m in d.items():
            out.append({"reading_id": r.rid, "claim_id": cid, "backend": backend, "variant": "primary",
                        "measured": repr(m), "verdict": verdicts.judge(BYID[cid], m), "job": job})
    return pd.DataFrame(out)


def test_calibration_set_is_reproduced_from_its_rule_and_seed():
    cur = calset.load()
    rows = calset.draw(cur["seed"], cur["fraction"])
    assert tuple(rows) == cur["rows"] == SPACE.calibration  # the committed rows are exactly the rule's draw
    uni = calset.universe()
    assert 0.15 <= len(rows) / len(uni) <= 0.20 and set(rows) <= set(uni)
    fam = {calset.family(BYID[c]) for c, _ in uni}
    assert {calset.family(BYID[c]) for c, _ in rows} == fam  # every family is drawn from (quota >= 1 here)
    avic = [(c, b) for c, b in rows if calset.law_group(c) == "avic"]
    assert {b for _, b in avic} == {"force1d", "reference"}  # AVIC rows on both plants: AVIC axes can calibrate
    assert calset.draw(cur["seed"] + 1, cur["fraction"]) != rows  # the seed matters (the test can fail)


def test_score_takes_a_seed_fraction_when_present():
    rows = pd.DataFrame({"verdict": ["reproduced", "deviates"], "fraction": [0.25, 1.0]})
    assert list(holdout.score(rows)) == [0.25, 1.0]
    assert list(holdout.score(rows.drop(columns="fraction"))) == [1.0, 0.0]


def _cv_case():
    a = LIT.replace(gain57="direct")
    b = LIT.replace(event_shape="ramp_0.2")
    # a reproduces the fig10a calibration row, b the fig10b one; validation rows deviate unless noted
    vals = {LIT: {"fig10a.avic.max": 30.0, "fig10b.aic.max": 10.0, "fig10a.aic.ss_error": 0.27, "fig10b.aic.min": 20.0},
            a: {"fig10a.avic.max": 16.0, "fig10b.aic.max": 10.0, "fig10a.aic.ss_error": 0.9, "fig10b.aic.min": 13.3},
            b: {"fig10a.avic.max": 30.0, "fig10b.aic.max": 17.82, "fig10a.aic.ss_error": 0.27, "fig10b.aic.min": 20.0}}
    cal = [("fig10a.avic.max", "force1d"), ("fig10b.aic.max", "force1d")]
    return vals, cal, a, b


def test_no_row_of_fold_f_enters_the_choice_of_its_reading():
    vals, cal, a, b = _cv_case()
    folds = holdout.cross_validate(SPACE, list(vals), _rows(vals), CLAIMS, cal).set_index("family")
    assert folds.loc["fig10a", "reading_id"] == b.rid and folds.loc["fig10b", "reading_id"] == a.rid
    assert folds.loc["fig10a", "n_cal_used"] == 1 and folds.loc["fig10a", "reproduced"] == 1.0  # ss_error under b
    # any change to fig10a's rows (calibration or validation) leaves fig10a's choice alone ...
    for r in vals:
        vals[r] = {**vals[r], "fig10a.avic.max": 16.0 if r != a else 99.0, "fig10a.aic.ss_error": 5.0}
    f2 = holdout.cross_validate(SPACE, list(vals), _rows(vals), CLAIMS, cal).set_index("family")
    assert f2.loc["fig10a", "reading_id"] == b.rid
    # ... while it does move the fold that sees it (fig10b now chooses the literal reading: a tie, fewest changes)
    assert f2.loc["fig10b", "reading_id"] == LIT.rid


def test_calibration_objective_counts_misses_then_distance():
    vals, cal, a, b = _cv_case()
    obj = holdout.objective(_rows(vals), CLAIMS, cal)
    assert 1.0 <= obj[a.rid] < 2.0 and 1.0 <= obj[b.rid] < 2.0 and obj[LIT.rid] >= 2.0
    best, _ = holdout.choose(SPACE, list(vals), _rows(vals), CLAIMS, cal)
    assert best in (a.rid, b.rid)


def test_measured_reach_is_used_by_the_findings_rule():
    """fig10b.aic.min: gain57 does not list it in space.toml, but its run moves it; the row is a finding
    only once every option of every axis on the job ran, and ``moved_by`` is what was measured."""
    cid = "fig10b.aic.min"
    assert cid not in SPACE.axis("gain57").claims and cid in SPACE.axis("contact_clamp").claims
    job_axes = [a.name for a in SPACE.axes if JOB in a.jobs]
    full = oat(SPACE, job_axes)
    g = LIT.replace(gain57="direct")
    vals = {r: {cid: 20.0 + (0.5 if r == g else 0.0)} for r in full}  # deviates everywhere (paper 10.1... 13.3)
    rec = reach.measure_reach(SPACE, full, _rows(vals))
    assert set(rec[rec.moved].axis) == {"gain57"}
    rob = verdicts.robust(SPACE, full, _rows(vals), LIT.rid, [], CLAIMS, rec).set_index("claim_id")
    assert rob.loc[cid, "robust_verdict"] == "deviates-everywhere" and rob.loc[cid, "moved_by"] == "gain57"
    chk = reach.hand_list_check(SPACE, rec).set_index("axis")
    assert cid in chk.loc["gain57", "moved_not_listed"] and cid in chk.loc["contact_clamp", "listed_not_moved"]
    # without the gain57 run the hand lists (gain57 does not list the row) would call it a finding: it stays open
    part = [r for r in full if r != g]
    vals2 = {r: vals[r] for r in part}
    rob2 = verdicts.robust(SPACE, part, _rows(vals2), LIT.rid, [], CLAIMS).set_index("claim_id")
    assert rob2.loc[cid, "robust_verdict"] == "open" and "gain57=direct" in rob2.loc[cid, "not_run"]


def test_two_way_coverage_lists_every_pair_that_never_ran_together():
    from paper_repro.sweep import coverage, engine

    a, b = LIT.replace(gain57="direct"), LIT.replace(gain57="direct", event_shape="ramp_0.2")
    per, _ = engine.plan_tasks(SPACE, [LIT, a, b], [JOB])
    pairs = coverage.uncovered_pairs(SPACE, per)
    keys = {(ax, o) for _, _, ax, o, _ in pairs}
    assert ("event_shape+gain57", "ramp_0.2+direct") not in keys  # ran together in b
    assert ("event_shape+gain57", "ramp_0.1+direct") in keys  # never ran together: listed
    inc = [p for p in pairs if p[2] == "avic_input+avic_loss" and p[3] == "e_edot+lookahead_20ms"]
    assert inc and "no declared law combines" in inc[0][4]  # an [[incompatible]] pair carries its reason
    n_axes = [x for x in SPACE.axes if JOB in x.jobs]
    want = sum((len(x.options) - 1) * (len(y.options) - 1) for i, x in enumerate(n_axes) for y in n_axes[i + 1:])
    assert len(pairs) == want - 1  # every non-literal pair of the job's axes, but the one that ran


def test_optuna_search_prunes_incompatible_readings_and_uses_the_cache(tmp_path):
    from paper_repro import calibration
    from paper_repro.sweep import search
    from paper_repro.sweep.executor import SerialExecutor

    cal = calibration.load()
    found = search.search(SPACE, [JOB], tmp_path, SerialExecutor(), cal, CLAIMS, readings=3, seconds=120, seed=0)
    assert 1 <= len(found["readings"]) <= 3 and found["n_trials"] >= len(found["readings"])
    for r in found["readings"]:
        assert not SPACE.not_run(r, JOB)  # nothing incompatible ran
        assert found["values"][r.rid] <= len(SPACE.calibration) + holdout.TIE_WEIGHT
    assert len(list(tmp_path.rglob("*.json"))) >= len({SPACE.projection(r, JOB).rid for r in found["readings"]})


def test_key_claims_slot_without_a_sweep_lists_the_literal_verdicts(tmp_path):
    from paper_repro.sweep import keyclaims

    rows = [{"claim_id": "abstract.force_error", "backend": "reference", "variant": "primary", "verdict": "reproduced"},
            {"claim_id": "fig3.fal.continuous", "backend": "model", "variant": "primary", "verdict": "reproduced"}]
    lines = keyclaims.key_claims_table(rows, tmp_path)
    assert any("abstract.force_error" in x and "reproduced" in x for x in lines)
    assert not any("fig3.fal.continuous" in x for x in lines)  # not a key claim


@pytest.mark.parametrize("sampler", ["tpe", "gp"])
def test_optuna_search_warm_starts_on_the_design_and_counts_only_new_readings(tmp_path, monkeypatch, sampler):
    """The designed readings' objective values are the study's first trials (no run, nothing enqueued); only
    axes that reach a calibration row are sampled; incompatible readings never run; the budget counts new
    readings only; only the calibration rows' jobs run; the result names the best new reading and whether
    the study's best trial is a designed one."""
    from paper_repro.sweep import engine, search
    from paper_repro.sweep.executor import SerialExecutor

    cal = [c for c, b in SPACE.calibration if b == "force1d" and c.startswith("fig10")]

    def rows_of(r):  # half the rows reproduce under avic_eta=0.5, the other half under target_inertia=4
        out = []
        for i, c in enumerate(cal[:-1] if cal[-1].startswith("fig3") else cal):
            hit = r["avic_eta"] == "0.5" if i % 2 else r["target_inertia"] == "4"
            p = BYID[c].paper_value
            out.append({"claim_id": c, "backend": "force1d", "variant": "primary",
                        "measured": p if hit else 10.0 * p + 100.0})
        return out

    ran_jobs = []

    def fake_compute(tasks, cache, executor, cal_, progress=True, robot=None):
        ran_jobs.extend(t.job for t in tasks)
        return {t.key: {"rows": rows_of(t.reading), "job": t.job} for t in tasks}, {"errors": []}

    design = oat(SPACE, ["avic_eta", "target_inertia", "contact_clamp"])
    jobs = [JOB, "fig3/model"]
    per, _ = engine.plan_tasks(SPACE, design, jobs)
    fig3 = [{"claim_id": "fig3.switching.approach_one", "backend": "model", "variant": "primary", "measured": 0.95}]
    results = {t.key: {"rows": rows_of(t.reading) if t.job == JOB else fig3, "job": t.job}
               for d in per.values() for t in d.values()}
    cal.append("fig3.switching.approach_one")
    monkeypatch.setattr(engine, "compute", fake_compute)
    found = search.search(SPACE, jobs, tmp_path, SerialExecutor(), {}, CLAIMS, readings=4, seconds=60, seed=0,
                          design=(design, verdicts.claims_by_reading(per, results, CLAIMS)), sampler=sampler)
    assert "contact_clamp" not in found["axes"]  # measured to move no calibration row: not sampled
    assert {"avic_eta", "target_inertia"} <= set(found["axes"])
    assert found["n_warm"] == len(design) - 1  # contact_clamp=clamped holds the literal's sampled options
    assert len(found["readings"]) == 4  # new readings only: warm-start trials and repeats do not count
    warm = {tuple(r[a] for a in found["axes"]) for r in design}
    for r in found["readings"]:
        assert tuple(r[a] for a in found["axes"]) not in warm  # a designed reading is never run again
        assert not any(SPACE.not_run(r, j) for j in jobs)  # nothing incompatible ran
    assert set(found["jobs"]) == set(jobs)  # both hold calibration rows ...
    assert set(ran_jobs) == {JOB}  # ... but fig3/model's projection is a designed run's: reused, not run
    best_design = min(holdout.objective(verdicts.claims_by_reading(per, results, CLAIMS), CLAIMS,
                                        [(c, "model" if c.startswith("fig3") else "force1d") for c in cal]).values())
    sb, bn = found["study_best"], found["best_new"]
    assert sb["objective"] == min(best_design, bn["objective"])
    assert sb["warm_start"] == (best_design <= bn["objective"])


def test_optuna_search_refuses_an_unknown_sampler(tmp_path):
    from core.errors import InvalidParameter
    from paper_repro.sweep import search
    from paper_repro.sweep.executor import SerialExecutor

    with pytest.raises(InvalidParameter, match="sampler"):
        search.search(SPACE, [JOB], tmp_path, SerialExecutor(), {}, CLAIMS, readings=1, seconds=1, sampler="cmaes")
