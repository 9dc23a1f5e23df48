"""The tolerance rule and its pre-registration (issue 19 item 4)."""
from __future__ import annotations

import csv
import io
import math

import pytest

from paper_repro import prereg, tolerance
from paper_repro.registry import CLAIMS_FILE, RegistryError, load_claims
from paper_repro.verdict import judge


def _edit(tmp_path, cid, **cols):
    rows = list(csv.DictReader(open(CLAIMS_FILE, newline="")))
    for r in rows:
        if r["claim_id"] == cid:
            r.update(cols)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    p = tmp_path / "claims.csv"
    p.write_text(buf.getvalue())
    return p


def test_every_row_keeps_its_rule():
    cl = load_claims()  # raises on a row that breaks the rule
    assert {c.tol_rule for c in cl} <= set(tolerance.RULES)
    by = {c.claim_id: c for c in cl}
    # the uneven bands of issue 19, now the rule's: the same number judged the same way
    assert by["experiment.fluctuation_pm03"].tolerance == "abs:0.05"
    assert judge(by["experiment.fluctuation_pm03"], 0.1755) == judge(by["fig15.avic.fluctuation"], 0.1755) == "deviates"
    assert by["fig10a.aic.ss_error"].tolerance == "rel:0.1" and by["fig10a.avic.overshoot"].tolerance == "rel:0.1"


@pytest.mark.parametrize("p, q", [(40.0, 0.5), (0.3, 0.05), (20.76, 0.005), (6.6, 0.05), (0.0002, 5e-5)])
def test_half_unit_of_the_last_printed_digit(p, q):
    assert math.isclose(tolerance.half_unit(p), q)


def test_a_band_off_the_rule_needs_a_reason(tmp_path):
    with pytest.raises(RegistryError, match="departs from rule"):
        load_claims(_edit(tmp_path, "fig10a.aic.ss_error", tolerance="rel:0.25"))
    load_claims(_edit(tmp_path, "fig10a.aic.ss_error", tolerance="rel:0.25",
                      tol_reason="departs from rule: a test reason"))
    with pytest.raises(RegistryError, match="ordinal"):
        load_claims(_edit(tmp_path, "fig7.nftsmc.fastest", tolerance="gt:-1"))


def test_noise_floor():
    by = {c.claim_id: c for c in load_claims()}
    o = by["fig7.nftsmc.fastest"]  # gt:0
    assert judge(o, 1e-12) == "deviates" and judge(o, 1e-6) == "reproduced"
    c = by["fig10a.aic.max"]  # rel:0.1 around 20.76
    edge = c.paper_value * 1.1
    assert judge(c, edge + 1e-12) == "reproduced" and judge(c, edge + 1e-6) == "deviates"
    b = by["abstract.tracking_error"]  # lt:0.4, as worded: exactly
    assert judge(b, 0.4) == "deviates" and judge(b, math.nextafter(0.4, 0.0)) == "reproduced"


def test_preregistered_tolerances_match_claims():
    assert prereg.pending() == [], "claims.csv tolerance columns differ from sweep/tolerances_prereg.csv"


def test_tolerance_edit_without_preregistration_refuses_results(tmp_path, monkeypatch):
    from core.errors import InvalidParameter
    from paper_repro.executor import ROOT
    from paper_repro.sweep import run

    edited = _edit(tmp_path, "fig10a.aic.max", tolerance="rel:0.2", tol_reason="departs from rule: widened")
    ch = prereg.pending(claims=edited)
    assert [c["column"] for c in ch] == ["tolerance", "tol_reason"]
    assert prereg.state(claims=edited)["dirty"]
    real = prereg.state
    monkeypatch.setattr(run, "dirty", lambda p: False)  # space.toml / calibration_set.toml committed
    monkeypatch.setattr(prereg, "state", lambda: {**real(claims=edited), "dirty": bool(prereg.pending(edited))})
    pre = run.preregistration()
    assert pre["tolerances"]["dirty"] and not pre["space_toml"]["dirty"]
    with pytest.raises(InvalidParameter, match="tolerances_prereg"):
        run.run_sweep(ROOT / "results", design="oat", axes=["xd_entry"], plants=("force1d",),
                      with_literal_only=False, exploratory=False, progress=False)
    # outside results/ the sweep may run (not started here); --exploratory lifts the refusal likewise
    monkeypatch.setattr(prereg, "state", lambda: {**real(claims=edited), "dirty": False})
    assert not run.preregistration()["tolerances"]["dirty"]


def test_preregister_logs_the_changes(tmp_path):
    edited = _edit(tmp_path, "fig10a.aic.max", tolerance="rel:0.2", tol_reason="departs from rule: widened")
    copy, log = tmp_path / "pre.csv", tmp_path / "log.csv"
    copy.write_text(prereg.PREREG_FILE.read_text())
    ch = prereg.preregister("t1", claims=edited, prereg=copy, log=log)
    assert {c["column"] for c in ch} == {"tolerance", "tol_reason"}
    assert prereg.pending(claims=edited, prereg=copy) == []
    assert "t1,fig10a.aic.max,tolerance,rel:0.10,rel:0.2" in log.read_text()
