"""A new scenario is ONE module plus its claim rows (issue 23): a toy scenario with a figure, a sweep
reading and ``--robot`` support, written by this test as one file and imported, with its claim row in
a temporary claims registry.  No other file is edited: the pipeline plans it, the figure table draws it,
the sweep runs it under a reading, and a ``--robot`` run solves its home pose, all from its
``@SUITE.add`` (``paper_repro/scenarios/suite.py``).

(The module lives in a temporary folder, not in ``paper_repro/scenarios/``, so the run here is serial:
a spawned worker imports the scenarios of the package only.)"""
from __future__ import annotations

import csv
import importlib
import sys
import textwrap

import pytest

from paper_repro import figures, pipeline, registry, robot_plan, scenarios
from paper_repro.scenarios import suite
from paper_repro.scenarios.context import RunContext
from paper_repro.sweep import engine
from paper_repro.sweep.space import load_space

TOY = textwrap.dedent('''
    """A toy scenario: a sine of amplitude A on every 6-DOF plant; the reading's event_shape sets A."""
    import numpy as np
    import pandas as pd

    from paper_repro.scenarios.common import Result, RunContext, as_context, joint_home, robot_model
    from paper_repro.scenarios.suite import SUITE, Outputs, RobotParts, SweepJob
    from dataclasses import dataclass

    Q_HOME = np.array([0.0, -1.2, 1.5, -1.87, -1.57, 0.0])


    @dataclass(frozen=True)
    class ToyReading:
        amplitude: float = 1.0


    def reading(rd, cal, backend, part, *, full_run=False):
        return part, RunContext(cal=cal, reading=ToyReading(2.0 if rd["event_shape"] == "step" else 1.0))


    def draw(c):
        import matplotlib.pyplot as plt

        df = c.trace("toy_reference")
        if df is None:
            return None
        fig, ax = plt.subplots()
        ax.plot(df["t"], df["y"])
        ax.axvspan(*c.spec.window("bump"), alpha=0.2)
        return fig


    def home(spec, model):
        return joint_home(RunContext(robot=spec), Q_HOME, 0.1, model)


    def jobs(backends6):
        return [(b, "toy") for b in backends6]


    @SUITE.add(figures={"toy": draw}, jobs=jobs, claims=("toy.amplitude",), cost=0.1,
               sweep={"toy/reference": SweepJob("reference", "toy")}, reading=reading,
               robot=RobotParts(home=home), windows={"bump": (0.25, 0.5)},
               outputs=Outputs(traces=("toy_{backend}",), figures=("toy",)))
    def run(backend, part, ctx):
        ctx = as_context(ctx)
        amp = ctx.reading_of(ToyReading).amplitude
        t = np.linspace(0.0, 1.0, 101)
        r = Result()
        tr = r.add_trace(f"toy_{backend}", pd.DataFrame({"t": t, "y": amp * np.sin(2 * np.pi * t)}))
        r.measure("toy.amplitude", backend, tr, "y", "peak", scenario="toy")
        r.info["home"] = None if ctx.robot is None else list(joint_home(ctx, Q_HOME, 0.1, robot_model(ctx)))
        return r
''')

ROW = {"claim_id": "toy.amplitude", "source": "test", "sentence": "the toy's sine has unit amplitude",
       "quantity": "peak of y", "paper_value": "1.0", "unit": "-", "tolerance": "abs:0.01",
       "tol_reason": "a test row", "kind": "quantitative", "scenario": "toy", "backends": "6dof",
       "role": "validate", "expect": "reproduced", "note": ""}


@pytest.fixture
def toy(tmp_path, monkeypatch):
    """The toy module imported (it registers itself) and its claim row in a temporary claims registry."""
    claims = tmp_path / "claims.csv"
    with open(registry.CLAIMS_FILE, newline="") as f:
        rows = list(csv.DictReader(f))
    with open(claims, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=registry.COLUMNS)
        w.writeheader()
        w.writerows([*rows, ROW])
    monkeypatch.setattr(registry, "CLAIMS_FILE", claims)
    suite.known_claim_ids.cache_clear()
    scenarios.registry()  # the package's own scenarios first
    src = tmp_path / "mods"
    src.mkdir()
    (src / "toy.py").write_text(TOY)
    monkeypatch.syspath_prepend(str(src))
    mod = importlib.import_module("toy")
    try:
        yield mod
    finally:
        scenarios.SUITE.remove("toy")
        sys.modules.pop("toy", None)
        suite.known_claim_ids.cache_clear()


def test_the_suite_derives_every_table_from_the_toy_module(toy):
    spec = scenarios.registry()["toy"]
    assert spec.run is toy.run and "toy" in pipeline.figure_ids()
    assert ("toy", toy.draw) in figures.BUILDERS
    assert engine.job_parts()["toy/reference"] == ("toy", "reference", "toy")
    assert "toy" in engine.READING_MODULES
    assert pipeline.plan(["toy"], ["reference"]) == [("toy", "reference", "toy")]
    assert robot_plan.on_robot("toy", "reference", "toy") and not robot_plan.on_robot("fig3", "model", "fig3")


def test_the_pipeline_runs_the_toy_and_draws_its_figure(toy, tmp_path):
    out = tmp_path / "out"
    s = pipeline.run_all(out, ["toy"], ["reference"], jobs=1, progress=False, executor="serial")
    assert not s["errors"], s["errors"]
    assert (out / "traces" / "toy_reference.parquet").is_file() and (out / "figures" / "toy.png").stat().st_size
    with open(out / "claims.csv", newline="") as f:
        (row,) = [r for r in csv.DictReader(f) if r["claim_id"] == "toy.amplitude"]
    assert row["backend"] == "reference" and float(row["measured"]) == pytest.approx(1.0, abs=1e-3)
    assert row["verdict"] == "reproduced"


def test_the_sweep_runs_the_toy_under_a_reading(toy):
    lit = load_space().literal()
    for shape, amp in (("step", 2.0), ("ramp_0.2", 1.0)):
        r = lit.replace(event_shape=shape)
        part, ctx = engine.job_ctx("toy", "reference", "toy", r, {})
        assert isinstance(ctx, RunContext) and ctx.reading.amplitude == amp
        res = engine.run_task("toy/reference", r.items, {})
        assert res["error"] is None, res["error"]
        (row,) = res["rows"]
        assert row["claim_id"] == "toy.amplitude" and row["measured"] == pytest.approx(amp, abs=2e-3)


def test_a_robot_run_solves_the_toy_home_first(toy):
    from core.model import default_urdf
    from paper_repro.robot_task import load_robot

    spec = robot_plan.preflight(load_robot(default_urdf(), "tool_tip"), {"toy"})
    assert set(spec.homes) == {"toy"} and len(spec.homes["toy"]) == 6
    assert pipeline.plan(["toy"], ["reference"], robot=spec) == [("toy", "reference", "toy")]
