"""``python -m paper_repro run --reading`` (issue 8 item 10): resolving a reading, what applies where,
the run's folder, and bit-identical traces through the machinery at the literal reading."""
from __future__ import annotations

import csv
import json

import numpy as np
import pandas as pd
import pytest

from paper_repro import calibration
from paper_repro.cli import main
from paper_repro.pipeline import _worker
from paper_repro.scenarios.context import RunContext
from paper_repro.sweep import best_run
from paper_repro.sweep.report import best_run_note
from paper_repro.sweep.space import load_space


@pytest.fixture(scope="module")
def space():
    return load_space()


def _fake_sweep(tmp_path, space, reading, drop_axis=None):
    d = tmp_path / "sw" / "sweep"
    d.mkdir(parents=True)
    (d / "meta.json").write_text(json.dumps({"best": reading.rid, "code_version": "x", "exploratory": True,
                                             "best_objective": 0.1}))
    names = [n for n in space.names if n != drop_axis]
    with open(d / "readings.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["reading_id", *names, "design"])
        w.writeheader()
        for r in (space.literal(), reading):
            w.writerow({"reading_id": r.rid, **{k: v for k, v in r.as_dict().items() if k in names}, "design": "oat"})
    return tmp_path / "sw"


def test_resolve_best_id_literal_and_errors(tmp_path, space):
    r = space.literal().replace(fig10_servo="servo_50hz", dob_gain="beta5")
    sw = _fake_sweep(tmp_path, space, r)
    got, src = best_run.resolve("best", sw, space)
    assert got == r and src["sweep_reading_id"] == r.rid and src["sweep_exploratory"]
    assert best_run.resolve(r.rid, sw, space)[0] == r
    assert best_run.resolve("literal", tmp_path / "none", space)[0] == space.literal()
    with pytest.raises(best_run.ReadingError, match="no sweep output"):
        best_run.resolve("best", tmp_path / "none", space)
    with pytest.raises(best_run.ReadingError, match="not in"):
        best_run.resolve("0123456789ab", sw, space)


def test_resolve_fills_axes_the_sweep_did_not_have(tmp_path, space):
    r = space.literal().replace(fig10_servo="servo_50hz")
    sw = _fake_sweep(tmp_path, space, r, drop_axis="control_rate_6dof")
    got, src = best_run.resolve("best", sw, space)
    assert got == r and src["axes_filled_literal"] == ["control_rate_6dof"]


def test_plan_reading_applies_per_plant_and_reports_the_rest(space):
    cal = calibration.load()
    r = space.literal().replace(fig10_servo="servo_50hz", dob_gain="beta5", gain57="direct")
    todo = [("fig10", "force1d", "inverse"), ("fig10", "force1d", "direct"), ("fig10", "reference", "press"),
            ("fig10", "mujoco", "press"), ("fig8_9", "dart", "fig8_9"), ("grinding", "reference", "grinding"),
            ("fig3", "model", "fig3")]
    jobs, app = best_run.plan_reading(todo, r, cal, space)
    by = {(m, b): (p, c) for m, b, p, c in jobs}
    assert [(m, b) for m, b, _, _ in jobs].count(("fig10", "force1d")) == 1  # one convention: the reading's
    part, ctx = by[("fig10", "force1d")]
    assert part == "direct" and "servo" in ctx.plant_options and ctx.reading.shapes == ("step",)
    for be in ("reference", "mujoco"):
        rd = by[("fig10", be)][1].reading
        assert rd.dob_beta == 5.0 and rd.press_convention == "direct"
    assert by[("fig8_9", "dart")][1].reading.dob_beta == 5.0
    g = by[("grinding", "reference")][1].reading  # the grinding reading at its literal options, variant runs included
    assert (g.disturbance, g.path, g.process, g.nftsmc, g.variants) == ("normal", "straight", None, {}, True)
    assert by[("fig3", "model")][1] == RunContext(cal=cal)
    na = {(a["axis"], a["job"]): a["reason"] for a in app if not a["applied"]}
    assert set(na) == {("fig10_servo", "fig10/reference"), ("fig10_servo", "fig10/mujoco"),
                       ("dob_gain", "grinding/reference"), ("dob_gain", "fig10/force1d")}  # 1-DOF: no observer
    assert "fig10/force1d" in na[("fig10_servo", "fig10/mujoco")] and "ctx" in na[("dob_gain", "grinding/reference")]
    assert {(a["axis"], a["job"]) for a in app if a["applied"]} >= {("fig10_servo", "fig10/force1d"),
                                                                      ("dob_gain", "fig8_9/dart")}


def test_literal_reading_traces_are_bit_identical_to_the_plain_run(tmp_path, space, monkeypatch):
    """Figs. 8-9 through the machinery (plan_reading -> fig8_ctx at the literal reading -> the pipeline's worker
    with a ctx) against the plain worker (no ctx): every trace column bitwise equal, every claim value equal.
    (The Fig. 10 AVIC runs are not: the sweep's literal avic_start maps to another damping floor than the
    plain run's RNNParams defaults; reported to the lead, not this module's mapping.)"""
    from paper_repro.scenarios import fig8_9

    for k, v in (("T", 1.5), ("T_DIST", 0.3), ("D_DIST", 0.1)):  # short, with every recipe's window inside
        monkeypatch.setattr(fig8_9, k, v)
    cal = calibration.load()
    (job,), app = best_run.plan_reading([("fig8_9", "reference", "fig8_9")], space.literal(), cal, space)
    assert app == [] and job[3].reading is not None  # the literal reading's ctx is not empty: really exercised
    plain, via = tmp_path / "plain", tmp_path / "via"
    plain.mkdir()
    via.mkdir()
    r0 = _worker(("fig8_9", "reference", "fig8_9", str(plain), cal, None))  # None: no --robot
    r1 = _worker((*job[:3], str(via), cal, None, job[3]))
    assert r0["error"] is None and r1["error"] is None
    names = sorted(p.name for p in via.iterdir())
    assert names == sorted(p.name for p in plain.iterdir()) and names
    for n in names:
        a, b = pd.read_parquet(plain / n), pd.read_parquet(via / n)
        assert list(a.columns) == list(b.columns)
        for c in a.columns:
            assert np.array_equal(a[c].to_numpy(), b[c].to_numpy()), (n, c)
    v0 = [(r["m"], r["value"]) for r in r0["rows"]]
    v1 = [(r["m"], r["value"]) for r in r1["rows"]]
    assert [m for m, _ in v0] == [m for m, _ in v1]
    assert all(x == y or (np.isnan(x) and np.isnan(y)) for (_, x), (_, y) in zip(v0, v1))


def test_cli_run_reading_writes_a_marked_folder(tmp_path, space, capsys):
    r = space.literal().replace(fig10_servo="servo_50hz")
    sw = _fake_sweep(tmp_path, space, r)
    out = tmp_path / "best"
    assert main(["run", "--reading", "best", "--sweep", str(sw), "--figure", "fig3", "--out", str(out),
                 "--quiet"]) == 0
    info = json.loads((out / "reading.json").read_text())
    assert info["reading_id"] == r.rid and info["deviations"] == {"fig10_servo": "servo_50hz"}
    with open(out / "claims.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows and all(x["reading"] == r.rid for x in rows)
    rep = (out / "REPORT.md").read_text()
    assert "## Sweep reading of this run" in rep and r.rid in rep and "fig10_servo=servo_50hz" in rep
    # the sweep's report links the run when it lies in the sweep folder's best/
    assert "best/REPORT.md" not in best_run_note(sw, {"best": r.rid})
    (sw / "best").mkdir()
    (sw / "best" / "reading.json").write_text((out / "reading.json").read_text())
    assert "[`best/REPORT.md`](best/REPORT.md)" in best_run_note(sw, {"best": r.rid})


def test_cli_run_reading_refusals(tmp_path, capsys):
    from paper_repro._cli_checks import REPO_RESULTS

    assert main(["run", "--reading", "best", "--sweep", str(tmp_path), "--out", str(tmp_path / "o"),
                 "--figure", "fig3"]) == 2
    assert "no sweep output" in capsys.readouterr().err
    assert main(["run", "--reading", "literal", "--out", str(REPO_RESULTS), "--figure", "fig3"]) == 2
    assert "never replaces the literal" in capsys.readouterr().err
    assert main(["run", "--reading", "literal", "--check", "--out", str(tmp_path / "o"), "--figure", "fig3"]) == 2
    (tmp_path / "keep").mkdir()
    (tmp_path / "keep" / "x.txt").write_text("mine")
    assert main(["run", "--reading", "literal", "--out", str(tmp_path / "keep"), "--figure", "fig3"]) == 2
    assert (tmp_path / "keep" / "x.txt").read_text() == "mine"
