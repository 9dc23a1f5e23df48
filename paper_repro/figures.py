"""One PNG per paper figure, drawn from the written traces, with the paper's reported values marked."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from paper_repro.measure import read_trace, trace_file  # noqa: E402

__all__ = ["make_all"]


def _paper(rows, cid):
    for r in rows:
        if r["claim_id"] == cid and r["paper_value"] != "":
            return float(r["paper_value"])
    return None


def _save(fig, path):  # into the pipeline's temporary folder, swapped in whole
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _hline(ax, y, label, color="k"):
    if y is not None:
        ax.axhline(y, ls="--", lw=0.8, color=color)
        ax.annotate(f"paper: {label} {y:g}", (0.99, y), xycoords=("axes fraction", "data"), ha="right", va="bottom",
                    fontsize=7, color=color)


def _tr(out, name):
    p = Path(out) / "traces" / trace_file(name)
    return read_trace(p) if p.exists() else None


def make_all(out, rows) -> None:
    out = Path(out)
    fd = out / "figures"
    fd.mkdir(exist_ok=True)
    for f in (_fig3, _fig5, _fig7, _fig8, _fig9, _fig10, _fig15, _fig16_17, _fig18):
        f(out, fd, rows)
    from paper_repro import figure_fig5

    figure_fig5.figure(out, fd, rows)  # figures/fig5.png: the activation curve of (61), the paper's Fig. 5
    from paper_repro import removal

    removal.figure(out, fd, rows)  # figures/removal.png and removal.csv


def _fig3(out, fd, rows):
    df = _tr(out, "fig3_switching")
    if df is None:
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    for c in ("sgn", "sat", "atan", "tanh", "theta", "fal"):
        ax.plot(df["t"], df[c], label=c)
    _hline(ax, 1.0, "curves approach")
    ax.set(xlabel="s", ylabel="f(s)", title="Fig. 3 switching functions")
    ax.legend(fontsize=7)
    _save(fig, fd / "fig3.png")


def _fig5(out, fd, rows):
    df = _tr(out, "fig5_impedance_sweep_force1d")  # the text's k/b statement, not the paper's Fig. 5
    if df is None:
        return
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.5))
    for c in ("f_k50", "f_k400"):
        ax[0].plot(df["t"], df[c], label=c)
    for c in ("f_b30", "f_b240"):
        ax[1].plot(df["t"], df[c], label=c)
    for a, ttl in zip(ax, ("stiffness k (x_d 2 mm short)", "damping b")):
        _hline(a, 15.0, "f_d")
        a.set(xlabel="t [s]", ylabel="f_e [N]", title=f"force error vs {ttl} (text beside Fig. 5)")
        a.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, fd / "fig5_impedance_sweep.png")


def _fig7(out, fd, rows):
    df = _tr(out, "fig7_surfaces_literal")
    if df is None:
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    for k in ("tsmc", "ntsmc", "ftsmc", "nftsmc"):
        ax.plot(df["t"], df[f"e_{k}"], label=k.upper())
    ax.set(xlabel="t [s]", ylabel="e", title="Fig. 7 (literal gains): paper says NFTSMC converges fastest")
    ax.legend()
    _save(fig, fd / "fig7.png")


def _six(out, prefix):
    import backends

    return [(b, _tr(out, f"{prefix}_{b}")) for b in backends.available() if _tr(out, f"{prefix}_{b}") is not None]


def _fig8(out, fd, rows):
    tr = _six(out, "fig8_9")
    if not tr:
        return
    fig, axs = plt.subplots(1, len(tr), figsize=(4 * len(tr), 3.5), squeeze=False)
    for ax, (b, df) in zip(axs[0], tr):
        for c in ("nftsmc", "nftsmc_rec", "pid", "smc"):
            ax.semilogy(df["t"], df[f"emax_{c}"].clip(lower=1e-4), label=c, lw=0.8)
        _hline(ax, 0.4, "abstract bound [deg]")
        ax.set(xlabel="t [s]", ylabel="max_j |e_j| [deg]", title=f"Fig. 8 on {b}")
        ax.legend(fontsize=6)
    fig.tight_layout()
    _save(fig, fd / "fig8.png")


def _fig9(out, fd, rows):
    tr = _six(out, "fig8_9")
    if not tr:
        return
    b, df = tr[0]
    fig, axs = plt.subplots(2, 2, figsize=(9, 6), sharex=True)
    for ax, c in zip(axs.ravel(), ("nftsmc", "nftsmc_sgn", "pid", "smc")):
        for j in (1, 2, 3):
            ax.plot(df["t"], df[f"tau{j}_{c}"], lw=0.5, label=f"tau{j}")
        ax.set(title=f"Fig. 9 {c} on {b}", ylabel="tau [N m]")
        ax.legend(fontsize=6)
    axs[1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    _save(fig, fd / "fig9.png")


def _fig10(out, fd, rows):
    if all(_tr(out, f"fig10{case}_inverse_step") is None for case in "abcd"):
        return  # Fig. 10 did not run (a subset run): no blank figure
    fig, axs = plt.subplots(2, 2, figsize=(11, 7))
    for ax, case in zip(axs.ravel(), "abcd"):
        df = _tr(out, f"fig10{case}_inverse_step")
        if df is None:
            continue
        ax.plot(df["t"], df["f_aic"], label="AIC 1-DOF", color="C0")
        ax.plot(df["t"], df["f_avic"], label="AVIC 1-DOF", color="C1")
        dr = _tr(out, f"fig10{case}_reference")
        if dr is not None:
            ax.plot(dr["t"], dr["f_aic"], "--", lw=0.8, label="AIC 6-DOF (reference)", color="C0")
            ax.plot(dr["t"], dr["f_avic"], "--", lw=0.8, label="AVIC 6-DOF (reference)", color="C1")
        for ctl, col in (("aic", "C0"), ("avic", "C1")):
            _hline(ax, _paper(rows, f"fig10{case}.{ctl}.max"), f"{ctl.upper()} max", col)
            _hline(ax, _paper(rows, f"fig10{case}.{ctl}.min"), f"{ctl.upper()} min", col)
        ax.set(title=f"Fig. 10{case}", xlabel="t [s]", ylabel="f_e [N]")
        ax.legend(fontsize=6, loc="lower right")
    fig.tight_layout()
    _save(fig, fd / "fig10.png")


def _fig15(out, fd, rows):
    tr = _six(out, "grinding_first_contact")
    if not tr:
        return
    fig, axs = plt.subplots(1, len(tr), figsize=(4 * len(tr), 3.5), squeeze=False)
    for ax, (b, df) in zip(axs[0], tr):
        for c in ("basic", "aic", "avic"):
            ax.plot(df["t"], df[f"f_n_{c}"], lw=0.7, label=c)
        _hline(ax, 28.0, "basic ~")
        _hline(ax, 32.0, "AIC peak", "C1")
        _hline(ax, 25.0, "AVIC ~", "C2")
        ax.set(title=f"Fig. 15 on {b}", xlabel="t [s]", ylabel="f_n [N]", ylim=(0, 50))
        ax.legend(fontsize=6)
    fig.tight_layout()
    _save(fig, fd / "fig15.png")


def _fig16_17(out, fd, rows):
    tr = _six(out, "grinding_avic")
    if not tr:
        return
    b, df = tr[0]
    fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    axs[0].plot(df["t"], df["f_n"], lw=0.6)
    _hline(axs[0], 25.0, "f_d")
    axs[0].set(ylabel="f_n [N]", title=f"Figs. 15-18 AVIC on {b} (disturbances shaded)")
    for j in range(1, 7):
        axs[1].plot(df["t"], df[f"q{j}"], lw=0.7, label=f"q{j}")
        axs[2].plot(df["t"], df[f"e{j}_deg"], lw=0.7, label=f"e{j}")
    _hline(axs[2], 0.4, "abstract bound [deg]")
    axs[1].set(ylabel="q [rad] (Fig. 16)")
    axs[2].set(ylabel="e [deg] (Fig. 17)", xlabel="t [s]")
    from paper_repro.scenarios.grinding import D1, D1_LEN, D2, D2_LEN

    for ax in axs:
        ax.axvspan(D1, D1 + D1_LEN, alpha=0.15)
        ax.axvspan(D2, D2 + D2_LEN, alpha=0.15)
    axs[1].legend(fontsize=6, ncol=6)
    axs[2].legend(fontsize=6, ncol=6)
    fig.tight_layout()
    _save(fig, fd / "fig16_17.png")


def _fig18(out, fd, rows):
    """Joint tracking error during the grinding run, every 6-DOF plant (``grinding_joint_error.png``).

    Caption ambiguity: the paper's text cites "Fig. 18" for the joint errors, but its Fig. 17
    caption is "Position tracking error performance diagram" and its Fig. 18 caption is
    "Comparative diagram of wheel spoke grinding experiments"; the file is named by what it shows."""
    from paper_repro.scenarios.grinding import D1, D1_LEN, D2, D2_LEN

    tr = _six(out, "grinding_avic")
    if not tr:
        return
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for b, df in tr:
        ax.plot(df["t"], df["emax_deg"], lw=0.7, label=b)
    _hline(ax, 0.4, "abstract bound [deg]")
    ax.axvspan(D1, D1 + D1_LEN, alpha=0.15)
    ax.axvspan(D2, D2 + D2_LEN, alpha=0.15)
    ax.set(xlabel="t [s]", ylabel="max_j |e_j| [deg]", yscale="log",
           title="AVIC grinding: joint tracking error (paper: Fig. 17 caption / Fig. 18 in the text)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, fd / "grinding_joint_error.png")

