"""Robust verdicts, best-reading choice and the headline counts on synthetic sweep rows."""
from __future__ import annotations

import pandas as pd

from paper_repro.registry import load_claims
from paper_repro.sweep import report, verdicts
from paper_repro.sweep.space import load_space, oat

SPACE = load_space()
CLAIMS = load_claims()
LIT = SPACE.literal()
JOB = "fig10/force1d"


def _rows(values: dict) -> pd.DataFrame:
    """values: reading -> {claim_id: measured}; verdicts from the real judge."""
    byid = {c.claim_id: c for c in CLAIMS}
    out = []
    for r, d in values.items():
        for cid, m in d.items():
            out.append({"reading_id": r.rid, "claim_id": cid, "backend": "force1d", "variant": "primary",
                        "measured": repr(m), "verdict": verdicts.judge(byid[cid], m), "job": JOB})
    return pd.DataFrame(out)


def test_best_reading_uses_calibration_rows_only_and_prefers_fewer_changes():
    cal = set(SPACE.calibration)
    assert ("fig10a.avic.max", "force1d") in cal and ("fig10a.aic.max", "force1d") not in cal
    force_cal = sorted(c for c, b in cal if b == "force1d")
    a = LIT.replace(fig10_servo="servo_50hz")
    b = LIT.replace(avic_eta="5")
    base = {c: -1.0 for c in force_cal}  # every calibration row measured (and missed) ...
    vals = {LIT: {**base, "fig10a.aic.max": 20.76},
            a: {**base, "fig10a.avic.max": 16.0, "fig10a.aic.max": 30.0},  # ... a reproduces one of them
            b: {**base, "fig10a.aic.max": 20.76}}  # b reproduces the validation row fig10a.aic.max only
    best, obj = verdicts.best_reading(SPACE, list(vals), _rows(vals), CLAIMS)
    assert best == a.rid  # rows outside the calibration set never choose
    assert obj[LIT.rid] == obj[b.rid]
    vals.pop(a)
    best, _ = verdicts.best_reading(SPACE, list(vals), _rows(vals), CLAIMS)
    assert best == LIT.rid  # tie: the reading closest to the literal one


def test_robust_verdict_categories():
    ramps = [r for r in oat(SPACE, ["event_shape"]) if r != LIT]
    vals = {LIT: {"fig10b.aic.max": 15.5, "fig10d.aic.max": 36.0, "fig10a.aic.max": 18.0}}
    for i, r in enumerate(ramps):
        vals[r] = {"fig10b.aic.max": 17.8 if i == 1 else 15.5, "fig10d.aic.max": 30.0, "fig10a.aic.max": 18.0}
    rows = _rows(vals)
    rob = verdicts.robust(SPACE, list(vals), rows, LIT.rid, [], CLAIMS).set_index("claim_id")
    assert rob.loc["fig10d.aic.max", "robust_verdict"] == "reproduced-literal"
    assert rob.loc["fig10b.aic.max", "robust_verdict"] == "reproduced-somewhere"
    assert rob.loc["fig10b.aic.max", "readings"] == f"event_shape={ramps[1]['event_shape']}"
    assert rob.loc["fig10b.aic.max", "n_readings"] == len(vals) and rob.loc["fig10b.aic.max", "n_reproduced"] == 1
    assert rob.loc["fig10a.aic.max", "robust_verdict"] == "calibration"
    # deviating everywhere only counts as a finding when every declared option that can move it ran
    vals2 = {r: {"fig10b.aic.min": 20.0} for r in vals}
    rob2 = verdicts.robust(SPACE, list(vals2), _rows(vals2), LIT.rid, [], CLAIMS).set_index("claim_id")
    assert rob2.loc["fig10b.aic.min", "robust_verdict"] == "open"
    assert "contact_clamp=clamped (unmeasured)" in rob2.loc["fig10b.aic.min", "not_run"]
    full = oat(SPACE, [a.name for a in SPACE.axes if JOB in a.jobs])  # every axis that can reach the job ran
    vals3 = {r: {"fig10b.aic.min": 20.0} for r in full}
    rob3 = verdicts.robust(SPACE, full, _rows(vals3), LIT.rid, [], CLAIMS).set_index("claim_id")
    assert rob3.loc["fig10b.aic.min", "robust_verdict"] == "deviates-everywhere"
    assert "closest 20" in rob3.loc["fig10b.aic.min", "cause"]


def test_headline_never_counts_calibration_rows():
    rob = pd.DataFrame([
        {"claim_id": "fig10a.aic.max", "backend": "force1d", "literal_verdict": "reproduced", "n_readings": 2,
         "n_reproduced": 2, "best_verdict": "reproduced", "robust_verdict": "calibration", "readings": ""},
        {"claim_id": "fig10a.avic.max", "backend": "force1d", "literal_verdict": "deviates", "n_readings": 2,
         "n_reproduced": 1, "best_verdict": "deviates", "robust_verdict": "reproduced-somewhere", "readings": "x"},
        {"claim_id": "fig10a.aic.ss_error", "backend": "force1d", "literal_verdict": "reproduced", "n_readings": 2,
         "n_reproduced": 2, "best_verdict": "reproduced", "robust_verdict": "reproduced-literal", "readings": ""}])
    h = report.headline(rob).set_index("family")
    assert h.loc["fig10a", "rows"] == 2 and h.loc["fig10a", "[Re] literal"] == 1
    assert h.loc["fig10a", "[Re] somewhere"] == 1 and h.loc["fig10a", "[Re] best"] == 1
    assert report.rates(rob).iloc[0]["literal"] == "1/2 (50 %)"


def test_pruning_reverts_axes_that_do_not_move_the_calibration_claims(tmp_path):
    from paper_repro import calibration
    from paper_repro.sweep import engine, run
    from paper_repro.sweep.executor import SerialExecutor

    cal = calibration.load()
    # contact_clamp moves no calibration row (reach.csv of the committed sweep); gain57=direct lowers the objective
    r = LIT.replace(gain57="direct", contact_clamp="clamped")
    per, _ = engine.plan_tasks(SPACE, [r], [engine.CAL_JOB])
    res, _ = engine.compute(list(per[r.rid].values()), tmp_path, SerialExecutor(), cal, False)
    rows = verdicts.claims_by_reading(per, res, CLAIMS)
    assert not rows.empty
    pruned = run._prune(SPACE, r.rid, [r], {}, tmp_path, cal, CLAIMS, [engine.CAL_JOB])
    assert SPACE.deviations(pruned) == {"gain57": "direct"}


def test_every_declared_window_verdict_is_in_robust_csv():
    """robust.csv: the verdict of a grinding row under each recovery_window option (issue 19 Done-when),
    the tracking rows (moved by the window) and the path-recovery rows (not moved by it) alike."""
    from paper_repro import windows

    byid = {c.claim_id: c for c in CLAIMS}
    job = "grinding/reference"
    half, two = LIT.replace(recovery_window="0.5s"), LIT.replace(recovery_window="2s")
    track = {LIT: 0.424, half: 0.644, two: 0.152}  # measured on the reference plant (commit 3865deb)
    out = []
    for r, m in track.items():
        for cid, v in (("abstract.tracking_error", m), ("fig15.avic.recovery_1", 1.99)):
            out.append({"reading_id": r.rid, "claim_id": cid, "backend": "reference", "variant": "primary",
                        "measured": repr(v), "verdict": verdicts.judge(byid[cid], v), "job": job})
    rows = pd.DataFrame(out)
    rob = verdicts.robust(SPACE, list(track), rows, LIT.rid, [], CLAIMS).set_index("claim_id")
    assert rob.loc["abstract.tracking_error", "window_verdicts"] == "0.5s:deviates;1s:deviates;2s:reproduced"
    assert rob.loc["fig15.avic.recovery_1", "window_verdicts"] == "0.5s:deviates;1s:deviates;2s:deviates"
    assert SPACE.axis(windows.AXIS).options == ("0.5s", "1s", "2s")
    # a window the sweep did not run is said so; a row on a job the axis cannot reach has none
    rob2 = verdicts.robust(SPACE, [LIT, two], rows[rows.reading_id != half.rid], LIT.rid, [], CLAIMS)
    assert rob2.set_index("claim_id").loc["abstract.tracking_error", "window_verdicts"].startswith("0.5s:not-run;")
    rob3 = verdicts.robust(SPACE, [LIT], _rows({LIT: {"fig10d.aic.max": 36.0}}), LIT.rid, [], CLAIMS)
    assert rob3.set_index("claim_id").loc["fig10d.aic.max", "window_verdicts"] == ""
