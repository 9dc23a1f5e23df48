"""Specification curves (issue 20 item 5): per claim row, its measured value under every reading that ran.

One figure per claim family, ``DIR/sweep/curves/<family>.png``.  Per (claim, plant) row: the top
panel is the measured value of every distinct computation of the row's job (readings that differ
only in axes the job ignores are one computation), sorted, green where the row is reproduced and
red where not, with the paper's value (line) and band (shaded); values outside the drawn range sit
on its edge as triangles; the literal reading is ringed.  The panel below marks which non-literal
options each computation takes (one line per axis=option that occurs), the multiverse-analysis
specification curve.  matplotlib only.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from core.png import save_png
from paper_repro.registry import load_claims, parse_tolerance
from paper_repro.sweep import tables
from paper_repro.sweep.calset import family
from paper_repro.sweep.holdout import score
from paper_repro.sweep.space import Reading, load_space

__all__ = ["band", "write_curves"]


def band(claim) -> tuple[float, float]:
    op, a = parse_tolerance(claim.tolerance)
    p = claim.paper_value
    return {"rel": lambda: (p - a[0] * abs(p), p + a[0] * abs(p)), "abs": lambda: (p - a[0], p + a[0]),
            "factor": lambda: (p / a[0], p * a[0]), "lt": lambda: (-math.inf, a[0]), "le": lambda: (-math.inf, a[0]),
            "gt": lambda: (a[0], math.inf), "ge": lambda: (a[0], math.inf), "range": lambda: (a[0], a[1]),
            "none": lambda: (math.nan, math.nan)}[op]()


def _panel(ax, axo, claim, pts, lit_rid, space):
    import matplotlib.colors as mc

    pts = sorted(pts, key=lambda t: (math.isnan(t[1]), t[1]))
    x = np.arange(len(pts))
    y = np.array([m for _, m, _, _ in pts])
    ok = np.array([v for _, _, v, _ in pts])
    fin = np.isfinite(y)
    lo, hi = band(claim)
    ref = [v for v in (claim.paper_value, lo, hi) if math.isfinite(v)]
    if fin.any():
        q = np.quantile(y[fin], [0.05, 0.95])
        ylo, yhi = min([q[0]] + ref), max([q[1]] + ref)
    else:
        ylo, yhi = (min(ref), max(ref)) if ref else (0.0, 1.0)
    pad = 0.08 * (yhi - ylo or abs(yhi) or 1.0)
    ylo, yhi = ylo - pad, yhi + pad
    ax.axhspan(max(lo, ylo), min(hi, yhi), color="#1a9850", alpha=0.12, lw=0)
    if math.isfinite(claim.paper_value):
        ax.axhline(claim.paper_value, color="k", lw=0.8)
    yc = np.clip(y, ylo, yhi)
    col = np.where(ok >= 0.5, "#1a9850", "#d7301f")
    inside = fin & (y >= ylo) & (y <= yhi)
    ax.scatter(x[inside], yc[inside], s=5, c=col[inside], lw=0, rasterized=True)
    for sel, mk, yy in ((fin & (y > yhi), "^", yhi), (fin & (y < ylo), "v", ylo)):
        ax.scatter(x[sel], np.full(sel.sum(), yy), s=9, c=col[sel], marker=mk, lw=0, rasterized=True)
    li = [i for i, (rid, _, _, _) in enumerate(pts) if rid == lit_rid]
    for i in li:
        if fin[i]:
            ax.scatter([i], [yc[i]], s=40, facecolors="none", edgecolors="k", lw=0.8)
    ax.set_ylim(ylo, yhi)
    ax.set_xlim(-1, len(pts))
    ax.set_xticks([])
    nnan = int((~fin).sum())
    ax.set_title(f"{claim.claim_id} @{pts[0][3]['_plant']}  ({len(pts)} runs, {int((ok >= 0.5).sum())} reproduce"
                 + (f", {nnan} no value" if nnan else "") + f"; paper {claim.paper_value:g}, {claim.tolerance})",
                 fontsize=6)
    ax.tick_params(labelsize=5)
    # option matrix
    lit = space.literal().as_dict()
    opts = sorted({(k, v) for _, _, _, d in pts for k, v in d.items() if k != "_plant" and lit.get(k) != v})
    idx = {o: i for i, o in enumerate(opts)}
    xs, ys = [], []
    for i, (_, _, _, d) in enumerate(pts):
        for k, v in d.items():
            if (k, v) in idx:
                xs.append(i)
                ys.append(idx[(k, v)])
    axo.scatter(xs, ys, s=2, c="#333333", marker="s", lw=0, rasterized=True)
    axo.set_yticks(range(len(opts)))
    axo.set_yticklabels([f"{k}={v}" for k, v in opts], fontsize=max(2.5, 5 - 0.05 * len(opts)))
    axo.set_ylim(-0.5, max(len(opts), 1) - 0.5)
    axo.invert_yaxis()
    axo.set_xlim(-1, len(pts))
    axo.set_xticks([])
    axo.set_facecolor(mc.to_rgba("#f4f4f4"))


def write_curves(sweep_dir, claims=None, workers: int = 1, only=None) -> list[Path]:
    """One PNG per claim family in ``sweep_dir/curves/``; returns the paths (sorted by family).
    ``workers`` > 1: the families are shared with one more (spawned) process, by panel count; every figure is
    the same file whichever process draws it.  ``only``: draw these families only (that process's share)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt


    d = Path(sweep_dir)
    space = load_space()
    byid = {c.claim_id: c for c in (claims if claims is not None else load_claims())}
    cbr = tables.read(d, "claims_by_reading", keep_default_na=False, dtype={"measured": str})
    rd = pd.read_csv(d / "readings.csv", keep_default_na=False, dtype=str)
    rmap = {row["reading_id"]: Reading.of({a: row.get(a) or space.axis(a).literal for a in space.names})
            for row in rd.to_dict("records")}
    lit_rid = space.literal().rid
    cbr = cbr[[byid.get(c) is not None and byid[c].role == "validate" for c in cbr.claim_id]]
    cbr = cbr.assign(s=score(cbr).values)
    out_dir = d / "curves"
    out_dir.mkdir(exist_ok=True)
    groups = {}
    for (cid, be), g in cbr.groupby(["claim_id", "backend"], sort=True):
        groups.setdefault(family(byid[cid]), []).append((cid, be, g))
    memo = {}

    def proj(rid, job):
        if (rid, job) not in memo:
            r = rmap.get(rid)
            memo[(rid, job)] = None if r is None else space.projection(r, job)
        return memo[(rid, job)]

    lit_proj = {}
    paths = []
    fams = sorted(groups) if only is None else [f for f in sorted(groups) if f in set(only)]
    pending = None
    if workers > 1 and len(fams) > 1:  # the larger families alternate between this process and one other
        mine, theirs, load = [], [], [0, 0]
        for f in sorted(fams, key=lambda f: (-len(groups[f]), f)):
            side = 0 if load[0] <= load[1] else 1
            (mine if side == 0 else theirs).append(f)
            load[side] += len(groups[f])
        import concurrent.futures as cf
        import multiprocessing as mp

        pool = cf.ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("spawn"))
        pending = pool.submit(write_curves, d, claims, 1, theirs)
        fams = sorted(mine)
    for fam in fams:
        rows = groups[fam]
        n = len(rows)
        ncol = 2 if n > 1 else 1
        nrow = math.ceil(n / ncol)
        fig = plt.figure(figsize=(7.5 * ncol, 3.2 * nrow))
        gs = fig.add_gridspec(2 * nrow, ncol, height_ratios=[1.3, 1.0] * nrow, hspace=0.35, wspace=0.35)
        for i, (cid, be, g) in enumerate(rows):
            seen, pts = set(), []
            for rid, job, m, s in zip(g.reading_id, g.job, g.measured, g.s):
                p = proj(rid, job)
                key = p.rid if p is not None else rid
                if job not in lit_proj:
                    lit_proj[job] = proj(lit_rid, job).rid if lit_rid in rmap else ""
                if key in seen:
                    continue
                seen.add(key)
                dd = dict(p.as_dict()) if p is not None else {}
                dd["_plant"] = be
                pts.append((lit_rid if key == lit_proj[job] else rid,
                            float(m) if m not in ("", None) else math.nan, float(s), dd))
            r0, c0 = divmod(i, ncol)
            _panel(fig.add_subplot(gs[2 * r0, c0]), fig.add_subplot(gs[2 * r0 + 1, c0]), byid[cid], pts, lit_rid,
                   space)
        fig.suptitle(f"Specification curves, family {fam}: measured value under every reading run (sorted), "
                     "paper value and band; below: the options each run takes", fontsize=8)
        p = out_dir / f"{fam}.png"
        save_png(fig, p, dpi=60)
        plt.close(fig)
        paths.append(p)
    if pending is not None:
        try:
            paths += pending.result()
        finally:
            pool.shutdown()
    return sorted(paths)
