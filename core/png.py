"""Figures as small PNGs: a matplotlib figure rendered, reduced to a 256-colour palette and written atomically.

The suite's figures are line plots and verdict maps with a few dozen distinct colours plus anti-aliasing, so a
median-cut palette of 256 colours keeps them visually unchanged at a third of the size of matplotlib's RGBA
PNG (measured on the committed results/: 3.23 MB -> 1.10 MB over 24 figures).  No number is read back from a
figure; every claim is computed from the traces.
"""
from __future__ import annotations

import io

from core._io import write_bytes

__all__ = ["save_png", "palette_png"]


def palette_png(png: bytes) -> bytes:
    """``png`` (any mode) as an optimised 256-colour palette PNG (deterministic for the same input)."""
    from PIL import Image

    im = Image.open(io.BytesIO(png))
    out = io.BytesIO()
    im.convert("RGB").quantize(256, method=Image.Quantize.MEDIANCUT).save(out, "PNG", optimize=True)
    return out.getvalue()


def save_png(fig, path, dpi: float) -> None:
    """``fig.savefig`` at ``dpi`` into memory, then :func:`palette_png` to ``path`` (atomic replace)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    write_bytes(path, palette_png(buf.getvalue()))
