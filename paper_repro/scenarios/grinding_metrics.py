"""Derived signals and the issue-15 claim recipes of the grinding experiment (Figs. 15-18).

Derived signals (computed from the 1 kHz closed-loop log, then stored at the long traces' rate):

* ``dev_mm``: the tool's deviation from the desired path [mm],
  ``|p_tool(t) - (p_d(t) + (f_d / k_e) n(t))|``: ``p_tool`` by Pinocchio FK of the logged joints,
  ``p_d`` the desired path point at the same time (``paper_repro.removal.path_frame``), and the
  reference point sits at the penetration ``f_d / k_e`` along the inward normal ``n``, where the
  contact force equals f_d (the point the hybrid controller's desired path and force together
  demand).  It contains the tangential (along-path), lateral and normal deviations.
* ``f_true_n``: the TRUE normal contact force (noise-free, as the plant applies it) [N].

Thresholds (declared before any verdict was looked at; the derivations are in the claims rows):

* ``dev_rel_mm``: the distance between the tool in the disturbed run and in an UNDISTURBED run
  of the same controller (same path, same sensor-noise seed, so the same noise sequence) at the
  same time [mm]: the deviation the disturbance caused, without the path-dependent steady
  tracking error both runs share.
* path recovery: ``dev_rel_mm`` back within the arm's stated position repeatability (+-0.05 mm:
  "position repeatability better than +-0.05 mm": two tool paths closer than that are the same
  path for this arm) and staying there until the next event; "rapidly": within the shorter of
  the paper's two disturbance durations (1.5 s).  A first recipe put the 0.05 mm band on
  ``dev_mm`` itself; the simulated arm's undisturbed deviation is already 0.03-0.17 mm
  (along-path lag included), so that band measured steady tracking, not recovery (still printed,
  unnamed);
* vibration: RMS of the true normal force above ``F_VIB`` = 10 Hz over the disturbance windows
  plus their 1 s recovery, against the F/T sensor's stated resolution 0.05 N (an oscillation
  below the resolution is one the sensor, and the paper's Fig. 15, cannot show).
"""
from __future__ import annotations

import numpy as np

from paper_repro.removal import path_frame, tool_positions

__all__ = ["derived", "REPEATABILITY_MM", "F_VIB", "SENSOR_RESOLUTION", "measure_issue15"]

REPEATABILITY_MM = 0.05  # "position repeatability better than +-0.05 mm"
SENSOR_RESOLUTION = 0.05  # N, "resolution of 0.05 N"
F_VIB = 10.0  # Hz: above the force/position responses to the disturbance steps (settling 0.1-1 s)
RECOVERY_BOUND = 1.5  # s: the shorter disturbance duration ("lasting 2 s and 1.5 s respectively")


def derived(df, tk, model, k_e: float, df_undisturbed=None) -> dict:
    """``dev_mm``, ``f_true_n`` (and ``dev_rel_mm`` against ``df_undisturbed``) of one run, at the log's rate."""
    t = df["t"].to_numpy()
    q = df[[f"q{j + 1}" for j in range(model.dof)]].to_numpy()
    p_tool = tool_positions(model, q)
    p_d, _, _, n = path_frame(tk, t)
    f_d = df["f_d"].to_numpy()
    ref = p_d + (f_d / k_e)[:, None] * n
    dev = np.linalg.norm(p_tool - ref, axis=1) * 1e3
    f_true = np.sum(df[["fx_true", "fy_true", "fz_true"]].to_numpy() * n, axis=1)
    out = {"dev_mm": dev, "f_true_n": f_true}
    if df_undisturbed is not None:
        q_u = df_undisturbed[[f"q{j + 1}" for j in range(model.dof)]].to_numpy()
        if q_u.shape != q.shape:
            raise ValueError(f"undisturbed run has {q_u.shape[0]} samples, the disturbed one {q.shape[0]}")
        out["dev_rel_mm"] = np.linalg.norm(p_tool - tool_positions(model, q_u), axis=1) * 1e3
    return out


def measure_issue15(r, backend, *, tr_ctl, tr_avic, tr_var, dom, windows, d_ends, variants=True,
                    variant="spline_bulge", curved=True):
    """The issue-15 grinding claims: smoother than AIC, no vibration, path recovery, curved face, PID baseline.

    ``dom``: the claims' domain kwargs (t0, t1, exclude); ``windows``: the disturbance windows
    with their recovery ([a, b) pairs); ``d_ends``: ((end of disturbance, next event), ...) from the
    logged disturbance (``paper_repro.windows.recoveries``);
    ``variants``: also the other path's variant rows (its runs are in ``tr_var``), named ``variant``."""
    sc = "grinding"
    r.measure("fig15.avic.smoother_than_aic", backend, tr_ctl, ("f_n_aic", "f_n_avic"), "half_p2p_domain",
              combine="diff", scenario=sc, controller="avic", label="AIC - AVIC fluctuation [N]", **dom)
    for k in ("basic", "aic", "avic", "pid"):
        r.measure(None, backend, tr_ctl, f"f_n_{k}", "half_p2p_domain", scenario=sc, controller=k,
                  label="fluctuation over the claims' domain [N]", **dom)
    vib = dict(f_c=F_VIB, windows=[list(w) for w in windows])
    r.measure("experiment.no_vibration", backend, tr_avic, "f_true_n", "highpass_rms", scenario=sc,
              controller="avic", label=f"RMS of true f_n above {F_VIB:g} Hz in the disturbance windows [N]", **vib)
    quiet = []
    a = dom["t0"]
    for lo, hi in sorted(dom["exclude"]):
        if lo > a:
            quiet.append([a, lo])
        a = max(a, hi)
    if a < dom["t1"]:
        quiet.append([a, dom["t1"]])
    r.measure(None, backend, tr_avic, "f_true_n", "highpass_rms", scenario=sc, controller="avic",
              label=f"RMS of true f_n above {F_VIB:g} Hz outside the disturbances [N] (undisturbed level)",
              f_c=F_VIB, windows=quiet)
    for cid, (te, tn) in zip(("fig15.avic.recovery_1", "fig15.avic.recovery_2"), d_ends):
        r.measure(cid, backend, tr_avic, "dev_rel_mm", "settling_time", scenario=sc, controller="avic",
                  label=cid.split(".")[-1] + " back within 0.05 mm of the undisturbed path [s]", target=0.0,
                  band=REPEATABILITY_MM, band_ref=1.0, t_event=te, t1=tn)
        r.measure(None, backend, tr_avic, "dev_mm", "settling_time", scenario=sc, controller="avic",
                  label=cid.split(".")[-1] + " path deviation within the 0.05 mm repeatability [s]", target=0.0,
                  band=REPEATABILITY_MM, band_ref=1.0, t_event=te, t1=tn)
        r.measure(None, backend, tr_avic, "f_n", "settling_time", scenario=sc, controller="avic",
                  label=cid.split(".")[-1] + " force within +-1 N [s] (the earlier recipe)", target=25.0,
                  t_event=te, band=1.0 / 25.0, t1=tn)
    r.measure(None, backend, tr_avic, "dev_mm", "peak_abs_domain", scenario=sc, controller="avic",
              label="max path deviation outside the disturbances [mm]", **dom)
    r.measure(None, backend, tr_avic, "dev_rel_mm", "peak_abs_domain", scenario=sc, controller="avic",
              label="max distance to the undisturbed run's tool outside the disturbances [mm]", **dom)
    if curved:  # not under native contact (planes only): the row is absent there, and r.info says why
        r.measure("experiment.curved_constant_force", backend, tr_var, ("f_n_avic", "f_n_curved"),
                  "half_p2p_domain", combine="max", scenario=sc, controller="avic",
                  label="max(inclined, curved) fluctuation of f_n over the claims' domain [N]", **dom)
        r.measure(None, backend, tr_var, "f_n_curved", "mean_abs_dev_domain", scenario=sc, controller="avic",
                  label="curved face: mean |f_n - f_d| [N]", target=25.0, **dom)
    else:
        r.info["not_measured"] = {"experiment.curved_constant_force": "the curved-face run needs analytic contact: "
                                  "native contact supports planes only (docs/BACKENDS.md)"}
    r.measure("experiment.pid_improvement", backend, tr_ctl, ("erms_avic", "erms_pid"), "rms_domain",
              combine="improve_pct", scenario=sc, controller="avic", label="100 (1 - RMS_e NFTSMC / RMS_e PID) [%]",
              **dom)
    for k in ("avic", "pid"):
        r.measure(None, backend, tr_ctl, f"erms_{k}", "rms_domain", scenario=sc, controller=k,
                  label="RMS joint error over the claims' domain [deg]", **dom)
    if not variants:
        return
    # the other path (the earlier primary, grinding_path option spline_bulge) as a variant
    r.measure("abstract.tracking_error", backend, tr_var, "emax_bulge", "peak_abs_domain", scenario=sc,
              controller="avic", variant=variant, **dom)
    r.measure("abstract.force_error", backend, tr_var, "f_n_bulge", "mean_abs_dev_domain", scenario=sc,
              controller="avic", variant=variant, target=25.0, **dom)
