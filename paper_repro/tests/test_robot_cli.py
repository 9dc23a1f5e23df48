"""``python -m paper_repro run --robot PATH --tool-frame NAME``: your own arm (paper_repro/robot_task.py).

The tests on public robots use example-robot-data's UR10 and Panda and skip only where that
package is not installed (``HFPC_REQUIRE_ROBOTS=1`` turns the skip into a failure), as
tests/test_robots.py does.
"""
from __future__ import annotations

import csv
import json
import os
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

from core.errors import InvalidParameter, TaskOutOfReach
from core.model import RobotModel, default_urdf
from paper_repro.cli import main
from paper_repro.robot_plan import preflight
from paper_repro.robot_task import load_robot
from paper_repro.scenarios.context import RunContext

REQUIRE = os.environ.get("HFPC_REQUIRE_ROBOTS", "").strip() == "1"


def _robots_dir() -> Path | None:
    """example-robot-data's ``robots/`` directory (the lookup of tests/test_robots.py), or None."""
    try:  # example-robot-data <= 4 ships a Python module
        import example_robot_data as erd  # type: ignore[import-not-found]

        return Path(erd.getModelPath("ur_description/urdf/ur5_robot.urdf")) / "robots"
    except Exception:
        pass
    try:  # >= 5: data only, under the cmeel prefix
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    d = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return d if d.is_dir() else None


def _robot(rel: str) -> str:
    d = _robots_dir()
    if d is None or not (d / rel).is_file():
        msg = f"example-robot-data ({rel}) is not installed: pip install 'example-robot-data>=4'"
        if REQUIRE:
            pytest.fail(msg + " (required: HFPC_REQUIRE_ROBOTS=1)")
        pytest.skip(msg)
    return str(d / rel)


UR10 = "ur_description/urdf/ur10_robot.urdf"
PANDA = "panda_description/urdf/panda.urdf"


def _one_line_error(capsys, rc):
    err = capsys.readouterr().err
    assert rc == 2
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


# ---------------------------------------------------------------------------- the run itself
@pytest.fixture(scope="module")
def ur10_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("robot") / "ur10"
    rc = main(["run", "--robot", _robot(UR10), "--tool-frame", "tool0", "--figure", "fig8", "fig10",
               "--backend", "reference", "--out", str(out), "--quiet"])
    return rc, out


def test_ur10_runs_fig8_and_the_press_to_completion(ur10_run):
    rc, out = ur10_run
    assert rc == 0
    with open(out / "claims.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    measured = [r for r in rows if r["backend"] == "reference"]
    ids = {r["claim_id"] for r in measured}
    assert {"fig8.nftsmc.fastest", "fig9.smc.chattering", "fig10a.avic.max", "fig10d.aic.settling"} <= ids
    assert all(r["measured"] not in ("", "nan") for r in measured if r["claim_id"] == "fig10a.avic.max")
    # every verdict on another arm is labelled as such; the paper's values are not expectations there
    assert measured and all(r["verdict"].startswith("other-robot:") and r["expected"] == "other-robot"
                            for r in measured)
    assert all(r["robot_urdf"] == _robot(UR10) and r["tool_frame"] == "tool0" and r["robot_dof"] == "6"
               for r in rows)
    assert not [r for r in rows if r["backend"] == "force1d"]  # the 1-DOF plant does not run on an arm


def test_ur10_run_names_the_robot_everywhere_and_lists_what_it_skipped(ur10_run):
    import pyarrow.parquet as pq

    _, out = ur10_run
    rep = (out / "REPORT.md").read_text()
    head = rep.split("## Headline")[0]
    assert _robot(UR10) in head and "`tool0`" in head and "6 DOF" in head
    assert "other-robot:deviates" in head  # how to read the verdicts
    assert "`fig10/force1d/inverse`" in head and "`fig10/force1d/direct`" in head  # skipped, with the reason
    run = json.loads((out / "run.json").read_text())
    assert run["robot"]["urdf"] == _robot(UR10) and set(run["robot"]["homes"]) == {"fig8_9", "fig10"}
    assert [j for j, _ in run["skipped"]] == ["fig10/force1d/direct", "fig10/force1d/inverse"]
    traces = sorted((out / "traces").glob("*.parquet"))
    assert traces
    for t in traces:
        md = pq.read_schema(t).metadata
        assert md[b"hfpc.robot"].decode() == _robot(UR10) and md[b"hfpc.tool_frame"] == b"tool0"


def test_ur10_homes_put_the_tool_on_the_placed_targets_inside_the_limits():
    from paper_repro.scenarios import fig8_9, fig10

    spec = preflight(load_robot(_robot(UR10), "tool0"), {"fig8_9", "fig10"})
    m = spec.model()
    q = np.array(spec.homes["fig10"])
    task = fig10.press_task(RunContext(robot=spec))
    p, R = m.fk(q)
    # CLIK stops at |log6 error| < 1e-9: the pose agrees to that order (1e-8 leaves room for the rounding of fk)
    np.testing.assert_allclose(p, spec.place(fig10.PRESS_CENTRE), atol=1e-8)
    np.testing.assert_allclose(R, task.orientation, atol=1e-8)
    qh = np.array(spec.homes["fig8_9"])
    margin = fig8_9.A + fig8_9.OFFSET  # the Fig. 8 trajectory stays inside the limits
    assert np.all(qh >= m.lower + margin) and np.all(qh <= m.upper - margin)
    p8, R8 = m.fk(qh)
    p_proj, R_proj = RobotModel().fk(fig8_9.Q_HOME)
    np.testing.assert_allclose(p8, spec.place(p_proj), atol=1e-8)
    np.testing.assert_allclose(R8, R_proj, atol=1e-8)


# ---------------------------------------------------------------------------- placement on the project arm
def test_the_project_arm_as_robot_is_the_identity_placement():
    """--robot on the project's own URDF: scale 1, points unchanged, the Fig. 8 home is Q_HOME itself
    (the CLIK seed is Q_HOME, where the error is already 0), the press home is the project's own IK pose."""
    from paper_repro.scenarios import fig8_9, fig10

    spec = preflight(load_robot(default_urdf(), "tool_tip"), {"fig8_9", "fig10"})
    assert spec.scale == 1.0 and spec.scale_source == "reach ratio"
    np.testing.assert_array_equal(spec.place([0.5, 0.11, 0.2]), [0.5, 0.11, 0.2])
    np.testing.assert_array_equal(spec.homes["fig8_9"], fig8_9.Q_HOME)
    model = RobotModel()
    q_own = fig10.press_task(RunContext()).initial_configuration(model)
    # two IK iterations (ours and RobotModel.ik_dls) from the same seed onto the same pose: 1e-6 rad
    np.testing.assert_allclose(spec.homes["fig10"], q_own, atol=1e-6)


def test_task_scale_moves_the_targets_and_is_validated():
    spec = load_robot(default_urdf(), "tool_tip", task_scale=0.5)
    assert spec.scale == 0.5 and spec.scale_source == "--task-scale"
    s0 = np.array(spec.shoulder)
    np.testing.assert_allclose(spec.place(s0 + [0.4, 0.0, 0.0]), s0 + [0.2, 0.0, 0.0])
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(InvalidParameter, match="task_scale"):
            load_robot(default_urdf(), "tool_tip", task_scale=bad)


# ---------------------------------------------------------------------------- typed errors
def test_unknown_tool_frame_lists_the_frames_with_a_hint():
    with pytest.raises(InvalidParameter, match="tool_frame") as e:
        load_robot(_robot(UR10), "tool_0")
    msg = str(e.value)
    assert "Did you mean 'tool0'?" in msg and "'wrist_3_link'" in msg and "ur10_robot.urdf" in msg


def test_out_of_reach_is_a_typed_error_before_any_simulation(tmp_path, capsys):
    spec = load_robot(_robot(UR10), "tool0", task_scale=3.0)
    with pytest.raises(TaskOutOfReach) as e:
        preflight(spec, {"fig10"})
    msg = str(e.value)
    assert _robot(UR10) in msg and "'tool0'" in msg and f"reach {spec.reach:.3f} m" in msg
    assert e.value.reach == spec.reach and isinstance(e.value, InvalidParameter)
    out = tmp_path / "far"
    rc = main(["run", "--robot", _robot(UR10), "--tool-frame", "tool0", "--task-scale", "3", "--figure", "fig10",
               "--backend", "reference", "--out", str(out), "--quiet"])
    line = _one_line_error(capsys, rc)
    assert "task target" in line and "reach" in line
    assert not out.exists() and not list(tmp_path.glob(".far.tmp-*"))  # nothing ran, nothing written


def test_missing_urdf_is_a_typed_error(tmp_path, capsys):
    with pytest.raises(InvalidParameter, match="no such file"):
        load_robot(tmp_path / "nope.urdf", "tool0")
    rc = main(["run", "--robot", str(tmp_path / "nope.urdf"), "--tool-frame", "tool0", "--out", str(tmp_path / "o")])
    assert "nope.urdf" in _one_line_error(capsys, rc)


def test_the_panda_loads_with_its_fingers_locked_by_default_and_with_them_on_request():
    """Issue 24: no joint-count refusal any more; the fingers, off the chain to the TCP, are locked by default."""
    spec = load_robot(_robot(PANDA), "panda_hand_tcp")
    assert spec.dof == 7 and spec.model_urdf and spec.plant_urdf != spec.urdf
    assert [x["joint"] for x in spec.derivation["locked"]] == ["panda_finger_joint1", "panda_finger_joint2"]
    assert load_robot(_robot(PANDA), "panda_hand_tcp", lock_outside_chain=False).dof == 9


@pytest.mark.parametrize("argv, words", [
    (["--robot", "X.urdf"], "go together"),
    (["--tool-frame", "tool0"], "go together"),
    (["--robot", "X.urdf", "--tool-frame", "tool0", "--check"], "--check"),
])
def test_cli_misuse_is_one_line_exit_2(argv, words, capsys, tmp_path):
    rc = main(["run", *argv, "--out", str(tmp_path / "o")])
    assert words in _one_line_error(capsys, rc)


def test_cli_refuses_the_project_results_folder_for_another_robot(capsys):
    rc = main(["run", "--robot", default_urdf(), "--tool-frame", "tool_tip"])
    assert "results/" in _one_line_error(capsys, rc)


# ---------------------------------------------------------------------------- the sweep takes the same options
def test_sweep_runs_only_the_arm_jobs_and_labels_its_verdicts():
    import pandas as pd

    from paper_repro.robot_plan import sweep_jobs
    from paper_repro.robot_task import label_frame
    from paper_repro.sweep import engine

    keep, skip = sweep_jobs(engine.jobs_for(("force1d", "reference")), engine.JOB_PARTS)
    assert sorted(keep) == ["fig10/reference", "fig8_9/reference", "grinding/reference"]
    assert {j for j, _ in skip} == {"fig3/model", "fig7/model", "fig5/force1d", "fig10/force1d"}
    assert all("not on an arm" in why for _, why in skip)
    spec = load_robot(default_urdf(), "tool_tip")
    df = pd.DataFrame({"claim_id": ["a", "b", "c"], "literal_verdict": ["reproduced", "deviates", "calibration"],
                       "verdict": ["deviates", "not-simulable", "reproduced"]})
    lab = label_frame(df, spec)
    assert list(lab.literal_verdict) == ["other-robot:reproduced", "other-robot:deviates", "calibration"]
    assert list(lab.verdict) == ["other-robot:deviates", "not-simulable", "other-robot:reproduced"]
    assert set(lab.robot_urdf) == {default_urdf()} and set(lab.tool_frame) == {"tool_tip"}
    assert label_frame(df, None) is df  # the project arm's sweep is unchanged


def test_sweep_task_on_the_robot_measures_what_the_run_measures(ur10_run):
    """The sweep's fig8_9 job under the literal reading, on the UR10, gives the run's numbers exactly."""
    from paper_repro import calibration
    from paper_repro.sweep import engine
    from paper_repro.sweep.space import load_space

    rc, out = ur10_run
    spec = preflight(load_robot(_robot(UR10), "tool0"), {"fig8_9"})
    space = load_space()
    res = engine.run_task("fig8_9/reference", space.projection(space.literal(), "fig8_9/reference").items,
                          calibration.load(), spec)
    assert res["error"] is None and res["rows"]
    with open(out / "claims.csv", newline="") as f:
        run = {(r["claim_id"], r["variant"]): r["measured"] for r in csv.DictReader(f) if r["backend"] == "reference"}
    for row in res["rows"]:
        assert repr(row["measured"]) == run[(row["claim_id"], row["variant"])]


@pytest.mark.parametrize("argv", [["--robot", "X.urdf"], ["--tool-frame", "tool0"],
                                  ["--robot", "/nonexistent/arm.urdf", "--tool-frame", "tool0"]])
def test_sweep_cli_misuse_is_one_line_exit_2(argv, capsys, tmp_path):
    rc = main(["sweep", *argv, "--out", str(tmp_path / "s"), "--serial", "--quiet"])
    _one_line_error(capsys, rc)
    assert not (tmp_path / "s").exists()


def test_a_selection_with_nothing_for_an_arm_says_so(capsys, tmp_path):
    rc = main(["run", "--robot", default_urdf(), "--tool-frame", "tool_tip", "--figure", "fig3", "fig5",
               "--out", str(tmp_path / "o")])
    captured = capsys.readouterr()
    assert rc == 2 and "runs on another arm" in captured.err and "Traceback" not in captured.err
    assert "skipped on this robot: fig3/model/fig3" in captured.out  # what was skipped, and why
    assert not (tmp_path / "o").exists()
