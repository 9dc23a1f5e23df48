"""Your own arm: the scenarios' tasks placed on another robot, its home poses by IK, the reach check.

``python -m paper_repro run --robot PATH --tool-frame NAME`` runs the scenarios that make sense on
another arm (Figs. 8-9 tracking, the Fig. 10 press, grinding) on the URDF at ``PATH``.

Placement (how a task of the project arm becomes a task of another robot).  Every task target of
the project arm (``core/robots/ur5_grinder.urdf``) is a world point ``p`` plus a tool orientation
``R``.  On the robot it becomes

    p' = s0' + s (p - s0),    R' = R,

where ``s0`` and ``s0'`` are the origins of the first joint (the shoulder) of the project arm and of
the robot, and ``s`` is the task scale: by default the ratio of the two arms' reaches
(``reach' / reach``), or the user's ``--task-scale``, or, for the scenarios of one placement group
(``RobotParts(placement=GROUP)``), a robot profile's ``[placement.GROUP] task_scale`` (:meth:`RobotSpec.placed`,
applied per scenario by ``paper_repro.robot_plan.for_scenario``).  The reach of an arm is the length of its
kinematic chain from the first joint to the tool frame (the sum of the joint-to-joint offsets and
the tool frame's offset): an upper bound on the distance between shoulder and tool.  The task's
shape (path length, Fig. 8 amplitude in joint space, forces) is not scaled.

Home poses come from inverse kinematics on Pinocchio: the closed-loop IK (CLIK) of Pinocchio's
examples (``log6`` error, ``Jlog6`` Jacobian, damped least squares, ``pinocchio.integrate``), for
the tool frame, started from deterministic seeds, each iterate clamped into the joint limits
(less a margin: for Fig. 8 the trajectory's amplitude plus its initial offset, so the whole
trajectory stays inside the limits).  A target farther from the shoulder than the reach, or one
IK cannot reach within the limits from any seed, raises :class:`core.errors.TaskOutOfReach`
naming the robot, the tool frame, the target and the reach, before any simulation.

The robot's description is derived once (:func:`core.robot_reduce.derive`): joints locked with
``--lock JOINT=VALUE`` and, by default, every joint off the chain from the base to the tool frame
(grippers, fingers) become fixed joints, and ``--regularise-inertia EPS`` floors degenerate link
inertias; every plant then loads that one URDF (``RobotSpec.plant_urdf``).  The scenarios' per-joint
6-vectors (gains, disturbances, friction) reach an n-joint arm by the joint-role rule of
:mod:`core.position.joint_roles` (or a robot profile's ``roles``, :mod:`paper_repro.robot_options`).
"""
from __future__ import annotations

import dataclasses
import difflib
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from core._urdf import build_model, frame_names
from core.errors import InvalidParameter, TaskOutOfReach
from core.model import SENSOR_FRAME, RobotModel
from core.position.joint_roles import check_roles, role_rule
from core.robot_reduce import TOOL_LINK, derive

__all__ = ["RobotSpec", "load_robot", "solve_ik", "pose_home", "task_home", "IK_EPS", "DOF", "ROBOT_COLUMNS",
           "report_lines", "label_frame", "sweep_note"]

DOF = 6
#: CLIK settings (Pinocchio's inverse-kinematics example: eps 1e-4, DT 0.1, damp 1e-12, 1000 iterations;
#: a tighter eps, since the home pose is the task's start, and more iterations for the clamped steps)
IK_EPS, IK_DT, IK_DAMP, IK_ITERS, IK_RANDOM_SEEDS = 1e-9, 0.5, 1e-6, 2000, 16

#: the columns every output row of a ``--robot`` run gains
ROBOT_COLUMNS = ("robot_urdf", "tool_frame", "robot_dof")


def _chain_reach(model, frame_id: int) -> tuple[float, np.ndarray]:
    """(reach from the first joint to the frame, the first joint's origin in world) of a Pinocchio model."""
    fr = model.frames[frame_id]
    chain = []
    j = fr.parentJoint if hasattr(fr, "parentJoint") else fr.parent
    while j > 0:
        chain.append(j)
        j = model.parents[j]
    if not chain:
        raise InvalidParameter("tool_frame", fr.name, "a frame moved by at least one joint")
    chain.reverse()
    reach = float(np.linalg.norm(fr.placement.translation))
    reach += sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in chain[1:])
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    return reach, np.array(data.oMi[chain[0]].translation)


@dataclass(frozen=True)
class RobotSpec:
    """The robot of a ``--robot`` run (picklable: it travels to the worker processes in ``ctx``)."""

    urdf: str
    tool_frame: str
    dof: int
    reach: float
    shoulder: tuple
    scale: float
    scale_source: str  # "reach ratio" or "--task-scale"
    project_reach: float
    project_shoulder: tuple
    homes: dict = field(default_factory=dict, compare=False)  # scenario -> q (filled by preflight)
    roles: tuple = ()  # the paper joint (0..5) of each joint (core.position.joint_roles)
    roles_source: str = "joint-role rule"
    model_urdf: str = ""  # the derived description every plant loads ("" = urdf itself)
    derivation: dict = field(default_factory=dict, compare=False)  # core.robot_reduce.Derivation.as_dict()
    #: ((group, task scale), ...): a robot profile's [placement.GROUP] (the scenarios' RobotParts.placement)
    placements: tuple = ()
    group: str | None = None  # the placement group this spec is placed for (None: the robot's one placement)
    profile_sha256: str = ""  # the --robot-profile file's content ("" = none); part of the sweep's robot_key

    @property
    def name(self) -> str:
        return Path(self.urdf).stem

    @property
    def plant_urdf(self) -> str:
        """The URDF the model and every plant load (the derived one when joints are locked or inertias floored)."""
        return self.model_urdf or self.urdf

    def placement_text(self) -> str:
        """``task scale S (source)`` and each placement group's scale, for the CLI's opening line."""
        return f"task scale {self.scale:.4g} ({self.scale_source})" + "".join(
            f", {g}: {sc:.4g} (robot profile [placement.{g}])" for g, sc in self.placements)

    def label(self) -> str:
        locks = self.derivation.get("locked", [])
        lk = (", locked " + ", ".join(f"{d['joint']}={d['value']:g}" for d in locks)) if locks else ""
        return f"{self.urdf} (tool frame {self.tool_frame!r}, {self.dof} DOF{lk})"

    def place(self, point) -> np.ndarray:
        """The project arm's world point ``point`` as a point of this robot's task (see the module doc)."""
        p = np.asarray(point, dtype=float)
        return np.asarray(self.shoulder) + self.scale * (p - np.asarray(self.project_shoulder))

    def placed(self, group: str | None) -> RobotSpec:
        """This robot placed for a scenario of placement group ``group`` (``RobotParts.placement``): the
        profile's task scale for that group, else this spec itself (the robot's one placement)."""
        scale = dict(self.placements).get(group)
        if scale is None or group == self.group:
            return self
        return dataclasses.replace(self, scale=float(scale), scale_source=f"robot profile [placement.{group}]",
                                   group=group)

    def model(self):
        sensor = SENSOR_FRAME if SENSOR_FRAME in frame_names(self.plant_urdf) else None
        return RobotModel(self.plant_urdf, tool_frame=self.tool_frame, sensor_frame=sensor)

    def as_dict(self) -> dict:
        return {"urdf": self.urdf, "tool_frame": self.tool_frame, "dof": self.dof, "reach_m": self.reach,
                "shoulder": list(self.shoulder), "task_scale": self.scale, "task_scale_source": self.scale_source,
                "project_reach_m": self.project_reach, "project_shoulder": list(self.project_shoulder),
                "homes": {k: list(map(float, v)) for k, v in self.homes.items()},
                "joint_roles": list(self.roles), "joint_roles_source": self.roles_source,
                "placements": {g: {"task_scale": float(sc), "task_scale_source": f"robot profile [placement.{g}]"}
                               for g, sc in self.placements},
                "description": self.derivation or {"source_urdf": self.urdf, "model_urdf": self.urdf, "locked": [],
                                                   "regularise_inertia": None, "inertia_changes": []}}


def load_robot(path, tool_frame, task_scale: float | None = None, *, lock=None, lock_outside_chain: bool = True,
               regularise_inertia: float | None = None, roles=None, roles_source: str = "robot profile",
               tool_rpy=None, placements=None) -> RobotSpec:
    """Validate ``--robot PATH --tool-frame NAME [--task-scale S] [--lock J=V ...] [--regularise-inertia EPS]``,
    derive the description every plant loads (:func:`core.robot_reduce.derive`) and measure the robot (no
    simulation).  ``roles``: the paper joint of each joint (default: the joint-role rule).  ``placements``:
    ``{group: task scale}`` of a robot profile's ``[placement.GROUP]`` (the scenarios of that placement group are
    placed at that scale, the others at ``task_scale`` or the reach ratio; :meth:`RobotSpec.placed`).

    Raises :class:`InvalidParameter`: a missing file, a frame the URDF does not have (listing its
    frames, with a "did you mean" hint), a bad lock, scale, EPS or roles; the checks of
    :class:`core.model.RobotModel` on the derived description (a degenerate inertia names the link and
    ``--regularise-inertia``)."""
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise InvalidParameter("robot", path, "a path to a URDF file")
    p = Path(path).expanduser()
    if not p.is_file():
        raise InvalidParameter("robot", str(path), "an existing URDF file", "no such file")
    p = p.resolve()
    md = build_model(str(p))
    names = [f.name for f in md.frames]
    if not isinstance(tool_frame, str) or not md.existFrame(tool_frame):
        close = difflib.get_close_matches(str(tool_frame), names, n=1, cutoff=0.5)
        hint = f"Did you mean {close[0]!r}?" if close else f"the last frame of {p.name} is {names[-1]!r}"
        raise InvalidParameter("tool_frame", tool_frame, f"one of the frames of {p.name}: {names}", hint)
    if task_scale is not None:
        s = float(task_scale)
        if not (np.isfinite(s) and s > 0):
            raise InvalidParameter("task_scale", task_scale, "a finite number > 0")
    groups = ()
    if placements:
        for g, sc in dict(placements).items():
            v = float(sc) if isinstance(sc, (int, float)) and not isinstance(sc, bool) else float("nan")
            if not (np.isfinite(v) and v > 0):
                raise InvalidParameter(f"placement.{g}.task_scale", sc, "a finite number > 0")
            groups += ((str(g), v),)
    der = derive(p, tool_frame=tool_frame, lock=lock, lock_outside_chain=lock_outside_chain,
                 regularise_inertia=regularise_inertia, tool_rpy=tool_rpy)
    md = build_model(der.urdf)
    if tool_rpy is not None:  # the model's tool frame: the added one, z along the tool
        tool_frame = TOOL_LINK
    if md.nv < 1:
        raise InvalidParameter("lock", lock, "locks leaving at least one moving joint", f"{p.name} has none left")
    if roles is None:
        roles, roles_source = role_rule(int(md.nv)), "joint-role rule"
    roles = check_roles(roles, int(md.nv))
    reach, shoulder = _chain_reach(md, md.getFrameId(tool_frame))
    proj = RobotModel()
    preach, pshoulder = _chain_reach(proj.model, proj.tool_id)
    scale, src = (reach / preach, "reach ratio") if task_scale is None else (float(task_scale), "--task-scale")
    spec = RobotSpec(str(p), tool_frame, int(md.nv), reach, tuple(map(float, shoulder)), scale, src, preach,
                     tuple(map(float, pshoulder)), roles=roles, roles_source=roles_source,
                     model_urdf=der.urdf if der.changed else "", derivation=der.as_dict(),
                     placements=tuple(sorted(groups)))
    spec.model()  # the checks of RobotModel (inertias, M(q) positive definite) on what every plant loads
    return spec


def solve_ik(spec: RobotSpec, model, p_target, R_target, seeds=(), margin: float = 0.0, what: str = "task"):
    """Joint angles putting the tool frame at (``p_target``, ``R_target``), inside the limits less ``margin``.

    Pinocchio's CLIK (see the module doc) from each seed in turn: the given ``seeds`` (those of the
    right length), zero, the middle of the limits, then ``IK_RANDOM_SEEDS``
    configurations drawn with seed 0.  The first converged solution is returned."""
    p_target = np.asarray(p_target, dtype=float)
    dist = float(np.linalg.norm(p_target - np.asarray(spec.shoulder)))
    if dist > spec.reach:
        raise TaskOutOfReach(spec.urdf, spec.tool_frame, p_target.round(4).tolist(), spec.reach,
                             f"{what}: the target is {dist:.3f} m from the first joint; task scale {spec.scale:.3g} "
                             f"({spec.scale_source})")
    md, data = model.model, model.model.createData()
    fid = model.tool_id
    oMdes = pin.SE3(np.asarray(R_target, dtype=float), p_target)
    # clamp the one-coordinate joints with finite limits (a continuous joint's (cos, sin) is left to integrate)
    lo = np.asarray(md.lowerPositionLimit, dtype=float) + margin
    hi = np.asarray(md.upperPositionLimit, dtype=float) - margin
    bounded = np.zeros(md.nq, dtype=bool)
    for j in range(1, md.njoints):
        i = md.joints[j].idx_q
        bounded[i] = md.joints[j].nq == 1 and bool(np.isfinite(lo[i]) & np.isfinite(hi[i]))
    if np.any(lo[bounded] > hi[bounded]):
        raise InvalidParameter("margin", margin, "less than half of every joint's range")
    # seeds in joint angles (dof): the given ones, zero, the middle of the limits, IK_RANDOM_SEEDS draws (seed 0)
    alo = np.where(np.isfinite(model.lower), model.lower + margin, -np.pi)  # the whole range (Kinova: 0.8..5.5)
    ahi = np.where(np.isfinite(model.upper), model.upper - margin, np.pi)
    rng = np.random.default_rng(0)
    cands = [np.asarray(s, dtype=float) for s in seeds if np.asarray(s).shape == (model.dof,)]
    cands += [np.zeros(model.dof), 0.5 * (alo + ahi)] + [rng.uniform(alo, ahi) for _ in range(IK_RANDOM_SEEDS)]
    cands = [model.to_pinocchio(q) for q in cands]
    best = np.inf
    for q in cands:
        q = np.where(bounded, np.clip(q, lo, hi), q)
        for _ in range(IK_ITERS):
            pin.framesForwardKinematics(md, data, q)
            if model.dof < DOF:  # fewer than 6 joints: the tool position only (docs/ROBOT.md)
                err = p_target - data.oMf[fid].translation
                if np.linalg.norm(err) < IK_EPS:
                    return model.from_pinocchio(q)
                J = pin.computeFrameJacobian(md, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
                v = J.T @ np.linalg.solve(J @ J.T + IK_DAMP * np.eye(3), err)
                q = pin.integrate(md, q, v * IK_DT)
                q = np.where(bounded, np.clip(q, lo, hi), q)
                continue
            iMd = data.oMf[fid].actInv(oMdes)
            err = pin.log6(iMd).vector
            if np.linalg.norm(err) < IK_EPS:
                return model.from_pinocchio(q)
            J = -pin.Jlog6(iMd.inverse()) @ pin.computeFrameJacobian(md, data, q, fid, pin.LOCAL)
            v = -J.T @ np.linalg.solve(J @ J.T + IK_DAMP * np.eye(6), err)
            q = pin.integrate(md, q, v * IK_DT)
            q = np.where(bounded, np.clip(q, lo, hi), q)
        best = min(best, float(np.linalg.norm(err)))
    raise TaskOutOfReach(spec.urdf, spec.tool_frame, p_target.round(4).tolist(), spec.reach,
                         f"{what}: IK found no pose within the joint limits (margin {margin:g}) from "
                         f"{len(cands)} seeds; smallest pose error {best:.3g}; task scale {spec.scale:.3g} "
                         f"({spec.scale_source})")


def pose_home(spec: RobotSpec, model, q_project, margin: float = 0.0, what: str = "home"):
    """The robot's joint angles for the project arm's tool pose at ``q_project`` (placed as in the module doc)."""
    p, R = RobotModel().fk(np.asarray(q_project, dtype=float))
    return solve_ik(spec, model, spec.place(p), R, seeds=(q_project,), margin=margin, what=what)


def task_home(spec: RobotSpec, model, task, what: str = "task start"):
    """IK of a GrindingTask's start pose: tool ``standoff`` above the path start, tool z along the normal
    (what ``GrindingTask.initial_configuration`` does on the project arm)."""
    p0 = task.path.points[0] - task.standoff * task.normal
    return solve_ik(spec, model, p0, task.orientation, seeds=((0.0, -1.57, 1.57, -1.57, -1.57, 0.0),), what=what)


def report_lines(run: dict) -> list[str]:
    """REPORT.md's section for a ``--robot`` run (empty for the project arm)."""
    rb = run.get("robot")
    if not rb:
        return []
    L = ["## Robot: not the project arm (`--robot`)", "",
         f"This run is on **{rb['urdf']}**, tool frame `{rb['tool_frame']}`, {rb['dof']} DOF, not on the project "
         "arm (`core/robots/ur5_grinder.urdf`). Every row of `claims.csv` and `cross_sim.csv` names it "
         "(columns `robot_urdf`, `tool_frame`, `robot_dof`), and so does every trace (parquet metadata "
         "`hfpc.robot`, `hfpc.tool_frame`, `hfpc.dof`).", "",
         "**How to read the verdicts.** The paper's values are for its own arm. On another robot they are a "
         "yardstick, not an expectation: every verdict is labelled `other-robot:reproduced` or "
         "`other-robot:deviates` (the measured value is, or is not, within the claim's tolerance of the paper's "
         "value), and `expected` is `other-robot`, so the headline counts of reproduced / deviating claims below "
         "are zero by design. A deviation on another arm says nothing about the paper; compare the measured values "
         "with a project-arm run (`python -m paper_repro run`) instead. The controller gains, disturbances, "
         "friction and contact stiffness are the project arm's (not re-tuned for this robot).", "",
         f"**Task placement.** Every task point p of the project arm becomes s0' + s (p - s0): s0 = "
         f"{[round(x, 4) for x in rb['project_shoulder']]} m and s0' = {[round(x, 4) for x in rb['shoulder']]} m "
         f"are the first-joint origins of the project arm and of this robot, s = {rb['task_scale']:.4g} "
         f"({rb['task_scale_source']}; reaches {rb['project_reach_m']:.4f} m and {rb['reach_m']:.4f} m, the chain "
         "length from the first joint to the tool frame)"
         + "".join(f"; the scenarios of placement group `{g}` at s = {v['task_scale']:.4g} ({v['task_scale_source']})"
                   for g, v in sorted(rb.get("placements", {}).items()))
         + ". Tool orientations are kept. Home poses by Pinocchio "
         "CLIK inside the joint limits (`paper_repro/robot_task.py`):", "",
         "| scenario | home q [rad] |", "|---|---|"]
    for k, q in sorted(rb.get("homes", {}).items()):
        L.append(f"| {k} | {[round(x, 4) for x in q]} |")
    L += ["", *description_lines(rb)]
    L += ["", "**Skipped on this robot** (not run, and why):", ""]
    L += [f"- `{job}`: {why}" for job, why in run.get("skipped", [])] or ["- nothing"]
    return L + [""]


def description_lines(rb: dict) -> list[str]:
    """The robot section's lines on the description every plant loaded: locks, inertia floor, joint roles."""
    d = rb.get("description") or {}
    locks, inert = d.get("locked", []), d.get("inertia_changes", [])
    derived = d.get("model_urdf") != d.get("source_urdf")
    L = ["**Description every plant loads** (`core/robot_reduce.py`): "
         + (f"`{d['model_urdf']}` (copied as `robot_model.urdf`), derived from the URDF above" if derived
            else "the URDF above, unchanged") + "."]
    if locks:
        L += ["", "Locked joints (fixed joints, the value folded into the joint origin; M and g agree with "
              f"`pinocchio.buildReducedModel` to {d.get('reduced_model_check_rel_err', float('nan')):.2g} relative):",
              "", "| joint | value | why |", "|---|---|---|"]
        L += [f"| {x['joint']} | {x['value']:g} | {x['why']} |" for x in locks]
    if d.get("tool_rpy") is not None:
        L += ["", f"Tool frame `{rb['tool_frame']}`: fixed to `{d['tool_parent']}`, rotated by roll-pitch-yaw "
              f"{[round(x, 6) for x in d['tool_rpy']]} rad (`--tool-rpy`: z along the tool)."]
    if d.get("regularise_inertia") is not None:
        L += ["", f"Inertia floor `--regularise-inertia {d['regularise_inertia']:g}`: "
              + (f"{len(inert)} link(s) changed:" if inert else "no link below the floor.")]
        L += [f"- `{x['link']}`: principal moments {[float(f'{v:.4g}') for v in x['moments_before']]} -> "
              f"{[float(f'{v:.4g}') for v in x['moments_after']]} kg m^2" for x in inert]
    if rb.get("dof", 6) != 6:
        L += ["", f"**Per-joint values on {rb['dof']} joints** ({rb.get('joint_roles_source', 'joint-role rule')}, "
              "`core/position/joint_roles.py`): joints 1, 2, ... take the gains, disturbance and friction of the "
              f"paper's joints {[r + 1 for r in rb.get('joint_roles', [])]}."
              + (" The hybrid controller adds its null-space posture task (`core.hybrid.NULLSPACE_GAIN`)."
                 if rb["dof"] > 6 else "")]
    return L


# ------------------------------------------------------------------ the sweep (python -m paper_repro sweep --robot)
_PLAIN = ("", "calibration", "not-simulable", "not-run", "nan")


def label_frame(df, spec):
    """A sweep table for writing: unchanged for the project arm (``spec`` None); on another robot every
    verdict column is labelled ``other-robot:<verdict>`` and the robot columns are added."""
    if spec is None:
        return df
    df = df.copy()
    for c in [c for c in df.columns if c == "verdict" or c.endswith("_verdict")]:
        df[c] = [v if str(v) in _PLAIN else f"other-robot:{v}" for v in df[c]]
    return df.assign(robot_urdf=spec.urdf, tool_frame=spec.tool_frame, robot_dof=spec.dof)


def sweep_note(meta: dict) -> str:
    """SWEEP.md's opening for a ``--robot`` sweep (the robot, how to read its verdicts, what it skipped)."""
    rb = meta["robot"]
    lines = [f"**Robot: {rb['urdf']}** (tool frame `{rb['tool_frame']}`, {rb['dof']} DOF; task scale "
             f"{rb['task_scale']:.4g}, {rb['task_scale_source']}), not the project arm. Verdicts are labelled "
             "`other-robot:` (the paper's values are for its own arm: a yardstick here, not an expectation; see "
             "docs/ROBOT.md). Skipped on this robot:"]
    lines += [f"- `{j}`: {why}" for j, why in meta.get("skipped_on_robot", [])] or ["- nothing"]
    return "\n".join(lines) + "\n\n"
