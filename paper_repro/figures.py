"""One PNG per paper figure, drawn from the written traces by the builders the scenarios declare.

Each scenario declares its figures in ``@SUITE.add(figures={png id: builder})``
(``paper_repro/scenarios/suite.py``); this module draws every declared one into ``figures/`` with a
:class:`FigureContext` (the traces, the run's rows, the declaring scenario's spec).  The paper's
builders are in :mod:`paper_repro.figures_paper`; :data:`BUILDERS` is derived from the suite.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

import backends  # noqa: E402
from core.png import save_png  # noqa: E402
from paper_repro import _figkit as fk  # noqa: E402
from paper_repro import scenarios  # noqa: E402
from paper_repro.figures_paper import CONTROLLER_LABELS, _wrap  # noqa: E402
from paper_repro.measure import read_trace, trace_file  # noqa: E402
from paper_repro.registry import load_claims  # noqa: E402

__all__ = ["make_all", "build", "CONTROLLER_LABELS", "FigureContext", "builders"]


class FigureContext:
    """What a figure builder draws from: the results folder ``out`` (its traces), the run's claim rows
    ``rows``, the claims registry, and ``spec``, the :class:`~paper_repro.scenarios.ScenarioSpec` of the
    scenario that declared the figure (its windows and events)."""

    def __init__(self, out, rows, spec=None):
        self.out, self.rows, self.spec = Path(out), rows, spec
        self.claims = {c.claim_id: c for c in load_claims()}

    def trace(self, name):
        p = self.out / "traces" / trace_file(name)
        if not p.exists() and self.out.name == "profiles" and (self.out.parent / "run.json").is_file():
            p = self.out.parent / "traces" / trace_file(name)  # the main run's normalised plants and reference
        return read_trace(p) if p.exists() else None

    def plants(self, prefix):
        """[(plant, trace)] of every 6-DOF plant with a ``{prefix}_{plant}`` trace, the reference first, then the
        engines, then ENGINE@PROFILE plants (``--profile`` runs)."""
        names = list(backends.available())
        td = self.out / "traces"
        if td.is_dir():
            reg = set(backends.registered())
            extra = sorted({p.name[len(prefix) + 1:].split(".")[0] for p in td.glob(f"{prefix}_*@*")})
            names += [n for n in extra if n.partition("@")[0] in reg]
        out = [(b, self.trace(f"{prefix}_{b}")) for b in names]
        return [(b, df) for b, df in out if df is not None]

    def band(self, ax, cid, what, unit="", variant="primary"):
        h = fk.paper_band(ax, self.claims, self.rows, cid, what, unit, variant)
        if h is not None:
            h.set_label(_wrap(h.get_label()))
        return h

    def verdict(self, cid, variant="primary"):
        kind, text = fk.verdict_summary(self.rows, cid, variant)
        return Patch(facecolor=fk.VERDICT_COLOR.get(kind, "0.6"), alpha=0.5, label=_wrap(f"{cid}: {text}"))


def builders() -> list[tuple[str, object, object]]:
    """[(png id, builder, scenario spec)] of every figure a registered scenario declares."""
    return scenarios.registry().builders()


def __getattr__(name: str):
    if name == "BUILDERS":  # (png id, builder) pairs, derived from the scenario registry
        return tuple((fid, b) for fid, b, _ in builders())
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def build(name: str, out, rows):
    """The figure ``name`` (a png id some scenario declares) drawn from the results folder ``out``, or None."""
    for fid, b, spec in builders():
        if fid == name:
            return b(FigureContext(out, rows, spec))
    raise KeyError(f"no scenario declares a figure {name!r} (figures: {[f for f, _, _ in builders()]})")


def _draw(args) -> str:
    """One figure ``(out, rows, png id)`` into ``out/figures/`` (a job of :func:`make_all` on an executor)."""
    out, rows, name = args
    for fid, f, spec in builders():
        if fid == name:
            fig = f(FigureContext(out, rows, spec))
            if fig is not None:
                fig.savefig(Path(out) / "figures" / f"{name}.png", dpi=90)
                plt.close(fig)
            return name
    raise KeyError(f"no scenario declares a figure {name!r}")


def make_all(out, rows, executor=None) -> None:
    """Every declared figure into ``out/figures/``.  ``executor`` (the run's, with more than one worker): the
    figures are drawn by its workers, side by side (rendering is most of a warm run's serial part, issue 25)."""
    out = Path(out)
    fd = out / "figures"
    fd.mkdir(exist_ok=True)
    if executor is not None and executor.jobs > 1:
        executor.map(_draw, [(str(out), rows, name) for name, _, _ in builders()])
        return
    for name, f, spec in builders():
        fig = f(FigureContext(out, rows, spec))
        if fig is not None:  # into the pipeline's temporary folder, swapped in whole
            save_png(fig, fd / f"{name}.png", dpi=90)
            plt.close(fig)
