"""The ``--robot`` options beyond the path and tool frame (issue 24): locks, inertia floor, robot profile.

* ``--lock JOINT=VALUE`` (repeatable): that joint is fixed at VALUE (rad or m) on every plant.
* ``--lock-outside-chain`` / ``--no-lock-outside-chain`` (default on): every joint off the chain from
  the base to the tool frame (grippers, fingers) is fixed, at 0 clipped into its limits unless
  ``--lock`` gives its value.
* ``--regularise-inertia EPS``: every principal moment of a link below EPS times its largest is raised
  to that floor (default: a degenerate link is refused, naming the link and this option).
* ``--tool-rpy ROLL PITCH YAW``: a tool frame ``hfpc_tool`` fixed to ``--tool-frame``, rotated by these
  angles, for a tool frame whose z axis is not along the tool (the tasks put the tool frame's z into the work).
* ``--robot-profile FILE``: a TOML file that may give ``roles`` (the paper joint 0..5 of each of the
  robot's joints, base to wrist; overrides the joint-role rule of :mod:`core.position.joint_roles`),
  a ``[lock]`` table (``JOINT = VALUE``, merged under the command line's ``--lock``),
  ``lock_outside_chain`` (bool), ``regularise_inertia`` (EPS), ``tool_rpy``, ``task_scale`` and a
  ``[placement.GROUP]`` table per placement group (``task_scale = S``: the scenarios declaring
  ``RobotParts(placement=GROUP)`` -- ``tracking``: Figs. 8-9; ``contact``: the press and grinding -- are
  placed at S, so one run covers a robot whose joint limits admit each group at its own scale); the
  command line wins (``--task-scale`` sets every scenario's scale, the groups' included).

Committed profiles of public robots: ``paper_repro/data/robots/*.toml`` (docs/ROBOT.md).

How the derived description is built: :mod:`core.robot_reduce`.  :func:`per_joint` is what the scenarios
call on every per-joint 6-vector and parameter set of the paper (identity on a 6-joint arm).
"""
from __future__ import annotations

import argparse
import dataclasses
import hashlib
from pathlib import Path

from core.errors import InvalidParameter

__all__ = ["add_arguments", "given", "parse_locks", "load_profile", "load_from_args", "per_joint", "dof"]

_PROFILE_KEYS = ("roles", "lock", "lock_outside_chain", "regularise_inertia", "task_scale", "tool_rpy", "placement")
_PLACEMENT_KEYS = ("task_scale",)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of this module on ``run`` and ``sweep`` (next to ``--robot``/``--tool-frame``)."""
    p.add_argument("--lock", action="append", metavar="JOINT=VALUE", default=None,
                   help="fix JOINT of --robot at VALUE (rad or m) on every plant; repeatable (docs/ROBOT.md)")
    p.add_argument("--lock-outside-chain", action=argparse.BooleanOptionalAction, default=None,
                   help="fix every joint off the chain from the base to --tool-frame (grippers, fingers) at 0 "
                        "clipped into its limits (default: on)")
    p.add_argument("--regularise-inertia", type=float, metavar="EPS", default=None,
                   help="raise every principal moment of a link below EPS times its largest to that floor "
                        "(0 < EPS < 1; default: refuse a degenerate link)")
    p.add_argument("--tool-rpy", nargs=3, type=float, metavar=("ROLL", "PITCH", "YAW"), default=None,
                   help="a tool frame 'hfpc_tool' fixed to --tool-frame, rotated by these angles (rad), for a "
                        "tool frame whose z axis is not along the tool (e.g. the Z1's gripperMover: x)")
    p.add_argument("--robot-profile", metavar="FILE", default=None,
                   help="TOML robot profile: roles = [...] (paper joint of each joint), [lock], "
                        "lock_outside_chain, regularise_inertia, tool_rpy, task_scale, [placement.GROUP] "
                        "task_scale per scenario group (docs/ROBOT.md)")


def given(a) -> bool:
    """Whether any option of this module is on the command line (they need --robot)."""
    return any(getattr(a, k, None) is not None for k in ("lock", "lock_outside_chain", "regularise_inertia",
                                                         "robot_profile", "tool_rpy"))


def parse_locks(items) -> dict:
    """``["J=V", ...]`` -> ``{J: V}``; a malformed item or a joint given twice is an InvalidParameter."""
    out: dict = {}
    for it in items or ():
        name, sep, val = str(it).partition("=")
        try:
            v = float(val)
        except ValueError:
            v = None
        if not sep or not name.strip() or v is None:
            raise InvalidParameter("lock", it, "JOINT=VALUE with a number VALUE (rad or m), e.g. "
                                   "panda_finger_joint1=0.02")
        if name.strip() in out:
            raise InvalidParameter("lock", it, "each joint locked once")
        out[name.strip()] = v
    return out


def load_profile(path) -> dict:
    """The robot profile at ``path`` (module doc) as a dict of its known keys; an unknown key or a bad file
    is an InvalidParameter naming it."""
    import tomllib

    p = Path(path).expanduser()
    if not p.is_file():
        raise InvalidParameter("robot_profile", str(path), "an existing TOML file", "no such file")
    try:
        data = tomllib.loads(p.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InvalidParameter("robot_profile", str(path), "a TOML file", str(exc)) from None
    bad = sorted(set(data) - set(_PROFILE_KEYS))
    if bad:
        raise InvalidParameter("robot_profile", str(path), f"keys among {list(_PROFILE_KEYS)}", f"unknown: {bad}")
    if "lock" in data and not isinstance(data["lock"], dict):
        raise InvalidParameter("robot_profile", str(path), "a [lock] table of JOINT = VALUE")
    if "lock_outside_chain" in data and not isinstance(data["lock_outside_chain"], bool):
        raise InvalidParameter("robot_profile", str(path), "lock_outside_chain = true or false")
    if "placement" in data:
        # why: the scenario registry (placement groups) loads the scenarios; the CLI parsers import this module
        from paper_repro.robot_plan import placement_groups

        groups, pl = placement_groups(), data["placement"]
        if not isinstance(pl, dict) or not all(isinstance(v, dict) for v in pl.values()):
            raise InvalidParameter("robot_profile", str(path), "[placement.GROUP] tables (task_scale = S)")
        bad = sorted(set(pl) - set(groups))
        if bad:
            raise InvalidParameter("robot_profile", str(path), f"placement groups among {list(groups)} (the "
                                   "scenarios' RobotParts.placement)", f"unknown: {bad}")
        for g, v in pl.items():
            extra = sorted(set(v) - set(_PLACEMENT_KEYS))
            if extra or "task_scale" not in v:
                raise InvalidParameter("robot_profile", str(path), f"[placement.{g}] with task_scale = S (keys "
                                       f"{list(_PLACEMENT_KEYS)})", f"got {sorted(v)}")
    return data


def load_from_args(a):
    """The RobotSpec of the command line ``a`` (``--robot``, ``--tool-frame``, ``--task-scale`` and this
    module's options), the command line winning over the profile."""
    # why: robot_task loads pinocchio; this module is imported by the CLI parsers (`--help` stays fast)
    from paper_repro.robot_task import load_robot

    prof = load_profile(a.robot_profile) if getattr(a, "robot_profile", None) else {}
    lock = {**dict(prof.get("lock", {})), **parse_locks(getattr(a, "lock", None))}
    loc = getattr(a, "lock_outside_chain", None)
    loc = prof.get("lock_outside_chain", True) if loc is None else loc
    eps = getattr(a, "regularise_inertia", None)
    eps = prof.get("regularise_inertia") if eps is None else eps
    scale = a.task_scale if a.task_scale is not None else prof.get("task_scale")
    groups = None if a.task_scale is not None else {g: v["task_scale"] for g, v in prof.get("placement", {}).items()}
    rpy = getattr(a, "tool_rpy", None)
    rpy = prof.get("tool_rpy") if rpy is None else rpy
    spec = load_robot(a.robot, a.tool_frame, scale, lock=lock, lock_outside_chain=loc, regularise_inertia=eps,
                      roles=prof.get("roles"), roles_source=f"robot profile {a.robot_profile}", tool_rpy=rpy,
                      placements=groups)
    if not getattr(a, "robot_profile", None):
        return spec
    digest = hashlib.sha256(Path(a.robot_profile).expanduser().read_bytes()).hexdigest()
    return dataclasses.replace(spec, profile_sha256=digest)  # the profile's content is part of the sweep's key


def _spec(robot):
    """The RobotSpec of ``robot``: a RobotSpec, a RunContext or a dict with a ``robot`` entry, or None."""
    if robot is None or hasattr(robot, "roles"):
        return robot
    return robot.get("robot") if isinstance(robot, dict) else getattr(robot, "robot", None)


def dof(robot) -> int:
    """Joints of the run's robot (6: the project arm); ``robot`` as for :func:`per_joint`."""
    spec = _spec(robot)
    return 6 if spec is None else int(spec.dof)


def per_joint(robot, obj):
    """A paper per-joint 6-vector or parameter set on the run's robot (``robot``: a RobotSpec, a RunContext,
    or None for the project arm): ``obj`` itself on a 6-joint arm, else extended by the robot's joint roles
    (:func:`core.position.joint_roles.extend`)."""
    spec = _spec(robot)
    if spec is None or spec.dof == 6:
        return obj
    # why: core.position loads the numba kernels; this module is imported by the CLI parsers
    from core.position.joint_roles import extend

    return extend(obj, spec.roles)
