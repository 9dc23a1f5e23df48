"""The comparison figures (issue 9 item 6): plants overlaid with a residual panel, paper values as verdict-coloured
bands, no two labels overlapping (Fig. 10b/c drew 17.82 over 17.5 and 10.6 over 10.1), `nftsmc_rec` explained,
and the 0.4° bound of Figs. 16-17 at both signs.  Drawn from small synthetic traces in the runs' trace format."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

import backends
from paper_repro import _figkit as fk
from paper_repro import figures
from paper_repro.measure import trace_file, write_trace

T = np.arange(0.0, 3.0, 0.01)


def _plants():
    return ["reference", *[b for b in backends.available() if b != "reference"][:1]]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("res")
    (out / "traces").mkdir()

    def put(name, cols):
        write_trace(pd.DataFrame({"t": T, **cols}), out / "traces" / trace_file(name))

    f = 15.0 * (1 - np.exp(-T / 0.1))
    for case in "abcd":
        put(f"fig10{case}_inverse_step", {"f_aic": f, "f_avic": 0.98 * f})
        for i, b in enumerate(_plants()):
            put(f"fig10{case}_{b}", {"f_aic": f + 1e-3 * i, "f_avic": 0.97 * f})
    e = 3.0 * np.exp(-T)
    for i, b in enumerate(_plants()):
        cols = {f"emax_{k}": e * (1 + 0.1 * j) + 1e-4 * i for j, k in enumerate(("nftsmc", "nftsmc_rec", "pid", "smc"))}
        cols.update({f"tau{j}_{k}": np.sin(T * j) for j in range(1, 7) for k in ("nftsmc", "nftsmc_sgn", "pid", "smc")})
        put(f"fig8_9_{b}", cols)
        put(f"grinding_first_contact_{b}", {f"f_n_{k}": 25 * (1 - np.exp(-T)) for k in ("basic", "aic", "avic")})
        g = {"f_n": 25 * (1 - np.exp(-T)), "emax_deg": e + 0.01}
        g.update({f"q{j}": 0.1 * j + 0 * T for j in range(1, 7)})
        g.update({f"e{j}_deg": -0.75 * np.exp(-T) * (j % 2 * 2 - 1) for j in range(1, 7)})
        put(f"grinding_avic_{b}", g)
    put("grinding_avic_dart@native", {**g, "emax_deg": e + 0.02})  # a --profile plant
    return out


ROWS = [  # the pairs of paper values that used to collide (10b: 17.82 / 17.5; 10c: 10.6 / 10.1), as a run gives them
    {"claim_id": cid, "variant": "primary", "backend": b, "verdict": v, "measured": m}
    for cid, b, v, m in (("fig10b.aic.max", "force1d", "deviates", "23.2"), ("fig10b.avic.max", "force1d",
                         "reproduced", "17.4"), ("fig10c.aic.min", "reference", "deviates", "0.0"),
                         ("fig10c.avic.min", "reference", "reproduced", "10.5"))]


NO_SYNTHETIC_TRACE = ("fig3", "fig5_impedance_sweep", "fig7", "fig5", "removal")


@pytest.mark.parametrize("name", [n for n, _ in figures.BUILDERS if n not in NO_SYNTHETIC_TRACE])
def test_no_two_labels_overlap(folder, name):
    fig = figures.build(name, folder, ROWS)
    try:
        assert fig is not None
        assert fk.overlapping_texts(fig) == []
    finally:
        plt.close(fig)


def test_the_overlap_check_can_fail():
    fig, ax = plt.subplots()
    ax.annotate("paper: AIC max 17.82", (0.9, 17.82), xycoords=("axes fraction", "data"), ha="right")
    ax.annotate("paper: AVIC max 17.5", (0.9, 17.5), xycoords=("axes fraction", "data"), ha="right")
    ax.set_ylim(0, 30)
    assert len(fk.overlapping_texts(fig)) == 1
    plt.close(fig)


def test_fig10_overlays_plants_with_a_residual_panel_and_verdict_bands(folder):
    fig = figures.build("fig10", folder, ROWS)
    try:
        assert len(fig.axes) == 8  # a main axis and a residual axis per case
        main, res = fig.axes[2], fig.axes[3]  # case b
        assert res.get_title(loc="left").startswith("plant − reference")
        n6 = len(_plants())
        assert len(main.get_lines()) >= 2 + 2 * n6  # 1-DOF AIC/AVIC + every plant's AIC/AVIC on one axis
        labels = [t.get_text() for t in main.get_legend().get_texts()]
        aic = next(s for s in labels if s.startswith("paper AIC max 17.82"))
        assert "deviates on force1d" in aic
        # the band of the deviating claim is red, the reproduced one green
        colours = {tuple(np.round(p.get_facecolor()[:3], 3)) for p in main.patches}
        assert tuple(np.round(plt.matplotlib.colors.to_rgb(fk.VERDICT_COLOR["deviates"]), 3)) in colours
        assert tuple(np.round(plt.matplotlib.colors.to_rgb(fk.VERDICT_COLOR["reproduced"]), 3)) in colours
    finally:
        plt.close(fig)


def test_fig8_legend_explains_nftsmc_rec(folder):
    fig = figures.build("fig8", folder, ROWS)
    try:
        labels = " ".join(t.get_text() for t in fig.axes[0].get_legend().get_texts())
        assert "nftsmc_rec: DOB-NFTSMC with the reciprocal convention" in labels.replace("\n", " ")
    finally:
        plt.close(fig)


def test_fig16_17_draws_the_bound_at_both_signs(folder):
    fig = figures.build("fig16_17", folder, ROWS)
    try:
        ys = sorted(line.get_ydata()[0] for line in fig.axes[2].get_lines() if str(line.get_gid()).startswith("bound"))
        assert ys == [-0.4, 0.4]
    finally:
        plt.close(fig)


def test_profile_plants_are_overlaid_too(folder):
    fig = figures.build("grinding_joint_error", folder, ROWS)
    try:
        labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
        assert "dart@native" in labels
        assert len(fig.axes[1].get_lines()) == len(_plants()) + 1  # zero line + every plant but the reference
    finally:
        plt.close(fig)
