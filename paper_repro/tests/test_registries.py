"""The claims registry's ``expect`` defaults and the scenario registry (issue 12, items 3-4)."""
from __future__ import annotations

import pytest

from paper_repro.registry import RegistryError, load_claims, parse_expect


def test_expect_table_defaults_with_star():
    assert parse_expect("*=reproduced;force1d=deviates") == ("reproduced", {"force1d": "deviates"})
    assert parse_expect("deviates") == ("deviates", {})


@pytest.mark.parametrize("bad", ["mujoco=reproduced;reference=deviates", "*=reproduced;*=deviates", "*=maybe",
                                 "*=reproduced;force1d", "*=reproduced;two words=deviates", "fine"])
def test_bad_expect_cells_are_rejected(bad):
    with pytest.raises(RegistryError, match="expect"):
        parse_expect(bad)


def test_a_new_plant_gets_the_default_expectation():
    tables = [c for c in load_claims() if "=" in c.expect]
    assert tables, "claims.csv has per-backend expectations"
    for c in tables:
        default, named = parse_expect(c.expect)
        assert c.expected("some_new_plant") == default
        assert "some_new_plant" not in named
        for backend, verdict in named.items():
            assert c.expected(backend) == verdict != default  # exceptions only, no repeat of the default


# ------------------------------------------------------------------ scenario registry
def test_every_scenario_module_registers_itself_with_a_cost():
    from paper_repro import scenarios

    reg = scenarios.registry()
    assert set(reg) >= {"fig3", "fig5_activation", "fig5_impedance_sweep", "fig7", "fig10", "fig8_9", "grinding",
                        "theory"}  # a new module joins by itself
    assert "common" not in reg and "suite" not in reg and "fig10_1d" not in reg  # helpers do not register
    for name, spec in reg.items():
        mod = scenarios.module(name)
        assert spec.run is mod.run and spec.figures == mod.FIGURES and spec.claims == set(mod.CLAIMS)
        for _, part in spec.jobs(["reference"]):
            assert spec.cost_of(part) > 0


def test_declared_outputs_cover_the_committed_traces_and_figures():
    """Each trace of the committed results/ is a declared output of exactly one scenario, and each scenario
    declares the figures it draws (the manifest of a results folder, @SUITE.add(outputs=...))."""
    from pathlib import Path

    from paper_repro import scenarios

    reg = scenarios.registry()
    traces = Path(__file__).resolve().parents[2] / "results" / "traces"
    names = sorted(p.name[: -len(".parquet")] for p in traces.glob("*.parquet"))
    if not names:
        pytest.skip("the committed results/ hold no traces")
    for n in names:
        owners = [name for name, spec in reg.items() if spec.outputs.matches(n)]
        assert len(owners) == 1, (n, owners)
    for name, spec in reg.items():
        assert spec.outputs.figures == tuple(spec.builders), name
    assert not reg["fig3"].outputs.matches("fig3_switching_extra")


def test_every_simulable_claim_is_declared_by_exactly_one_scenario():
    from paper_repro import scenarios

    owners: dict = {}
    for name, spec in scenarios.registry().items():
        for cid in spec.claims:
            owners.setdefault(cid, []).append(name)
    simulable = {c.claim_id for c in load_claims() if c.simulable}
    assert simulable <= set(owners)
    assert all(len(v) == 1 for v in owners.values()), owners


def test_unknown_claim_id_raises_at_registration():
    from paper_repro.scenarios.suite import Suite, UnknownClaim

    def run(backend, part, ctx):  # pragma: no cover - never called
        raise AssertionError

    with pytest.raises(UnknownClaim, match="'fig3.fal.continous'.*did you mean 'fig3.fal.continuous'"):
        Suite().add(figures=("fig3",), jobs=lambda b6: [("model", "x")], claims=("fig3.fal.continous",),
                    cost=1.0)(run)
    with pytest.raises(ValueError, match="cost"):
        Suite().add(figures=("fig3",), jobs=lambda b6: [], claims=(), cost=0.0)


def test_main_run_options_are_a_field_of_the_spec():
    from core.errors import InvalidParameter
    from paper_repro import scenarios, verdict
    from paper_repro.scenarios.suite import Suite

    with pytest.raises(InvalidParameter, match="main_run_options"):
        Suite().add(figures=("fig3",), jobs=lambda b6: [], claims=(), cost=1.0, main_run_options={"press": "ramp"})
    declared = {(n, p): dict(o) for n, s in scenarios.registry().items() for p, o in s.main_run_options.items()}
    assert declared == {("fig10", "press"): {"event_shape": "ramp_0.2"}}
    assert verdict.main_run_options() == [("fig10", "press", {"event_shape": "ramp_0.2"})]


def test_result_measure_rejects_an_unknown_claim_id():
    from paper_repro.scenarios.common import Result
    from paper_repro.scenarios.suite import UnknownClaim

    r = Result()
    r.measure("fig3.fal.continuous", "model", "tr", "fal", "max_jump")
    r.measure(None, "model", "tr", "fal", "max_jump")  # cross-simulator number: no claim
    with pytest.raises(UnknownClaim, match="no.such.claim"):
        r.measure("no.such.claim", "model", "tr", "fal", "max_jump")
    assert len(r.measurements) == 2


def _res(mod, ids, error=None):
    from paper_repro.measure import Measurement

    rows = [{"m": Measurement(cid, "model", "tr", ("x",), "peak"), "value": 1.0} for cid in ids]
    return {"job": (mod, "model", mod), "rows": rows, "info": {}, "error": error, "seconds": 0.0}


def test_missing_and_undeclared_measurements_fail_the_run():
    from paper_repro.pipeline import coverage_errors
    from paper_repro.scenarios import registry

    fig3 = sorted(registry()["fig3"].claims)
    assert coverage_errors([_res("fig3", fig3)]) == []
    errs = coverage_errors([_res("fig3", fig3[1:])])
    assert len(errs) == 1 and fig3[0] in errs[0]["error"] and "no measurement" in errs[0]["error"]
    errs = coverage_errors([_res("fig3", fig3 + ["fig5.force_error_vs_damping"])])
    assert len(errs) == 1 and "not declared by scenario 'fig3'" in errs[0]["error"]
    # a scenario whose job failed already fails the run: its missing claims are not reported twice
    assert coverage_errors([_res("fig3", [], error="Traceback ...")]) == []
    # a simulable claim that no scenario declares
    claims = load_claims()
    extra = claims[0].__class__(**{**vars(claims[0]), "claim_id": "fig3.extra"})
    errs = coverage_errors([_res("fig3", fig3)], claims + [extra])
    assert len(errs) == 1 and "no registered scenario declares: fig3.extra" in errs[0]["error"]
