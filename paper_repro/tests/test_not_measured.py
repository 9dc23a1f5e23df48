"""A scenario may say why it did not measure a claim on a plant (Result.info["not_measured"]); the
coverage check then accepts the claim as accounted for, and only then (issue 9: the curved grinding
face under native contact)."""
from __future__ import annotations

from paper_repro import scenarios
from paper_repro.pipeline import coverage_errors

CID = "experiment.curved_constant_force"


def _grinding_result(rows, info):
    return {"job": ("grinding", "pybullet@native", "grinding"), "rows": rows, "info": info, "error": None,
            "seconds": 0.0}


def _missing(errs):
    return [e for e in errs if e["job"][0] == "claims" and e["job"][1] == "grinding" and CID in e["error"]]


def test_a_claim_left_out_without_a_reason_fails_the_coverage_check():
    assert CID in scenarios.registry()["grinding"].claims
    assert _missing(coverage_errors([_grinding_result([], {})]))


def test_a_claim_left_out_with_its_reason_is_accounted_for():
    info = {"not_measured": {CID: "native contact supports planes only"}}
    assert not _missing(coverage_errors([_grinding_result([], info)]))
