"""Every mesh a URDF names exists, checked before an engine loads it (PyBullet, DART).

Without it a missing mesh is an engine traceback (``pybullet.error: Cannot load URDF file``) or a
silently empty shape, and the mesh is not named.  :func:`check_meshes` resolves each
``<mesh filename=...>`` of the links (``package://NAME/...`` against
:func:`core._urdf.package_dirs`, ``file://`` and relative paths against the URDF's folder) and
raises :class:`~core.errors.InvalidParameter` naming the link, the mesh and where it was looked for.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from core._urdf import package_dirs
from core.errors import InvalidParameter

__all__ = ["check_meshes", "mesh_paths"]


def mesh_paths(urdf_path: str, visual: bool = True) -> list[tuple[str, str, Path | None]]:
    """[(link, filename as written, resolved path or None when its package is not found)]."""
    urdf = Path(urdf_path)
    try:
        root = ET.parse(urdf).getroot()
    except (ET.ParseError, OSError):
        return []  # the engine's own loader reports an unreadable URDF
    pkgs = package_dirs(str(urdf))
    out = []
    for link in root.iter("link"):
        for kind in ("collision", "visual") if visual else ("collision",):
            for el in link.iter(kind):
                for m in el.iter("mesh"):
                    fn = m.get("filename", "")
                    if not fn:
                        continue
                    if fn.startswith("package://"):
                        pkg, _, rest = fn[len("package://"):].partition("/")
                        p = Path(pkgs[pkg]) / rest if pkg in pkgs else None
                    elif fn.startswith("file://"):
                        p = Path(fn[len("file://"):])
                    else:
                        p = urdf.resolve().parent / fn
                    out.append((link.get("name", "?"), fn, p))
    return out


def check_meshes(urdf_path: str, visual: bool = True) -> None:
    """InvalidParameter naming the first mesh of ``urdf_path`` that does not exist."""
    for link, fn, p in mesh_paths(urdf_path, visual):
        if p is None:
            raise InvalidParameter("robot", urdf_path, "a URDF whose meshes exist",
                                   f"link {link!r}: mesh {fn!r}: its package is not found above the URDF's folder")
        if not p.is_file():
            raise InvalidParameter("robot", urdf_path, "a URDF whose meshes exist",
                                   f"link {link!r}: mesh {fn!r} not found (looked at {str(p)!r})")
