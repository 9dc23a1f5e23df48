"""The paper's figures, one builder per PNG: ``builder(c) -> matplotlib figure | None`` (None: its traces are
not in the results folder).  Each scenario declares its own in ``@SUITE.add(figures={png id: builder})``;
``c`` is a :class:`paper_repro.figures.FigureContext` whose ``spec`` is that scenario's spec, so the windows
and event times shaded here are the scenario's declared ones (``c.spec.window(name)``, ``c.spec.event(name)``).

Every figure that compares plants overlays them on one axis (line style = plant) with a residual panel below
(plant − reference plant).  The paper's values are shaded with their tolerance band, coloured by the run's
verdict (green reproduced, red deviates, orange mixed across plants), and the evaluation windows are shaded.
Every label is in a legend outside the axes, so no two labels overlap (``tests/test_figures_overlay.py``).
"""
from __future__ import annotations

import textwrap

from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from paper_repro import _figkit as fk

__all__ = ["CONTROLLER_LABELS", "fig3", "fig5_impedance_sweep", "fig7", "fig8", "fig9", "fig10", "fig15",
           "fig16_17", "grinding_joint_error"]

#: what every controller key of the Fig. 8-9 traces is (the legend spells it out)
CONTROLLER_LABELS = {
    "nftsmc": "DOB-NFTSMC, literal gains in (13) (primary)",
    "nftsmc_rec": "nftsmc_rec: DOB-NFTSMC with the reciprocal convention K1⁻¹, K2⁻¹ in (13) (variant 'reciprocal')",
    "nftsmc_sgn": "DOB-NFTSMC with sgn switching",
    "pid": "DOB-PID",
    "smc": "DOB-SMC",
}


def _wrap(s: str, n: int = 58) -> str:
    return "\n".join(textwrap.wrap(s, n))


def _bound_lines(ax, both=True):
    """The abstract's 0.4° tracking bound, at +0.4 and (``both``) −0.4."""
    for y in ((0.4, -0.4) if both else (0.4,)):
        ax.axhline(y, color="k", ls="--", lw=0.8, gid=f"bound{y:+.1f}")
    return Line2D([], [], color="k", ls="--", lw=0.8, label="abstract bound ±0.4° (paper)" if both else
                  "abstract bound 0.4° (paper)")


def fig3(c):
    import matplotlib.pyplot as plt  # pyplot only when drawing: the scenarios (workers) import this module

    df = c.trace("fig3_switching")
    if df is None:
        return None
    fig, ax = plt.subplots(figsize=(7.5, 4), constrained_layout=True)
    for k in ("sgn", "sat", "atan", "tanh", "theta", "fal"):
        ax.plot(df["t"], df[k], label=k)
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label="±1: the curves approach it (paper)")
    ax.axhline(-1.0, color="k", ls="--", lw=0.8)
    ax.set(xlabel="s", ylabel="f(s)", title="Fig. 3 switching functions")
    fk.legend(ax, ax.get_legend_handles_labels()[0])
    return fig


def fig5_impedance_sweep(c):
    import matplotlib.pyplot as plt  # pyplot only when drawing: the scenarios (workers) import this module

    df = c.trace("fig5_impedance_sweep_force1d")  # the text's k/b statement, not the paper's Fig. 5
    if df is None:
        return None
    fig, ax = plt.subplots(1, 2, figsize=(11, 3.8), constrained_layout=True)
    for a, cols, ttl in ((ax[0], ("f_k50", "f_k400"), "stiffness k (x_d 2 mm short)"),
                         (ax[1], ("f_b30", "f_b240"), "damping b")):
        for k in cols:
            a.plot(df["t"], df[k], label=k)
        a.axhline(15.0, color="k", ls="--", lw=0.8, label="f_d = 15 N")
        a.set(xlabel="t [s]", ylabel="f_e [N]", title=f"force vs {ttl} (text beside Fig. 5)")
        fk.legend(a, a.get_legend_handles_labels()[0])
    return fig


def fig7(c):
    import matplotlib.pyplot as plt  # pyplot only when drawing: the scenarios (workers) import this module

    df = c.trace("fig7_surfaces_literal")
    if df is None:
        return None
    fig, ax = plt.subplots(figsize=(7.5, 4), constrained_layout=True)
    for k in ("tsmc", "ntsmc", "ftsmc", "nftsmc"):
        ax.plot(df["t"], df[f"e_{k}"], label=k.upper())
    ax.set(xlabel="t [s]", ylabel="e", title="Fig. 7 (literal gains): paper says NFTSMC converges fastest")
    fk.legend(ax, [*ax.get_legend_handles_labels()[0], c.verdict("fig7.nftsmc.fastest")])
    return fig


def fig8(c):
    import matplotlib.pyplot as plt  # pyplot only when drawing: the scenarios (workers) import this module

    tr = c.plants("fig8_9")
    if not tr:
        return None
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True, height_ratios=(3, 1),
                                  constrained_layout=True)
    worst = float("nan")
    handles = []
    for i, k in enumerate(("nftsmc", "nftsmc_rec", "pid", "smc")):
        col = f"C{i}"
        w = fk.overlay(ax, axr, tr, f"emax_{k}", col, transform=lambda y: y.clip(min=1e-4))
        worst = w if worst != worst else max(worst, w)
        handles.append(Line2D([], [], color=col, label=_wrap(CONTROLLER_LABELS[k])))
    ax.set_yscale("log")
    handles.append(_bound_lines(ax, both=False))
    conv = c.spec.window("convergence")
    handles.append(fk.window(ax, *conv, "window of the convergence claims (time to reach 0.4°)"))
    for a in (ax, axr):
        a.axvspan(*c.spec.window("peak_error"), color="tab:purple", alpha=0.08, lw=0)
    handles.append(Patch(facecolor="tab:purple", alpha=0.2, label="joint-torque disturbance + 1 s (peak-error window)"))
    for cid in ("fig8.nftsmc.fastest", "fig8.nftsmc_vs_smc.faster_pct", "abstract.pid_improvement"):
        handles.append(c.verdict(cid))
    fk.legend(ax, handles + fk.plant_handles([b for b, _ in tr]))
    ax.set(ylabel="max_j |e_j| [deg]", title="Fig. 8: joint tracking error of every controller, every plant overlaid")
    fk.residual_title(axr, worst, "°")
    axr.set(xlabel="t [s]", ylabel="Δ [deg]")
    return fig


def fig9(c):
    import matplotlib.pyplot as plt  # pyplot only when drawing: the scenarios (workers) import this module

    tr = c.plants("fig8_9")
    if not tr:
        return None
    b, df = tr[0]
    fig, axs = plt.subplots(2, 2, figsize=(10, 6), sharex=True, constrained_layout=True)
    for ax, k in zip(axs.ravel(), ("nftsmc", "nftsmc_sgn", "pid", "smc")):
        for j in (1, 2, 3):
            ax.plot(df["t"], df[f"tau{j}_{k}"], lw=0.5, label=f"tau{j}")
        ax.set(title=_wrap(f"Fig. 9 {CONTROLLER_LABELS[k]} on {b}", 50), ylabel="tau [N m]")
        ax.title.set_fontsize(8)
        ax.legend(fontsize=6, loc="upper right")
    axs[1, 0].set_xlabel("t [s]")
    return fig


def fig10(c):
    import matplotlib.pyplot as plt  # pyplot only when drawing: the scenarios (workers) import this module

    if all(c.trace(f"fig10{case}_inverse_step") is None for case in "abcd"):
        return None  # Fig. 10 did not run (a subset run): no blank figure
    T_EV, T = c.spec.event("event"), c.spec.window("run")[1]
    fig = plt.figure(figsize=(15, 15), constrained_layout=True)
    gs = fig.add_gridspec(4, 2, height_ratios=(3, 1, 3, 1))
    six = [b for b, _ in c.plants("fig10a")]
    for i, case in enumerate("abcd"):
        ax = fig.add_subplot(gs[2 * (i // 2), i % 2])
        axr = fig.add_subplot(gs[2 * (i // 2) + 1, i % 2], sharex=ax)
        d1 = c.trace(f"fig10{case}_inverse_step")
        handles = []
        if d1 is not None:
            ax.plot(d1["t"], d1["f_aic"], color="C0", lw=1.6, alpha=0.5)
            ax.plot(d1["t"], d1["f_avic"], color="C1", lw=1.6, alpha=0.5)
            handles.append(Line2D([], [], color="0.5", lw=1.6, alpha=0.5, label="1-DOF plant (force1d, 0.2 ms)"))
        tr = [(b, c.trace(f"fig10{case}_{b}")) for b in six]
        worst = float("nan")
        for col, k in (("C0", "aic"), ("C1", "avic")):
            w = fk.overlay(ax, axr, tr, f"f_{k}", col)
            worst = w if worst != worst else max(worst, w)
        handles += [Line2D([], [], color="C0", label="AIC"), Line2D([], [], color="C1", label="AVIC")]
        handles += fk.plant_handles(six, " (6-DOF press, 1 ms)")
        for k in ("aic", "avic"):
            for q in ("max", "min"):
                handles.append(c.band(ax, f"fig10{case}.{k}.{q}", f"{k.upper()} {q}", " N"))
        t0 = 0.0 if case == "a" else T_EV
        handles.append(fk.window(ax, t0, T, "evaluation window" + (" (after the event)" if case != "a" else "")))
        fk.legend(ax, handles)
        ax.set(title=f"Fig. 10{case}", ylabel="f_e [N]")
        fk.residual_title(axr, worst, " N")
        axr.set(xlabel="t [s]", ylabel="Δ f [N]")
    return fig


def fig15(c):
    import matplotlib.pyplot as plt  # pyplot only when drawing: the scenarios (workers) import this module

    tr = c.plants("grinding_first_contact")
    if not tr:
        return None
    QUIET = c.spec.window("quiet")
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(11, 6), sharex=True, height_ratios=(3, 1), constrained_layout=True)
    worst = float("nan")
    handles = []
    for col, k in (("C0", "basic"), ("C1", "aic"), ("C2", "avic")):
        w = fk.overlay(ax, axr, tr, f"f_n_{k}", col)
        worst = w if worst != worst else max(worst, w)
        handles.append(Line2D([], [], color=col, label=k))
    for cid, what in (("fig15.basic.mean_force", "basic mean"), ("fig15.aic.peak", "AIC peak"),
                      ("fig15.avic.peak", "AVIC peak")):
        handles.append(c.band(ax, cid, what, " N"))
    handles.append(fk.window(ax, QUIET[0], QUIET[1], f"quiet window [{QUIET[0]:g}, {QUIET[1]:g}) s (mean, "
                                                      "fluctuation); the peaks are taken before it"))
    fk.legend(ax, handles + fk.plant_handles([b for b, _ in tr]))
    ax.set(title="Fig. 15: grinding contact force at first contact, every plant overlaid", ylabel="f_n [N]",
           ylim=(0, 50))
    fk.residual_title(axr, worst, " N")
    axr.set(xlabel="t [s]", ylabel="Δ f_n [N]")
    return fig


def _dist_windows(c, ax):
    for name in ("disturbance_1", "disturbance_2"):
        ax.axvspan(*c.spec.window(name), color="tab:purple", alpha=0.12, lw=0)
    return Patch(facecolor="tab:purple", alpha=0.3, label="external-force disturbances")


def fig16_17(c):
    import matplotlib.pyplot as plt  # pyplot only when drawing: the scenarios (workers) import this module

    tr = c.plants("grinding_avic")
    if not tr:
        return None
    b, df = tr[0]
    fig, axs = plt.subplots(3, 1, figsize=(10, 8.5), sharex=True, constrained_layout=True)
    axs[0].plot(df["t"], df["f_n"], lw=0.6, label="f_n")
    axs[0].axhline(25.0, color="k", ls="--", lw=0.8, label="f_d = 25 N")
    axs[0].set(ylabel="f_n [N]", title=f"Figs. 16-17: AVIC grinding on {b}")
    for j in range(1, 7):
        axs[1].plot(df["t"], df[f"q{j}"], lw=0.7, label=f"q{j}")
        axs[2].plot(df["t"], df[f"e{j}_deg"], lw=0.7, label=f"e{j}")
    bound = _bound_lines(axs[2], both=True)
    axs[1].set(ylabel="q [rad] (Fig. 16)")
    axs[2].set(ylabel="e [deg] (Fig. 17)", xlabel="t [s]")
    for ax in axs:
        h = _dist_windows(c, ax)
    fk.legend(axs[0], [*axs[0].get_legend_handles_labels()[0], h])
    fk.legend(axs[1], axs[1].get_legend_handles_labels()[0])
    fk.legend(axs[2], [*axs[2].get_legend_handles_labels()[0], bound, c.verdict("fig17.joints34.largest"),
                       c.verdict("abstract.tracking_error")])
    return fig


def grinding_joint_error(c):
    """Joint tracking error during the grinding run, every 6-DOF plant (``grinding_joint_error.png``).

    Caption ambiguity: the paper's text cites "Fig. 18" for the joint errors, but its Fig. 17
    caption is "Position tracking error performance diagram" and its Fig. 18 caption is
    "Comparative diagram of wheel spoke grinding experiments"; the file is named by what it shows."""
    import matplotlib.pyplot as plt  # pyplot only when drawing: the scenarios (workers) import this module

    tr = c.plants("grinding_avic")
    if not tr:
        return None
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(11, 5.5), sharex=True, height_ratios=(3, 1),
                                  constrained_layout=True)
    worst = fk.overlay(ax, axr, tr, "emax_deg", "C0")
    ax.set_yscale("log")
    handles = [Line2D([], [], color="C0", label="max_j |e_j| (AVIC)"), _bound_lines(ax, both=False),
               _dist_windows(c, ax)]
    for t0, t1 in (w for name, w in c.spec.windows.items() if name.startswith("exclude")):
        ax.axvspan(t0, t1, facecolor="none", edgecolor="0.5", hatch="//", lw=0)
    handles.append(Patch(facecolor="none", edgecolor="0.5", hatch="//",
                         label=_wrap("excluded from the whole-run claims (approach, disturbances + recovery)")))
    handles += [c.verdict("abstract.tracking_error"), c.verdict("conclusion.tracking_error")]
    fk.legend(ax, handles + fk.plant_handles([b for b, _ in tr]))
    ax.set(ylabel="max_j |e_j| [deg]",
           title="AVIC grinding: joint tracking error (paper: Fig. 17 caption / Fig. 18 in the text)")
    fk.residual_title(axr, worst, "°")
    axr.set(xlabel="t [s]", ylabel="Δ [deg]")
    return fig
