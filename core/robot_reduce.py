"""One derived robot description for every plant: locked joints and regularised inertias (issue 24).

:func:`derive` turns a URDF plus options into **one URDF file** that the shared Pinocchio model
and all four plants load (so they still load one description):

* **Locked joints** (``lock={JOINT: VALUE}``, ``--lock JOINT=VALUE``): the joint becomes a
  ``fixed`` joint whose ``<origin>`` is the joint's origin composed with its motion at
  ``VALUE`` (a rotation of ``VALUE`` rad about the axis for a revolute or continuous joint, a
  translation of ``VALUE`` m along it for a prismatic joint); ``<axis>``, ``<limit>``,
  ``<dynamics>``, ``<mimic>`` and its ``<transmission>`` go.  ``lock_outside_chain=True`` also
  locks every moving joint that is not on the chain from the root to the tool frame (the
  default of ``--robot`` runs: grippers and fingers), at 0 clipped into its limits unless
  ``lock`` gives a value.  The result is checked against Pinocchio's own reduced model
  (:func:`pinocchio.buildReducedModel` of the unreduced description at the same values):
  M(q) and g(q) at q = 0 and at ``N_CHECKS`` seeded random configurations must agree to
  ``REDUCE_RTOL`` relative (measured: ~1e-16; the only difference is the rounding of the
  folded origin's roll-pitch-yaw).
* **Regularised inertias** (``regularise_inertia=EPS``, ``--regularise-inertia EPS``): every
  principal moment of a link's inertia below ``EPS`` times that link's largest is raised to
  that floor (same principal axes), on the description every plant loads.  Without it a
  degenerate link (e.g. a rod with one zero moment) stays a refusal of ``core._urdf.check_inertials``
  naming the link and this option.

Nothing changed -> the source file itself is used (a 6-joint arm without options is
bit-for-bit the run it was).  Otherwise the derived file is written once, content-addressed
(``<stem>-<digest>.urdf``) under ``robot_cache_dir()``; ``package://`` and relative mesh URIs
are made absolute so the engines find the same meshes.  :class:`Derivation` is the run's
provenance (the locked values, why each was locked, the inertia changes, the check).
"""
from __future__ import annotations

import difflib
import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.errors import HfpcError, InvalidParameter

__all__ = ["Derivation", "derive", "off_chain_joints", "robot_cache_dir", "ReductionMismatch", "REDUCE_RTOL"]

REDUCE_RTOL = 1e-10
N_CHECKS = 4
_MOVING = ("revolute", "continuous", "prismatic")
_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


class ReductionMismatch(HfpcError, RuntimeError):
    """The derived URDF disagrees with Pinocchio's reduced model (a bug of this module, never user input)."""


@dataclass(frozen=True)
class Derivation:
    """What :func:`derive` did: ``urdf`` is the file every plant loads (``source`` if nothing changed)."""

    source: str
    urdf: str
    locks: tuple = ()  # ((joint, value, why), ...) in the URDF's joint order
    inertia: tuple = ()  # ((link, moments before, moments after), ...)
    regularise_eps: float | None = None
    check_rel_err: float | None = None  # max relative M/g difference to pinocchio.buildReducedModel
    tool_rpy: tuple | None = None  # the added tool frame TOOL_LINK's rotation from ``tool_parent``
    tool_parent: str | None = None

    @property
    def changed(self) -> bool:
        return self.urdf != self.source

    def as_dict(self) -> dict:
        return {"source_urdf": self.source, "model_urdf": self.urdf,
                "locked": [{"joint": j, "value": v, "why": w} for j, v, w in self.locks],
                "regularise_inertia": self.regularise_eps,
                "inertia_changes": [{"link": k, "moments_before": list(a), "moments_after": list(b)}
                                    for k, a, b in self.inertia],
                "reduced_model_check_rel_err": self.check_rel_err,
                "tool_rpy": None if self.tool_rpy is None else list(self.tool_rpy), "tool_parent": self.tool_parent}


def robot_cache_dir() -> Path:
    """Where derived URDFs are written: ``$HFPC_ROBOT_CACHE``, else ``$XDG_CACHE_HOME/hfpc-suite/robots``
    (``~/.cache`` when unset)."""
    env = os.environ.get("HFPC_ROBOT_CACHE")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "hfpc-suite" / "robots"


def off_chain_joints(model, tool_frame: str) -> list[str]:
    """The moving joints of the Pinocchio ``model`` that are not on the chain from the root to ``tool_frame``."""
    fr = model.frames[model.getFrameId(tool_frame)]
    j, chain = fr.parentJoint, set()
    while j > 0:
        chain.add(j)
        j = model.parents[j]
    return [model.names[i] for i in range(1, model.njoints) if i not in chain]


def _floats(text: str | None, n: int, what: str) -> np.ndarray:
    v = np.array([float(x) for x in (text or " ".join(["0"] * n)).split()])
    if v.shape != (n,):
        raise InvalidParameter("urdf_path", text, f"{n} numbers in {what}")
    return v


def _axis_angle(axis: np.ndarray, a: float) -> np.ndarray:
    import pinocchio as pin

    return np.array(pin.AngleAxis(a, axis / np.linalg.norm(axis)).matrix())


def _fold(joint, value: float) -> None:
    """Make ``joint`` fixed at ``value``: origin <- origin * motion(value)."""
    import pinocchio as pin

    org = joint.find("origin")
    if org is None:
        org = ET.SubElement(joint, "origin")
    xyz = _floats(org.get("xyz"), 3, "origin xyz")
    R0 = np.array(pin.rpy.rpyToMatrix(*_floats(org.get("rpy"), 3, "origin rpy")))
    ax_el = joint.find("axis")
    axis = _floats(ax_el.get("xyz") if ax_el is not None else "1 0 0", 3, "axis xyz")
    if joint.get("type") == "prismatic":
        xyz, R = xyz + R0 @ (axis / np.linalg.norm(axis) * value), R0
    else:
        R = R0 @ _axis_angle(axis, value)
    org.set("xyz", " ".join(repr(float(x)) for x in xyz))
    org.set("rpy", " ".join(repr(float(x)) for x in pin.rpy.matrixToRpy(R)))
    joint.set("type", "fixed")
    for tag in ("axis", "limit", "dynamics", "mimic", "safety_controller", "calibration"):
        for el in joint.findall(tag):
            joint.remove(el)


def _check_locks(root, lock: dict, path: str) -> dict:
    joints = {j.get("name"): j for j in root.iter("joint")}
    moving = [n for n, j in joints.items() if j.get("type") in _MOVING]
    out = {}
    for name, value in lock.items():
        if name not in joints or joints[name].get("type") not in _MOVING:
            close = difflib.get_close_matches(str(name), moving, n=1, cutoff=0.5)
            raise InvalidParameter("lock", name, f"a moving joint of {Path(path).name}: {moving}",
                                   f"Did you mean {close[0]!r}?" if close else "")
        try:
            v = float(value)
        except (TypeError, ValueError):
            v = float("nan")
        if not np.isfinite(v):
            raise InvalidParameter("lock", f"{name}={value}", "a finite joint value (rad or m)")
        j, lim = joints[name], joints[name].find("limit")
        if j.get("type") != "continuous" and lim is not None:
            lo, hi = float(lim.get("lower", "-inf")), float(lim.get("upper", "inf"))
            if lo < hi and not (lo <= v <= hi):
                raise InvalidParameter("lock", f"{name}={value}", f"a value inside the joint's limits [{lo}, {hi}]")
        out[name] = v
    return out


def _default_value(joint) -> float:
    lim = joint.find("limit")
    if joint.get("type") == "continuous" or lim is None:
        return 0.0
    lo, hi = float(lim.get("lower", "-inf")), float(lim.get("upper", "inf"))
    return float(np.clip(0.0, lo, hi)) if lo < hi else 0.0


def _regularise(root, eps: float) -> list:
    changes = []
    for link in root.iter("link"):
        inert = link.find("inertial")
        el = None if inert is None else inert.find("inertia")
        m = None if inert is None else inert.find("mass")
        if el is None or m is None or float(m.get("value", "0")) <= 0.0:
            continue
        v = {k: float(el.get(k, "0")) for k in _KEYS}
        Ib = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]])
        lam, V = np.linalg.eigh(Ib)
        floor = eps * lam[-1]
        if not (lam[-1] > 0.0 and np.any(lam < floor)):
            continue
        new = np.maximum(lam, floor)
        In = V @ np.diag(new) @ V.T
        In = 0.5 * (In + In.T)
        for k, (a, b) in zip(_KEYS, ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
            el.set(k, repr(float(In[a, b])))
        changes.append((link.get("name", "?"), tuple(map(float, lam)), tuple(map(float, np.linalg.eigvalsh(In)))))
    return changes


def _absolute_meshes(root, path: str) -> None:
    from core._urdf import package_dirs

    pk = package_dirs(path)
    base = Path(path).resolve().parent
    for el in root.iter():
        fn = el.get("filename")
        if not fn:
            continue
        if fn.startswith("package://"):
            pkg, _, rest = fn[len("package://"):].partition("/")
            if pkg in pk:
                el.set("filename", str(Path(pk[pkg]) / rest))
        elif "://" not in fn and not os.path.isabs(fn):
            el.set("filename", str(base / fn))


def _check_against_pinocchio(text_full: str, text_reduced: str, locks: dict) -> float:
    """max relative difference of M and g between the reduced URDF and buildReducedModel (see module doc)."""
    import pinocchio as pin

    full = pin.buildModelFromXML(text_full)
    red = pin.buildModelFromXML(text_reduced)
    qref = pin.neutral(full)
    ids = []
    for name, v in locks.items():
        jid = full.getJointId(name)
        j = full.joints[jid]
        ids.append(jid)
        if j.nq == 1:
            qref[j.idx_q] = v
        else:  # continuous: (cos, sin)
            qref[j.idx_q], qref[j.idx_q + 1] = np.cos(v), np.sin(v)
    ref = pin.buildReducedModel(full, sorted(ids), qref)
    if ref.nq != red.nq or [ref.names[i] for i in range(ref.njoints)] != [red.names[i] for i in range(red.njoints)]:
        raise ReductionMismatch(f"reduced URDF joints {list(red.names)} != buildReducedModel's {list(ref.names)}")
    d_ref, d_red = ref.createData(), red.createData()
    rng = np.random.default_rng(0)
    lo = np.where(np.isfinite(ref.lowerPositionLimit), ref.lowerPositionLimit, -np.pi)
    hi = np.where(np.isfinite(ref.upperPositionLimit), ref.upperPositionLimit, np.pi)
    worst = 0.0
    for k in range(N_CHECKS + 1):
        draw = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi))
        q = pin.neutral(ref) if k == 0 else pin.normalize(ref, draw)
        for fn in (pin.crba, None):
            if fn is None:
                a = pin.computeGeneralizedGravity(ref, d_ref, q)
                b = pin.computeGeneralizedGravity(red, d_red, q)
            else:
                a, b = np.triu(fn(ref, d_ref, q)), np.triu(fn(red, d_red, q))
            worst = max(worst, float(np.linalg.norm(a - b) / max(np.linalg.norm(a), 1e-12)))
    if worst > REDUCE_RTOL:
        raise ReductionMismatch(f"reduced URDF and pinocchio.buildReducedModel differ by {worst:.3g} relative "
                                f"(> {REDUCE_RTOL:g}) in M or g")
    return worst


def _write(text: str, stem: str) -> str:
    d = robot_cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"{stem}-{hashlib.sha256(text.encode()).hexdigest()[:12]}.urdf"
    if path.is_file() and path.read_text() == text:
        return str(path)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return str(path)


TOOL_LINK = "hfpc_tool"


def _add_tool(root, tool_frame: str, rpy, path: str) -> None:
    """A massless link ``TOOL_LINK`` fixed to the link of ``tool_frame`` (a link, or a joint's child link),
    rotated by ``rpy`` (roll, pitch, yaw, rad): a tool frame whose z is along the tool."""
    links = {el.get("name") for el in root.iter("link")}
    joints = {j.get("name"): j for j in root.iter("joint")}
    if tool_frame in links:
        parent = tool_frame
    elif tool_frame in joints and joints[tool_frame].find("child") is not None:
        parent = joints[tool_frame].find("child").get("link")
    else:
        raise InvalidParameter("tool_frame", tool_frame, f"a link or joint of {Path(path).name} (with --tool-rpy)")
    if TOOL_LINK in links:
        raise InvalidParameter("tool_rpy", rpy, f"a URDF without a link named {TOOL_LINK!r}")
    j = ET.SubElement(root, "joint", {"name": TOOL_LINK + "_joint", "type": "fixed"})
    ET.SubElement(j, "parent", {"link": parent})
    ET.SubElement(j, "child", {"link": TOOL_LINK})
    ET.SubElement(j, "origin", {"xyz": "0 0 0", "rpy": " ".join(repr(float(x)) for x in rpy)})
    ET.SubElement(root, "link", {"name": TOOL_LINK})


def derive(path, *, tool_frame: str | None = None, lock: dict | None = None, lock_outside_chain: bool = False,
           regularise_inertia: float | None = None, tool_rpy=None) -> Derivation:
    """The one description every plant loads for ``path`` with these options (see the module doc).

    ``lock``: ``{joint: value}``; ``lock_outside_chain`` needs ``tool_frame``; ``regularise_inertia``:
    EPS with 0 < EPS < 1; ``tool_rpy``: (roll, pitch, yaw) of a new tool frame ``TOOL_LINK`` fixed to
    ``tool_frame`` (for a tool frame whose z is not along the tool; the model then uses ``TOOL_LINK``).
    Bad input is an :class:`InvalidParameter` naming the option."""
    from core._urdf import _root, build_model

    src = str(Path(path).expanduser().resolve())
    lock = dict(lock or {})
    eps = None
    if regularise_inertia is not None:
        try:
            eps = float(regularise_inertia)
        except (TypeError, ValueError):
            eps = float("nan")
        if not (0.0 < eps < 1.0):
            raise InvalidParameter("regularise_inertia", regularise_inertia, "0 < EPS < 1 (a fraction of the link's "
                                   "largest principal moment)")
    root = _root(src)
    lock = _check_locks(root, lock, src)
    why = {k: "--lock" for k in lock}
    if lock_outside_chain:
        if tool_frame is None:
            raise InvalidParameter("tool_frame", None, "a frame name (lock_outside_chain locks the joints off "
                                   "its chain)")
        md = build_model(src)
        if not md.existFrame(tool_frame):
            raise InvalidParameter("tool_frame", tool_frame, f"one of the frames of {Path(src).name}")
        joints = {j.get("name"): j for j in root.iter("joint")}
        for name in off_chain_joints(md, tool_frame):
            if name not in lock:
                lock[name] = _default_value(joints[name])
                why[name] = f"outside the chain to {tool_frame!r} (0 clipped into its limits)"
    changes = _regularise(root, eps) if eps is not None else []
    if tool_rpy is not None:
        try:
            rpy = tuple(float(x) for x in tool_rpy)
        except (TypeError, ValueError):
            rpy = ()
        if len(rpy) != 3 or not np.all(np.isfinite(rpy)):
            raise InvalidParameter("tool_rpy", tool_rpy, "three finite angles ROLL PITCH YAW (rad)")
        if tool_frame is None:
            raise InvalidParameter("tool_frame", None, "a frame name (tool_rpy rotates it)")
        _add_tool(root, tool_frame, rpy, src)
    if not lock and not changes and tool_rpy is None:
        return Derivation(src, src, regularise_eps=eps)
    _absolute_meshes(root, src)
    text_full = ET.tostring(root, encoding="unicode")
    order = [j.get("name") for j in root.iter("joint")]
    for j in root.iter("joint"):
        if j.get("name") in lock:
            _fold(j, lock[j.get("name")])
    for tr in list(root.findall("transmission")):
        if {e.get("name") for e in tr.iter("joint")} & set(lock):
            root.remove(tr)
    text = ET.tostring(root, encoding="unicode")
    err = _check_against_pinocchio(text_full, text, lock) if lock else 0.0
    locks = tuple((n, lock[n], why[n]) for n in order if n in lock)
    out = _write(text, Path(src).stem)
    return Derivation(src, out, locks, tuple(changes), eps, err, None if tool_rpy is None else rpy,
                      None if tool_rpy is None else tool_frame)
