"""Figures as palette PNGs (core/png.py): same pixels grid as matplotlib's, 256 colours, deterministic."""
import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from PIL import Image  # noqa: E402

from core.png import save_png  # noqa: E402


def test_save_png_is_a_deterministic_palette_png_of_the_figure(tmp_path):
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot(range(50), [x * x for x in range(50)], label="x^2")
    ax.legend()
    rgba = io.BytesIO()
    fig.savefig(rgba, format="png", dpi=50)
    save_png(fig, tmp_path / "a.png", dpi=50)
    save_png(fig, tmp_path / "b.png", dpi=50)
    plt.close(fig)
    a = Image.open(tmp_path / "a.png")
    assert a.mode == "P" and a.size == Image.open(io.BytesIO(rgba.getvalue())).size == (200, 150)
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    assert (tmp_path / "a.png").stat().st_size < len(rgba.getvalue())
