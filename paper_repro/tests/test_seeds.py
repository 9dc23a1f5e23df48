"""Seeds are declared inputs (issue 19 item 1): the seed set changes a stochastic job's trace, the same seed
replays it bit for bit, seed index 0 is the committed seeds, undeclared randomness fails the job."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from core.errors import InvalidParameter
from paper_repro import calibration, ensemble, scenarios, seeds
from paper_repro.measure import Measurement
from paper_repro.pipeline import _worker


def test_first_seed_is_the_committed_seeds_and_later_ones_are_fixed():
    from paper_repro.scenarios.context import Seeds

    assert seeds.Draw(0).as_dict() == {"network": 0, "sensor": 7}
    assert seeds.Draw(0).context_seeds() == Seeds()  # the RunContext default is the first seed
    d1, d2 = seeds.Draw(1).as_dict(), seeds.Draw(2).as_dict()
    assert d1 == seeds.Draw(1).as_dict() and d1 != d2 and d1["network"] != d1["sensor"]
    assert seeds.SeedSet(3).draws()[2] == seeds.Draw(2)
    assert seeds.Draw(1, base=seeds.BASE + 1).as_dict() != d1  # the base seed is an input too
    with pytest.raises(InvalidParameter):
        seeds.SeedSet(0)
    with pytest.raises(InvalidParameter):
        seeds.Draw(0).seed("weather")


@pytest.mark.parametrize("fracs, want", [((1,) * 9 + (0,), "reproduced"), ((1,) + (0,) * 9, "deviates"),
                                         ((1, 0), "fragile"), ((1,), "reproduced"), ((0,), "deviates")])
def test_verdict_rule(fracs, want):
    assert seeds.ensemble_verdict(["reproduced" if f else "deviates" for f in fracs]) == want


def test_every_scenario_that_draws_declares_it():
    reg = scenarios.registry()
    stochastic = {n for n, s in reg.items() if s.seeds}
    assert stochastic == {"fig10", "grinding", "friction"}
    assert set(reg["grinding"].seeds) == {"network", "sensor"}


def _fig10(draw):
    from paper_repro.scenarios.context import RunContext
    from paper_repro.scenarios.fig10 import Fig10Reading

    ctx = RunContext(cal=calibration.load(), reading=Fig10Reading(shapes=("step",)))
    if draw is not None:
        ctx = ctx.replace(seeds=draw.context_seeds())
    return scenarios.registry()["fig10"].run("force1d", "inverse", ctx).traces["fig10a_inverse_step"]


def test_seed_changes_a_stochastic_trace_and_replays_bitwise():
    a0, b0 = _fig10(None), _fig10(seeds.Draw(0))
    a1, b1 = _fig10(seeds.Draw(1)), _fig10(seeds.Draw(1))
    for c in a0.columns:  # index 0 is the run without a seed
        assert np.array_equal(a0[c].to_numpy(), b0[c].to_numpy(), equal_nan=True), c
    for c in a1.columns:  # the same seed replays bit for bit
        assert np.array_equal(a1[c].to_numpy(), b1[c].to_numpy(), equal_nan=True), c
    avic = [c for c in a0.columns if "avic" in c]
    assert avic and any(not np.array_equal(a0[c].to_numpy(), a1[c].to_numpy()) for c in avic)
    aic = [c for c in a0.columns if "aic" in c and "avic" not in c]
    assert aic and all(np.array_equal(a0[c].to_numpy(), a1[c].to_numpy()) for c in aic)  # AIC draws nothing


def test_undeclared_randomness_fails_the_job(tmp_path, monkeypatch):
    reg = scenarios.registry()
    spec = reg["fig3"]

    def sneaky(backend, part, ctx):
        seeds.seed(ctx, "sensor")
        return spec.run(backend, part, ctx)

    monkeypatch.setitem(reg._specs, "fig3", dataclasses.replace(spec, run=sneaky))
    r = _worker(("fig3", "model", "fig3", str(tmp_path), calibration.load(), None))
    assert r["error"] and "does not declare" in r["error"]
    monkeypatch.setitem(reg._specs, "fig3", dataclasses.replace(spec, run=sneaky, seeds=("sensor",)))
    r = _worker(("fig3", "model", "fig3", str(tmp_path), calibration.load(), None, seeds.Draw(1)))
    assert r["error"] is None and r["info"]["seed_streams"] == ["sensor"] and r["draw"] == seeds.Draw(1)
    assert not list(tmp_path.iterdir())  # a later seed stores no trace


def test_ensemble_columns_and_seed_table():
    m = Measurement("fig10a.avic.max", "force1d", "fig10a", ("f_avic",), "peak")
    first = [{"job": ("fig10", "force1d", "inverse"), "rows": [{"m": m, "value": 16.5}],
              "info": {"seed_streams": ["network"]}, "error": None, "draw": seeds.FIRST}]
    later = [{"job": ("fig10", "force1d", "inverse"), "rows": [{"m": m, "value": v}], "info": {}, "error": None,
              "draw": seeds.Draw(i)} for i, v in ((1, 16.2), (2, 19.0), (3, 15.9))]
    row = {"claim_id": "fig10a.avic.max", "backend": "force1d", "variant": "primary",
           "trace": "traces/fig10a.parquet", "verdict": "reproduced"}
    (out,) = ensemble.apply([row], first, later)
    assert out["n_seeds"] == 4 and out["seed_fraction"] == repr(0.75) and out["verdict"] == "fragile"
    assert out["first_seed_verdict"] == "reproduced" and out["seeds"] == "4 seed(s)"
    assert float(out["p05"]) < float(out["median"]) < float(out["p95"])
    tab = ensemble.seed_table(first, later)
    assert [t["seed_index"] for t in tab] == [0, 1, 2, 3] and tab[0]["network_seed"] == 0
    assert ensemble.seeded_jobs([("fig10", "force1d", "inverse"), ("fig3", "model", "fig3")], seeds.SeedSet(3),
                                scenarios.registry()) == [(("fig10", "force1d", "inverse"), seeds.Draw(1)),
                                                          (("fig10", "force1d", "inverse"), seeds.Draw(2))]


def test_sweep_verdict_per_reading_is_over_its_seeds():
    from paper_repro.registry import load_claims
    from paper_repro.sweep import engine, verdicts
    from paper_repro.sweep.space import load_space

    space = load_space()
    lit = space.literal()
    per, _ = engine.plan_tasks(space, [lit], ["fig10/force1d", "fig3/model"])
    seeded = engine.seed_tasks(per, 3)
    assert set(seeded[lit.rid]) == {"fig10/force1d"}  # fig3 is deterministic: one run
    ts = seeded[lit.rid]["fig10/force1d"]
    assert [t.seed for t in ts] == [1, 2] and len({t.key for t in ts} | {per[lit.rid]["fig10/force1d"].key}) == 3
    assert engine.Task("j", lit).key == engine.Task("j", lit, 0).key  # seed 0 keeps the cached keys

    def res(v):
        return {"rows": [{"claim_id": "fig10a.avic.max", "backend": "force1d", "variant": "primary", "measured": v}],
                "error": None}

    t0 = per[lit.rid]["fig10/force1d"]
    results = {t0.key: res(16.1), ts[0].key: res(16.3), ts[1].key: res(25.0)}
    cbr = verdicts.claims_by_reading({lit.rid: {"fig10/force1d": t0}}, results, load_claims(),
                                     {lit.rid: {"fig10/force1d": ts}})
    (row,) = cbr.itertuples()
    assert row.n_seeds == 3 and abs(row.seed_fraction - 2 / 3) < 1e-12 and row.verdict == "fragile"
    assert row.measured == repr(16.1)
