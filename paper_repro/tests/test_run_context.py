"""The typed scenario context and the scenario spec reject bad input (issue 23 items 1-2)."""
from __future__ import annotations

import dataclasses

import pytest

from core.errors import InvalidParameter
from paper_repro.registry import RegistryError
from paper_repro.scenarios import fig8_9, fig10
from paper_repro.scenarios.context import RunContext, Seeds, as_context
from paper_repro.scenarios.suite import Outputs, RobotParts, Suite, SweepJob


def test_unknown_field_is_a_type_error_and_the_context_is_frozen():
    with pytest.raises(TypeError, match="press_dt"):
        RunContext(press_dt=1e-3)  # a reading field at the top level: misspelt / misplaced
    with pytest.raises(TypeError, match="rampe"):
        fig10.Fig10Reading(rampe=0.1)
    ctx = RunContext()
    with pytest.raises(dataclasses.FrozenInstanceError):
        ctx.cal = {}
    with pytest.raises(TypeError, match="nope"):
        ctx.replace(nope=1)
    assert ctx.replace(seeds=Seeds(rnn=3)).seeds.rnn == 3 and ctx.seeds == Seeds(rnn=0, sensor=7)


def test_a_dict_is_not_a_context_and_readings_are_typed():
    with pytest.raises(TypeError, match="RunContext"):
        as_context({"cal": None})
    assert as_context(None) == RunContext()
    with pytest.raises(InvalidParameter, match="ctx.reading"):
        RunContext(reading=fig10.Fig10Reading()).reading_of(fig8_9.Fig8Reading)
    with pytest.raises(InvalidParameter, match="fig8_metric"):
        fig8_9.Fig8Reading(metric="peak")
    with pytest.raises(InvalidParameter, match="seeds.sensor"):
        Seeds(sensor=-1)
    with pytest.raises(InvalidParameter, match="press_convention"):
        fig10.Fig10Reading(press_convention="both")


def _run(backend, part, ctx):  # pragma: no cover - never called
    raise AssertionError


def test_the_spec_validates_what_it_carries():
    ok = dict(figures=("fig3",), jobs=lambda b6: [], claims=(), cost=1.0)
    with pytest.raises(InvalidParameter, match="sweep"):
        Suite().add(**ok, sweep={"no_slash": SweepJob("reference")})
    with pytest.raises(InvalidParameter, match="windows"):
        Suite().add(**ok, windows={"w": (2.0, 1.0)})
    with pytest.raises(InvalidParameter, match="events"):
        Suite().add(**ok, events={"e": float("nan")})
    with pytest.raises(InvalidParameter, match="cost"):
        SweepJob("reference", cost=0.0)
    with pytest.raises(InvalidParameter, match="home"):
        RobotParts(home=None)
    with pytest.raises(InvalidParameter, match="outputs"):
        Outputs(traces=("",))
    with pytest.raises(InvalidParameter, match="figures"):
        Suite().add(figures={"fig3": "not a function"}, jobs=ok["jobs"], claims=(), cost=1.0)
    s = Suite()
    s.add(**ok, sweep={"x/reference": SweepJob("reference")}, windows={"w": (0.0, 1.0)})(_run)
    spec = s[__name__.rsplit(".", 1)[-1]]
    assert spec.window("w") == (0.0, 1.0) and s.sweep_jobs()["x/reference"][0] == spec.name
    with pytest.raises(RegistryError, match="no window"):
        spec.window("other")


def test_one_sweep_job_belongs_to_one_scenario():
    ok = dict(figures=("fig3",), jobs=lambda b6: [], claims=(), cost=1.0, sweep={"x/reference": SweepJob("reference")})
    s = Suite()
    s.add(**ok)(_run)

    def run(backend, part, ctx):  # pragma: no cover - never called
        raise AssertionError

    run.__module__ = "elsewhere.other"
    with pytest.raises(RegistryError, match="x/reference"):
        s.add(**ok)(run)
