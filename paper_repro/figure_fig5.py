"""figures/fig5.png: the activation-function characteristic curve of (61) (the paper's Fig. 5).

Drawn from the trace ``fig5_activation`` (one column per first-layer unit, written by the
``fig5_activation`` scenario from the network parameters in use).  Kept out of
``paper_repro/figures.py`` so that the figure of each scenario stays next to its own choices.
"""
from __future__ import annotations

from pathlib import Path

__all__ = ["figure"]


def figure(out, fd, rows=None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from paper_repro.measure import read_trace, trace_file

    path = Path(out) / "traces" / trace_file("fig5_activation")
    if not path.exists():
        return
    df = read_trace(path)
    fig, ax = plt.subplots(figsize=(6, 3.8))
    for c in (c for c in df.columns if c.startswith("h_")):
        ax.plot(df["t"], df[c], lw=1.0, label=c)
    ax.set(xlabel="force error dF [N]", ylabel="h_i(dF)",
           title="Fig. 5: activation curves (61), network in use")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(Path(fd) / "fig5.png", dpi=90)
    plt.close(fig)
