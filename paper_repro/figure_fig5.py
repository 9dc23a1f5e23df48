"""figures/fig5.png: the activation-function characteristic curve of (61) (the paper's Fig. 5).

Drawn from the trace ``fig5_activation`` (one column per first-layer unit, written by the
``fig5_activation`` scenario from the network parameters in use); the scenario declares it
(``@SUITE.add(figures={"fig5": draw})``), so the figure of each scenario stays next to its own choices.
"""
from __future__ import annotations

from paper_repro.measure import read_trace, trace_file

__all__ = ["draw"]


def draw(c):
    """The figure from the folder of ``c`` (a :class:`paper_repro.figures.FigureContext`), or None."""
    import matplotlib.pyplot as plt  # pyplot only when drawing: the scenario (workers) imports this module

    path = c.out / "traces" / trace_file("fig5_activation")  # this folder's own trace only
    if not path.exists():
        return None
    df = read_trace(path)
    fig, ax = plt.subplots(figsize=(6, 3.8))
    for col in (col for col in df.columns if col.startswith("h_")):
        ax.plot(df["t"], df[col], lw=1.0, label=col)
    ax.set(xlabel="force error dF [N]", ylabel="h_i(dF)",
           title="Fig. 5: activation curves (61), network in use")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
