"""URDF checks shared by the model and the plants: parsing, physical validity, package directories.

* :func:`build_model` parses with Pinocchio and turns its parse errors
  (``ValueError`` / ``RuntimeError`` on an empty, truncated or non-XML file) into
  :class:`~core.errors.InvalidParameter` naming the file; urdfdom's own messages,
  printed by C++ on file descriptor 2, are captured and put into the error's
  detail instead of the terminal.
* :func:`check_inertials` checks every ``<inertial>`` of the file: mass >= 0, the
  inertia tensor symmetric positive definite and its principal moments satisfying
  the triangle inequality (a zero mass needs a zero tensor: a frame link).  A
  degenerate tensor is refused naming the link and ``--regularise-inertia``
  (:func:`core.robot_reduce.derive` floors it on the description every plant loads).
* :func:`package_dirs` finds the directory of every ROS package a ``package://``
  URI of the file names, by walking up from the URDF's directory.
"""
from __future__ import annotations

import os
import re
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from core.errors import InvalidParameter

__all__ = ["build_model", "check_inertials", "package_dirs", "frame_names"]

# The principal moments of a URDF are usually written with 4-7 significant digits; a
# triangle inequality violated by less than this relative amount is rounding of the file.
TRIANGLE_RTOL = 1e-6
_PKG = re.compile(r"package://([^/\"'\s]+)/")


def _captured_fd2(fn):
    """Run ``fn()`` with C-level stderr redirected to a temporary file; return (result, text, exc)."""
    try:
        fd = os.dup(2)
    except OSError:  # pragma: no cover - no fd 2
        try:
            return fn(), "", None
        except (ValueError, RuntimeError) as exc:
            return None, "", exc
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            res, exc = fn(), None
        except (ValueError, RuntimeError) as e:
            res, exc = None, e
        finally:
            os.dup2(fd, 2)
            os.close(fd)
        tmp.seek(0)
        text = tmp.read().decode(errors="replace").strip()
    return res, text, exc


def build_model(path: str):
    """Pinocchio model of the URDF ``path``; a parse error is an InvalidParameter naming the file."""
    import pinocchio as pin

    model, noise, exc = _captured_fd2(lambda: pin.buildModelFromUrdf(path))
    if exc is not None:
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        if noise:
            detail += "; urdfdom: " + " | ".join(noise.splitlines()[:3])
        raise InvalidParameter("urdf_path", path, "a well-formed URDF file Pinocchio can parse", detail) from None
    return model


def frame_names(path: str) -> list[str]:
    return [f.name for f in build_model(path).frames]


def _root(path: str):
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise InvalidParameter("urdf_path", path, "a well-formed URDF (XML) file", str(exc)) from None


def check_inertials(path: str) -> None:
    """Reject a URDF link with a negative mass or a non-physical inertia tensor (see module doc)."""
    for link in _root(path).iter("link"):
        name = link.get("name", "?")
        inert = link.find("inertial")
        if inert is None:
            continue
        m_el, i_el = inert.find("mass"), inert.find("inertia")
        try:
            m = float(m_el.get("value", "0")) if m_el is not None else 0.0
            keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
            v = {k: float(i_el.get(k, "0")) if i_el is not None else 0.0 for k in keys}
        except ValueError as exc:
            raise InvalidParameter("urdf_path", path, "numeric <mass> and <inertia> values",
                                   f"link {name!r}: {exc}") from None
        I = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]])
        if not (np.isfinite(m) and np.all(np.isfinite(I))):
            raise InvalidParameter("urdf_path", path, "finite link masses and inertias", f"link {name!r}")
        if m < 0.0:
            raise InvalidParameter("urdf_path", path, "link masses >= 0", f"link {name!r} has mass {m}")
        lam = np.linalg.eigvalsh(I)
        if m == 0.0:
            if np.any(I != 0.0):
                raise InvalidParameter("urdf_path", path, "a zero-mass link (a frame) with a zero inertia tensor",
                                       f"link {name!r} has principal moments {lam.tolist()}")
            continue
        if not lam[0] > 0.0:
            raise InvalidParameter("urdf_path", path, "positive-definite link inertia tensors",
                                   f"link {name!r} has principal moments {lam.tolist()}; to floor a degenerate "
                                   "link (e.g. a rod) pass --regularise-inertia EPS (API: "
                                   "core.robot_reduce.derive(path, regularise_inertia=EPS))")
        if lam[0] + lam[1] < lam[2] * (1.0 - TRIANGLE_RTOL):
            raise InvalidParameter("urdf_path", path, "principal moments obeying the triangle inequality "
                                   f"I1 + I2 >= I3 (to {TRIANGLE_RTOL:g} relative)",
                                   f"link {name!r} has principal moments {lam.tolist()}")


def package_dirs(path: str) -> dict[str, str]:
    """``{package: directory}`` for every ``package://NAME/`` URI in the URDF ``path``.

    The directory of ``NAME`` is the nearest ancestor of the URDF's directory that
    is named ``NAME`` or holds a ``package.xml`` whose ``<name>`` is ``NAME``.  A
    package that cannot be found is left out (the engines then skip its meshes).
    """
    text = Path(path).read_text(errors="replace")
    out: dict[str, str] = {}
    for pkg in sorted(set(_PKG.findall(text))):
        for d in Path(path).resolve().parents:
            if d.name == pkg or _package_name(d) == pkg:
                out[pkg] = str(d)
                break
    return out


def _package_name(d: Path) -> str | None:
    px = d / "package.xml"
    if not px.is_file():
        return None
    try:
        el = ET.parse(px).getroot().find("name")
    except ET.ParseError:
        return None
    return el.text.strip() if el is not None and el.text else None
