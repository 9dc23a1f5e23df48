"""A ``--robot`` run's plan: which jobs run on another arm, their home poses before any simulation, the
outputs that name the robot.  Everything comes from the scenarios' ``@SUITE.add(robot=RobotParts(...))``
(``paper_repro/scenarios/suite.py``); loading and placing the robot is ``paper_repro/robot_task.py``."""
from __future__ import annotations

import csv
import json
from pathlib import Path

from paper_repro import report, scenarios
from paper_repro.robot_task import ROBOT_COLUMNS, RobotSpec

__all__ = ["preflight", "skipped", "sweep_jobs", "write_robot_outputs", "on_robot", "for_scenario", "placement_groups"]


def _dof(robot) -> int:
    return robot.dof if isinstance(robot, RobotSpec) else 6


def on_robot(mod, be, part, robot=None) -> bool:
    """Does job (scenario ``mod``, plant ``be``, part ``part``) run on another arm (``robot``, a RobotSpec)?"""
    return scenarios.registry().on_robot(mod, be, part, _dof(robot))


def placement_groups() -> tuple[str, ...]:
    """The placement groups the registered scenarios declare (``RobotParts.placement``): the keys a robot
    profile's ``[placement.GROUP]`` may use."""
    reg = scenarios.registry()
    return tuple(sorted({s.robot.placement for _, s in reg.items() if s.robot is not None and s.robot.placement}))


def for_scenario(robot, mod):
    """``robot`` (a RobotSpec or None) placed for scenario ``mod``: its ``RobotParts.placement`` group's task
    placement (a robot profile's ``[placement.GROUP]``, :meth:`RobotSpec.placed`); the robot itself otherwise."""
    if robot is None or not getattr(robot, "placements", ()):
        return robot
    reg = scenarios.registry()
    parts = reg[mod].robot if mod in reg else None
    return robot if parts is None else robot.placed(parts.placement)


def preflight(spec: RobotSpec, modules) -> RobotSpec:
    """Every home pose the planned scenarios ``modules`` need, solved now (before any simulation): each
    scenario's ``RobotParts.home``, the same call the scenario makes.

    A target out of reach raises :class:`core.errors.TaskOutOfReach`.  Returns ``spec`` with ``homes`` filled."""
    reg = scenarios.registry()
    model = spec.model()
    homes = {}
    for name in sorted(set(modules)):
        if name in reg and reg[name].robot is not None:  # each at its placement group's task placement
            homes[name] = tuple(map(float, reg[name].robot.home(for_scenario(spec, name), model)))
    return RobotSpec(**{**{f: getattr(spec, f) for f in spec.__dataclass_fields__}, "homes": homes})


def _why(mod, be, part, robot=None) -> str:
    reg = scenarios.registry()
    if be in ("force1d", "model"):
        return (f"runs on the {'1-DOF force plant' if be == 'force1d' else 'closed forms / 1-DOF model'} "
                f"({be!r}), not on an arm: its numbers do not depend on the robot")
    if mod not in reg or reg[mod].robot is None:
        figs = ", ".join(reg[mod].figures) if mod in reg else mod
        return (f"the paper's own-arm figure ({figs}): not declared runnable on another arm (the scenario's "
                "@SUITE.add(robot=...))")
    if reg[mod].robot.runs(part) and reg[mod].robot.full_pose and _dof(robot) < 6:
        return ("needs a full 6-D tool pose (the hybrid controller's task frame: 3 positions + 3 rotations); "
                f"this robot has {_dof(robot)} joints")
    return f"part {part!r} is not one of the parts that run on another arm {reg[mod].robot.parts}"


def skipped(plan_all, planned, robot=None) -> list[tuple[str, str]]:
    """[(scenario job, why)] of the jobs a ``--robot`` run does not run (never silently)."""
    ran = set(planned)
    out = {}
    for mod, be, part in plan_all:
        if (mod, be, part) in ran:
            continue
        out.setdefault(f"{mod}/{be}/{part}" if be in ("force1d", "model") else f"{mod}/{part}",
                       _why(mod, be, part, robot))
    return sorted(out.items())


def sweep_jobs(job_list, job_parts=None) -> tuple[list[str], list[tuple[str, str]]]:
    """(the sweep jobs of ``job_list`` that run on another arm, [(job, why)] of the others).
    ``job_parts``: {job: (scenario, plant, part)} (default: the suite's sweep jobs)."""
    if job_parts is None:
        job_parts = {j: (m, sj.plant, sj.part) for j, (m, sj) in scenarios.registry().sweep_jobs().items()}
    keep, skip = [], []
    for job in job_list:
        mod, be, part = job_parts[job]
        if on_robot(mod, be, part):
            keep.append(job)
        elif be in ("force1d", "model"):
            skip.append((job, f"runs on the {'1-DOF force plant' if be == 'force1d' else 'closed forms'} ({be!r}), "
                              "not on an arm: its numbers do not depend on the robot"))
        elif scenarios.registry()[mod].robot is None:
            skip.append((job, "the paper's own-arm figure: not declared runnable on another arm"))
        else:
            skip.append((job, f"part {part!r} does not run on another arm"))
    return keep, skip


def write_robot_outputs(out, rows, spec: RobotSpec, skipped_jobs) -> None:
    """Name the robot in every output of a ``--robot`` run written to ``out`` (the run's temporary folder):
    claims.csv and cross_sim.csv gain ``robot_urdf, tool_frame, robot_dof`` columns, run.json a ``robot``
    entry (placement, homes) and the skipped jobs, REPORT.md its robot section (``robot_task.report_lines``).
    The traces carry the same three keys as parquet metadata (``hfpc.robot``, ``hfpc.tool_frame``, ``hfpc.dof``)."""
    out = Path(out)
    extra = {"robot_urdf": spec.urdf, "tool_frame": spec.tool_frame, "robot_dof": spec.dof}
    (out / "claims.csv").write_text(report._csv(rows, (*report.CLAIM_COLUMNS, *ROBOT_COLUMNS)))
    cs = out / "cross_sim.csv"
    if cs.is_file():
        with open(cs, newline="") as f:
            rd = csv.DictReader(f)
            cols, crow = list(rd.fieldnames or []), [{**r, **extra} for r in rd]
        cs.write_text(report._csv(crow, (*cols, *ROBOT_COLUMNS)))
    if spec.model_urdf:  # the derived description every plant loaded (locks, inertia floor), for provenance
        (out / "robot_model.urdf").write_bytes(Path(spec.model_urdf).read_bytes())
    md = out / "cross_sim.md"
    if md.is_file():
        text = md.read_text().split("\n", 1)
        md.write_text(text[0] + f"\n\nRobot: {spec.label()} (a `--robot` run, not the project arm).\n"
                      + (text[1] if len(text) > 1 else ""))
    run = json.loads((out / "run.json").read_text())
    run["robot"] = spec.as_dict()
    run["skipped"] = [list(s) for s in skipped_jobs]
    (out / "run.json").write_text(json.dumps(run, indent=2, sort_keys=True) + "\n")
    report.rewrite(out)
