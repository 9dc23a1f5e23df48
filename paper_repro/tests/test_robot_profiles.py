"""Robot profiles (``--robot-profile``, paper_repro/robot_options.py): the committed profiles of the Z1 and the
Kinova make each of them one run of Figs. 8-9, the press and grinding; per-group task placement
(``[placement.GROUP]``, the scenarios' ``RobotParts.placement``) and its validation.  Home poses only (IK, no
simulation); the full runs are ``python -m paper_repro.robot_table``'s (docs/ROBOT.md).

example-robot-data's robots; skipped when absent unless ``HFPC_REQUIRE_ROBOTS=1`` (as test_robot_cli.py).
"""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

from core.errors import InvalidParameter, TaskOutOfReach
from paper_repro.robot_options import load_from_args
from paper_repro.robot_plan import for_scenario, placement_groups, preflight
from paper_repro.robot_task import load_robot
from paper_repro.sweep.cache import robot_key
from paper_repro.tests.test_robot_cli import _robot

PROFILES = Path(__file__).resolve().parents[1] / "data" / "robots"
Z1 = ("z1_description/urdf/z1.urdf", "gripperMover", PROFILES / "z1.toml")
KINOVA = ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", PROFILES / "kinova_j2s6s200.toml")
ARM = ("fig8_9", "fig10", "grinding")  # Figs. 8-9, the press, grinding


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("HFPC_ROBOT_CACHE", str(tmp_path_factory.getbasetemp() / "robots"))


def _args(rel, tool, profile, **kw):
    a = dict(robot=_robot(rel), tool_frame=tool, task_scale=None, lock=None, lock_outside_chain=None,
             regularise_inertia=None, robot_profile=str(profile), tool_rpy=None)
    return SimpleNamespace(**{**a, **kw})


def test_scenarios_declare_the_placement_groups():
    from paper_repro import scenarios

    reg = scenarios.registry()
    assert placement_groups() == ("contact", "tracking")
    assert {n: reg[n].robot.placement for n in ARM} == {"fig8_9": "tracking", "fig10": "contact",
                                                        "grinding": "contact"}


@pytest.mark.parametrize("robot", [Z1, KINOVA], ids=["z1", "kinova"])
def test_committed_profile_makes_every_arm_scenario_one_run(robot):
    spec = preflight(load_from_args(_args(*robot)), set(ARM))
    assert set(spec.homes) == set(ARM) and spec.dof == 6


def test_kinova_profile_places_each_group_at_its_scale_and_neither_scale_fits_both():
    rel, tool, prof = KINOVA
    spec = load_from_args(_args(*KINOVA))
    assert spec.placements == (("contact", 0.95), ("tracking", 0.6))
    assert [for_scenario(spec, m).scale for m in ARM] == [0.6, 0.95, 0.95]
    assert for_scenario(spec, "fig8_9").scale_source == "robot profile [placement.tracking]"
    d = spec.as_dict()["placements"]
    assert d["contact"]["task_scale"] == 0.95 and d["tracking"]["task_scale"] == 0.6
    for s in (0.6, 0.95):  # either scale for everything: one group's home is out of reach
        with pytest.raises(TaskOutOfReach):
            preflight(load_robot(_robot(rel), tool, s), {"fig8_9" if s == 0.95 else "grinding"})
    # the command line wins: --task-scale places every scenario, the groups' included
    one = load_from_args(_args(*KINOVA, task_scale=0.6))
    assert one.placements == () and for_scenario(one, "grinding").scale == 0.6
    assert robot_key(one) != robot_key(spec)  # the sweep's cache tells the two placements apart


def test_z1_profile_locks_the_gripper_and_turns_the_tool_frame():
    spec = load_from_args(_args(*Z1))
    d = spec.derivation
    assert [(x["joint"], x["value"]) for x in d["locked"]] == [("jointGripper", 0.0)]
    assert spec.tool_frame == "hfpc_tool" and d["tool_parent"] == "gripperMover" and spec.placements == ()


@pytest.mark.parametrize("text, words", [
    ("[placement.pressing]\ntask_scale = 0.9\n", "unknown: ['pressing']"),
    ("[placement.contact]\nscale = 0.9\n", "task_scale"),
    ("placement = 1\n", "[placement.GROUP]"),
])
def test_bad_placement_tables_are_typed_errors(text, words, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(InvalidParameter, match="robot_profile") as e:
        load_from_args(_args(*KINOVA[:2], p))
    assert words in str(e.value)


def test_bad_placement_scale_is_a_typed_error(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[placement.contact]\ntask_scale = -1\n")
    with pytest.raises(InvalidParameter, match="placement.contact.task_scale"):
        load_from_args(_args(*KINOVA[:2], p))


def test_robot_parts_placement_is_a_group_name():
    from paper_repro.scenarios.suite import RobotParts

    with pytest.raises(InvalidParameter, match="placement"):
        RobotParts(home=lambda spec, model: None, placement="two words")


def test_the_run_and_the_sweep_give_each_scenario_its_groups_placement(monkeypatch):
    """The run's worker (``pipeline._worker``) and the sweep's task (``sweep.engine.run_task``) hand each scenario
    the robot placed for its group (the scenario's run function replaced by one recording its context)."""
    import dataclasses

    from paper_repro import calibration, pipeline, scenarios
    from paper_repro.scenarios.common import Result
    from paper_repro.sweep import engine
    from paper_repro.sweep.space import load_space

    spec = load_from_args(_args(*KINOVA))
    reg, seen = scenarios.registry(), []

    def record(backend, part, ctx):
        seen.append(ctx.robot.scale)
        return Result()

    for name in ("fig8_9", "fig10"):
        monkeypatch.setitem(reg._specs, name, dataclasses.replace(reg[name], run=record))
    for mod, part in (("fig8_9", "fig8_9"), ("fig10", "press")):
        out = pipeline._worker((mod, "reference", part, "/nonexistent", None, spec))
        assert out["error"] is None, out["error"]
    space = load_space()
    for job in ("fig8_9/reference", "fig10/reference"):
        res = engine.run_task(job, space.projection(space.literal(), job).items, calibration.load(), spec)
        assert res["error"] is None, res["error"]
    assert seen == [0.6, 0.95, 0.6, 0.95]
