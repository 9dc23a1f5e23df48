"""Fig. 7: TSMC, NTSMC, FTSMC, NFTSMC surfaces on the double integrator from e(0) = 1.

Paper values gamma1 = 3, gamma2 = 1.5, K1 = 6, K2 = 5, h = 0.1 (reaching exponent);
m = n = 1 (ours); FTSMC alpha = 0.2 (ours); RK4 at 2 ms, 12 s.  Both gain conventions
(literal multipliers and the reciprocal reading, docs/EQUATIONS.md (13)) are run; the
literal one is primary.

``abstract.no_singularity`` ("without singularity issues") is checked where a singular law fails:
a probe started on the singular line of TSMC/FTSMC, e(0) = 0 with ed(0) = 1 (their equivalent control
``-beta r |e|^(r-1) ed`` is infinite there and is clipped at 1e3, counted in ``n_clipped``), over
``T_PROBE``; the claim is max |u| of the NFTSMC law on that probe < 1e3, which TSMC and FTSMC fail
(their max |u| is recorded beside it).  On the Fig. 7 run itself (started at rest) no law reaches the
clip, so a check there could not fail.
"""
from __future__ import annotations

import pandas as pd

from core.params import NFTSMCParams
from core.position.surfaces import KINDS, simulate_surface
from paper_repro import figures_paper as fp
from paper_repro.scenarios.common import Result
from paper_repro.scenarios.suite import SUITE, Outputs, SweepJob, Trace

FIGURES = ("fig7",)
CLAIMS = ("fig7.nftsmc.fastest", "fig7.nftsmc.steepest", "abstract.no_singularity")
T, DT, TOL = 12.0, 2e-3, 1e-3
T_PROBE, E0_PROBE, ED0_PROBE = 2.0, 0.0, 1.0  # the singular-line probe of abstract.no_singularity


def jobs(backends6):
    return [("model", "fig7")]


@SUITE.add(figures={"fig7": fp.fig7}, jobs=jobs, claims=CLAIMS, cost=4.0,
           sweep={"fig7/model": SweepJob("model", "fig7")},
           outputs=Outputs(traces=(Trace("fig7_surfaces_literal", every=10),
                                   Trace("fig7_surfaces_reciprocal", every=2), "fig7_singular_probe_literal",
                                   "fig7_singular_probe_reciprocal"),
                           figures=("fig7",)))
def run(backend, part, ctx) -> Result:
    r = Result()
    for conv, variant in (("literal", "primary"), ("reciprocal", "reciprocal")):
        p = NFTSMCParams.paper_fig7(convention=conv)
        sims = {k: simulate_surface(k, p, T=T, dt=DT, tol=TOL) for k in KINDS}
        df = pd.DataFrame({"t": sims["nftsmc"]["t"]})
        for k, s in sims.items():
            df[f"e_{k}"] = s["e"]
            df[f"u_{k}"] = s["u"]
        tr = r.add_trace(f"fig7_surfaces_{conv}", df)
        order = ("e_nftsmc", "e_tsmc", "e_ntsmc", "e_ftsmc")
        r.measure("fig7.nftsmc.fastest", "model", tr, order, "time_to_reach", combine="margin", scenario="fig7",
                  variant=variant, threshold=TOL)
        r.measure("fig7.nftsmc.steepest", "model", tr, order, "max_abs_error", combine="margin", scenario="fig7",
                  variant=variant, t0=0.999, t1=1.001)
        probe = {k: simulate_surface(k, p, e0=E0_PROBE, ed0=ED0_PROBE, T=T_PROBE, dt=DT, tol=TOL) for k in KINDS}
        dfp = pd.DataFrame({"t": probe["nftsmc"]["t"], **{f"u_{k}": s["u"] for k, s in probe.items()}})
        trp = r.add_trace(f"fig7_singular_probe_{conv}", dfp)
        r.measure("abstract.no_singularity", "model", trp, "u_nftsmc", "max_abs_error", scenario="fig7",
                  variant=variant)
        for k in KINDS:
            r.measure(None, "model", trp, f"u_{k}", "max_abs_error", scenario="fig7", controller=k,
                      label="max |u| from e = 0, ed = 1 (singular line)", variant=variant)
        r.info.setdefault("n_clipped_probe", {})[conv] = {k: s["n_clipped"] for k, s in probe.items()}
        for k in KINDS:
            r.measure(None, "model", tr, f"e_{k}", "time_to_reach", scenario="fig7", controller=k,
                      label="t(|e|<1e-3) [s]", variant=variant, threshold=TOL)
        r.info.setdefault("n_clipped", {})[conv] = {k: s["n_clipped"] for k, s in sims.items()}
    r.info["choices"] = {"fig7": "double integrator e''=u, e(0)=1, m=n=1 (ours), FTSMC alpha=0.2 (ours), RK4 2 ms; "
                                 "singular TSMC/FTSMC equivalent control clipped at 1e3; literal gains primary, "
                                 "reciprocal reading as variant"}
    return r
