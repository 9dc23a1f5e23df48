"""The sweep cache: its key (the content of every input) and the schema its entries are read against.

Key (:func:`code_version`): sha256 over every file a job can read in the project (every module
and data file of ``core/``, ``backends/`` and ``paper_repro/``, tests excluded: the ``.py``
modules, the URDFs and their meshes, ``space.toml``, ``claims.csv``, ``calibration_set.toml``, the
calibration data) plus the Python version and the installed versions of the engines and numerics
(:data:`DISTS`).  An edit to any of them (a URDF mass, a claims.csv window, a numba upgrade) is a
new key, so a cached number is never reused for other inputs.  Workers of a cluster report the same
hash of *their* files before they get work (``paper_repro.executor.DaskExecutor``).  A ``--robot`` sweep's
cache folder adds :func:`robot_key`: the user's robot files (URDF, every mesh it names, the derived description)
and the robot options (locks, tool frame and rpy, task scale, regularise-inertia, joint roles, the robot profile
file's content).

Entries (:func:`read_entry`): a JSON object with ``rows`` (a list of ``{claim_id, backend, variant,
measured}``, measured a number (not NaN: that is null) or null), ``error`` null, ``seconds`` >= 0, ``pid``, ``job``
and ``reading`` equal to the task's, and at least one row unless the run ``diverged`` (a reason).
Anything else (``{"rows": [], "error": null}``, a truncated file) is named on stderr, deleted and
recomputed.
"""
from __future__ import annotations

import csv
import hashlib
import importlib.metadata
import io
import json
import math
import platform
import sys
from pathlib import Path

from backends._meshes import mesh_paths
from paper_repro.executor import ROOT

__all__ = ["code_version", "input_files", "read_entry", "DISTS", "SUFFIXES", "entry_problem", "robot_key"]

#: the distributions whose installed versions are part of the key (engines and numerics)
DISTS = ("numpy", "scipy", "numba", "llvmlite", "pin", "mujoco", "pybullet", "dartpy", "torch", "pandas")
#: the files of the project a job can read (modules, robot descriptions and meshes, declared data)
SUFFIXES = {".py", ".urdf", ".xacro", ".srdf", ".xml", ".stl", ".obj", ".dae", ".ply", ".mtl", ".toml", ".csv",
            ".json", ".yaml", ".yml"}
PACKAGES = ("core", "backends", "paper_repro")


def input_files(root: Path) -> list[Path]:
    root = Path(root)
    out = []
    for pkg in PACKAGES:
        for p in sorted((root / pkg).rglob("*")):
            rel = p.relative_to(root).parts
            if p.is_file() and p.suffix.lower() in SUFFIXES and "tests" not in rel and "__pycache__" not in rel:
                out.append(p)
    return out


def _versions() -> list[str]:
    out = [f"python={sys.version.split()[0]}", f"machine={platform.machine()}"]
    for d in DISTS:
        try:
            out.append(f"{d}={importlib.metadata.version(d)}")
        except importlib.metadata.PackageNotFoundError:
            out.append(f"{d}=-")
    return out


#: columns of a data file that no job reads: (file name, column).  ``expect`` of claims.csv is the record of the
#: last committed run (scripts/record_expect.py, for ``run --check`` only); recording it is not a new input.
NOT_INPUTS = (("claims.csv", "expect"),)


def _content(p: Path) -> bytes:
    """The bytes of ``p`` a job can read: the file, less the :data:`NOT_INPUTS` columns of a CSV."""
    drop = [c for name, c in NOT_INPUTS if p.name == name]
    if not drop:
        return p.read_bytes()
    rows = list(csv.reader(io.StringIO(p.read_text())))
    keep = [i for i, c in enumerate(rows[0]) if c not in drop] if rows else []
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows([[r[i] for i in keep if i < len(r)] for r in rows])
    return out.getvalue().encode()


def code_version(root: Path | None = None) -> str:
    """12 hex digits of sha256 over :func:`input_files` (path and bytes) and the installed versions."""
    root = ROOT if root is None else root
    h = hashlib.sha256()
    for p in input_files(root):
        h.update(str(p.relative_to(root)).encode() + b"\0" + _content(p) + b"\0")
    h.update("\n".join(_versions()).encode())
    return h.hexdigest()[:12]


def robot_key(spec) -> str:
    """``<stem>-<10 hex>``: sha256 over the content of a ``--robot`` run's files (the user's URDF and every mesh
    it names, the derived description every plant loads and its meshes; a missing mesh counts as missing) and its
    options (tool frame, task scale and its source, joint roles, locks, regularise-inertia, tool rpy, the robot
    profile's sha256, the per-scenario-group placements).  ``spec``: a :class:`paper_repro.robot_task.RobotSpec`.
    Paths are not part of it (a moved copy of the same files is the same key); an edit of any byte of them is a
    new key."""
    h = hashlib.sha256()
    for f in dict.fromkeys([spec.urdf, spec.plant_urdf]):
        h.update(b"urdf\0" + Path(f).read_bytes() + b"\0")
        for link, _, p in mesh_paths(f):
            h.update(f"mesh {link}\0".encode() + (p.read_bytes() if p is not None and p.is_file() else b"<missing>")
                     + b"\0")
    der = spec.derivation or {}
    opts = {"tool_frame": spec.tool_frame, "task_scale": repr(spec.scale), "task_scale_source": spec.scale_source,
            "dof": spec.dof, "roles": list(spec.roles),
            "locked": [[d["joint"], repr(d["value"])] for d in der.get("locked", [])],
            "regularise_inertia": repr(der.get("regularise_inertia")), "tool_rpy": repr(der.get("tool_rpy")),
            "tool_parent": der.get("tool_parent"), "profile_sha256": getattr(spec, "profile_sha256", ""),
            "placements": [[g, repr(v)] for g, v in getattr(spec, "placements", ())]}
    h.update(json.dumps(opts, sort_keys=True).encode())
    return f"{Path(spec.urdf).stem}-{h.hexdigest()[:10]}"


def entry_problem(obj, job: str, reading: dict) -> str | None:
    """Why ``obj`` is not a valid cache entry of ``job`` under ``reading`` (None if it is)."""
    if not isinstance(obj, dict):
        return "not a JSON object"
    for k in ("rows", "error", "seconds", "job", "reading"):
        if k not in obj:
            return f"field {k!r} missing"
    if obj["error"] is not None:
        return "an error entry (errors are not cached)"
    if obj["job"] != job or obj["reading"] != reading:
        return f"it holds job {obj['job']!r} under another reading than its file name says"
    s = obj["seconds"]
    if isinstance(s, bool) or not isinstance(s, (int, float)) or not (math.isfinite(s) and s >= 0):
        return f"seconds={s!r} is not a duration"
    rows = obj["rows"]
    if not isinstance(rows, list):
        return "rows is not a list"
    if not rows and not (isinstance(obj.get("diverged"), str) and obj["diverged"]):
        return "no rows and no divergence reason"
    for r in rows:
        if not isinstance(r, dict) or set(r) != {"claim_id", "backend", "variant", "measured"}:
            return f"row {r!r} is not {{claim_id, backend, variant, measured}}"
        if not all(isinstance(r[k], str) and r[k] for k in ("claim_id", "backend", "variant")):
            return f"row {r!r} has an empty name"
        m = r["measured"]
        if m is not None and (isinstance(m, bool) or not isinstance(m, (int, float)) or math.isnan(m)):
            return f"row {r['claim_id']}: measured={m!r} is not a number or null"
    return None


def read_entry(path: Path, job: str, reading: dict, quiet: bool = False) -> dict | None:
    """The cached result at ``path``, or None (missing; or invalid: then named on stderr and deleted)."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        obj = json.loads(path.read_text())
        why = entry_problem(obj, job, reading)
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        why = f"unreadable ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})"
    if why is None:
        return obj
    if not quiet:
        print(f"warning: discarded cache entry {str(path)!r}: {why}; it is recomputed", file=sys.stderr)
    path.unlink(missing_ok=True)
    return None
