"""Write claims.csv, cross_sim.csv/.md, run.json and REPORT.md (each atomically)."""
from __future__ import annotations

import csv
import io
import json
import math
import platform
from pathlib import Path

import numpy as np

import backends as _b
from backends.accuracy import report_section
from paper_repro import calibration, removal_report
from paper_repro.audit import audit
from paper_repro.measure import trace_file
from paper_repro.registry import load_claims
from paper_repro.robot_task import report_lines
from paper_repro.scenarios.common import rnn_table
from paper_repro.sweep.reading_section import reading_section  # run --reading: say which reading, under the title
from paper_repro.sweep.report import sweep_section
from paper_repro.verdict import judge

__all__ = ["write_all", "rewrite", "CLAIM_COLUMNS", "headline_counts", "distinct_rows"]

CLAIM_COLUMNS = ("claim_id", "source", "quantity", "backend", "paper_value", "measured", "unit", "tolerance",
                 "verdict", "trace", "signal", "variant", "expected", "kind", "role", "recipe", "note")


def _write(path: Path, text: str) -> None:  # the pipeline's folder swap makes the run's files atomic
    with open(path, "w", newline="") as f:
        f.write(text)


def _csv(rows, cols) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(cols), extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def _num(s, nd=4):
    try:
        v = float(s)
    except (TypeError, ValueError):
        return s or ""
    if math.isinf(v) or math.isnan(v):
        return str(v)
    return f"{v:.{nd}g}"


_CAL_ROLES = ("calibrate", "calibrate-derived")
_VERDICTS = ("reproduced", "deviates", "not-simulable")


FIGURE_FILES = (
    ("fig3", "Fig. 3, switching-function curves"),
    ("fig5", "Fig. 5, activation-function characteristic curve of (61) from the network parameters in use"),
    ("fig5_impedance_sweep", "impedance step responses over k and b (the text's stiffness/damping statement "
     "beside Fig. 5; not the paper's Fig. 5)"),
    ("fig7", "Fig. 7, sliding-surface convergence"),
    ("fig8", "Fig. 8, joint tracking errors of every controller"),
    ("fig9", "Fig. 9, joint torques of every controller"),
    ("fig10", "Fig. 10a-d, force tracking of AIC and AVIC"),
    ("fig15", "Fig. 15, grinding contact force"),
    ("fig16_17", "Figs. 16-17, joint angles and tracking errors during grinding"),
    ("grinding_joint_error", "joint tracking error during grinding: the text cites it as Fig. 18, while the "
     "paper's Fig. 17 caption is 'Position tracking error performance diagram' and Fig. 18's is "
     "'Comparative diagram of wheel spoke grinding experiments'"),
)
NO_COUNTERPART = (
    ("Fig. 1", "hybrid force/position control block diagram (a diagram: nothing to simulate)"),
    ("Fig. 2", "position tracking control flowchart (a diagram)"),
    ("Fig. 4", "spring-damper contact model (a diagram; the model is eq. (38), used by every plant)"),
    ("Fig. 6", "recurrent network structure (a diagram; the network is core.force's RNN)"),
    ("Figs. 11-14", "photographs of the platform, the tool and sensor, the wheel spoke and the teaching "
     "software (nothing to simulate)"),
)


def distinct_rows(rows) -> list[dict]:
    """Primary validation rows, with calibration rows and the suite's own sanity checks (``source``
    starting with ``ours``) left out, and a claim whose 6-DOF rows are
    identical on every plant (same measured value and verdict, as the analytic-contact runs are
    by construction) counted once, as backend ``"all 6-DOF"``."""
    six = set(_b.registered())
    prim = [r for r in rows if r["variant"] in ("primary", "") and r["role"] not in _CAL_ROLES
            and not r.get("source", "").lower().startswith("ours")]  # the suite's own sanity checks
    out, by_claim = [], {}
    for r in prim:
        if r["backend"] in six:
            by_claim.setdefault(r["claim_id"], []).append(r)
        else:
            out.append(r)
    for rs in by_claim.values():
        if len(rs) > 1 and len({(r["measured"], r["verdict"]) for r in rs}) == 1:
            out.append({**rs[0], "backend": "all 6-DOF"})
        else:
            out.extend(rs)
    return out


def headline_counts(rows) -> dict:
    """Verdict counts over :func:`distinct_rows` (no calibration rows; identical plants once)."""
    counts = {v: 0 for v in _VERDICTS}
    for r in distinct_rows(rows):
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    return counts


CROSS_COLUMNS = ("scenario", "controller", "metric", "variant", "profile", "dt", "reference",
                 "max_abs_delta_vs_reference", "min", "max", "spread", "rel_spread", "verdicts", "engine_sensitive")


def _trace_dt(out, trace, cache) -> str:
    """The step of a trace's ``t`` column (every 6-DOF scenario logs every plant step), as text."""
    if out is None or trace in cache:
        return cache.get(trace, "")
    import pandas as pd

    p = Path(out) / "traces" / trace_file(trace)
    dt = ""
    try:
        t = (pd.read_parquet(p, columns=["t"]) if p.suffix == ".parquet" else pd.read_csv(p, usecols=["t"]))["t"]
        if len(t) > 1:
            dt = f"{float(np.median(np.diff(t.to_numpy()))):.6g}"
    except (OSError, ValueError, KeyError):
        dt = ""
    cache[trace] = dt
    return dt


def cross_sim(results, out=None, claims=None) -> list[dict]:
    """One row per scenario x controller x metric x variant x engine profile over the 6-DOF plants.

    ``profile`` is the engine profile (``ENGINE@PROFILE`` plants; bare names are ``normalised``) and
    ``dt`` the trace's step.  ``min``/``max`` is the band across the engines.  Under ``normalised``
    with a reference-plant value, the engines' values are one column, ``max_abs_delta_vs_reference``
    (the per-engine columns stay empty: they equal the reference by construction up to that number);
    otherwise (native contact variant, native/defaults profiles) every engine has its column.
    ``engine_sensitive`` is True when a claim's verdict differs between the engines of the row."""
    six = set(_b.registered())
    by_id = {c.claim_id: c for c in (load_claims() if claims is None else claims)}
    groups: dict = {}
    dts: dict = {}
    cache: dict = {}
    for res in results:
        for r in res["rows"]:
            m = r["m"]
            eng, _, prof = m.backend.partition("@")
            if eng not in six:
                continue
            key = (m.scenario, m.controller, m.claim_id or m.label, m.variant, prof or "normalised")
            groups.setdefault(key, {})[eng] = r["value"]
            d = _trace_dt(out, m.trace, cache)
            if d:
                dts.setdefault(key, set()).add(d)
    out_rows = []
    for key, vals in sorted(groups.items(), key=lambda kv: tuple(str(x) for x in kv[0])):
        sc, ctl, metric, var, prof = key
        fin = [v for v in vals.values() if math.isfinite(v)]
        row = {"scenario": sc, "controller": ctl, "metric": metric, "variant": var, "profile": prof,
               "dt": ";".join(sorted(dts.get(key, ())))}
        ref = vals.get("reference")
        collapsed = prof == "normalised" and ref is not None
        if collapsed:
            row["reference"] = repr(ref)
            d = [abs(v - ref) for b, v in vals.items() if b != "reference"]
            row["max_abs_delta_vs_reference"] = repr(max(d)) if d else ""
        else:
            for b, v in vals.items():
                row[b] = repr(v)
        if len(fin) == len(vals) and fin:
            lo, hi = min(fin), max(fin)
            row["min"], row["max"], row["spread"] = repr(lo), repr(hi), repr(hi - lo)
            mean = float(np.mean(np.abs(fin)))
            row["rel_spread"] = repr((hi - lo) / mean) if mean > 0 else "0.0"
        else:
            row["spread"] = row["rel_spread"] = "inf/nan"
        c = by_id.get(metric)
        if c is not None:
            verdicts = {b: judge(c, v) for b, v in vals.items()}
            row["verdicts"] = ";".join(f"{b}={verdicts[b]}" for b in vals)
            row["engine_sensitive"] = len(set(verdicts.values())) > 1
        out_rows.append(row)
    return out_rows


def _versions() -> dict:
    v = {"python": platform.python_version()}
    for name in _b.available():
        v.update(_b.versions(name))
    import numba
    import numpy
    import torch

    v.update({"numpy": numpy.__version__, "numba": numba.__version__, "torch": torch.__version__})
    return v


def write_all(out: Path, rows, results, cal, wall, jobs) -> dict:
    out = Path(out)
    _write(out / "claims.csv", _csv(rows, CLAIM_COLUMNS))
    cs = cross_sim(results, out)
    engines = [b for b in _b.registered() if b != "reference" and any(b in r for r in cs)]
    cols = [*CROSS_COLUMNS[:7], *engines, *CROSS_COLUMNS[7:]]
    _write(out / "cross_sim.csv", _csv(cs, cols))
    mdcols = [c for c in cols if c != "verdicts"]
    md = ["# Cross-simulator table", "", "Each scenario x controller x metric x engine profile on the 6-DOF plants. "
          "Under the normalised profile every engine reproduces the reference plant up to "
          "`max_abs_delta_vs_reference` (one column instead of four equal ones); the native-contact variant and the "
          "native/defaults profiles (`python -m paper_repro profiles`) list each engine. min/max/spread: across the "
          "engines of the row; rel_spread = spread / mean |value|; engine_sensitive: the claim's verdict differs "
          "between them; dt: the trace's step (s).", "",
          "| " + " | ".join(mdcols) + " |", "|" + "---|" * len(mdcols)]
    for r in cs:
        md.append("| " + " | ".join(_num(r.get(c, "")) if c not in mdcols[:5] else str(r.get(c, ""))
                                    for c in mdcols) + " |")
    _write(out / "cross_sim.md", "\n".join(md) + "\n")
    choices, errors, secs, unmeasured = {}, [], {}, {}
    for res in results:
        choices.update(res["info"].get("choices", {}))
        if res["info"].get("not_measured"):  # claims a job says it could not measure, with the reason
            unmeasured["/".join(res["job"])] = dict(res["info"]["not_measured"])
        if res["error"]:
            errors.append(("/".join(res["job"]), res["error"]))
        secs["/".join(res["job"])] = round(res["seconds"], 2)
    run = {"wall_seconds": wall, "jobs": jobs, "job_seconds": secs, "choices": choices,
           "errors": [e[0] for e in errors], "versions": _versions(),
           "n_clipped_fig7": next((r["info"]["n_clipped"] for r in results if "n_clipped" in r["info"]), None),
           "removal": removal_report.summary(out)}
    if unmeasured:
        run["not_measured"] = unmeasured
    _write(out / "run.json", json.dumps(run, indent=2, sort_keys=True) + "\n")
    _write(out / "REPORT.md", _with_sweep(render(rows, run, cal), out))
    counts = headline_counts(rows)
    unexpected = [r for r in rows if r["expected"] == "reproduced" and r["verdict"] != "reproduced"]
    return {"counts": counts, "errors": errors, "unexpected": unexpected}


def rewrite(out: Path) -> None:
    out = Path(out)
    with open(out / "claims.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    with open(out / "run.json") as f:
        run = json.load(f)
    _write(out / "REPORT.md", _with_sweep(render(rows, run, calibration.load()), out))


def _engine_sections(out: Path) -> str:
    """The engine-profile table (``profiles.csv``) and speed-accuracy study (``accuracy.csv``) sections, when
    ``out`` holds them (``python -m paper_repro profiles --out OUT``, ``python -m backends.accuracy --out OUT``)."""
    out = Path(out)
    L = []
    if (out / "profiles.md").is_file():
        L.append("\n" + (out / "profiles.md").read_text())
    if (out / "accuracy.csv").is_file():
        L.append("\n" + report_section(out / "accuracy.csv"))
    return "".join(L)


def _with_sweep(text: str, out: Path) -> str:
    """REPORT.md with the sweep's headline section placed right after the run's headline (and the engine
    sections before the per-claim table)."""
    note = reading_section(out)
    text = text.replace("\n", "\n\n" + note, 1) if note else text
    eng = _engine_sections(out)
    key = "\n## Every claim row"
    if eng:
        text = text[:text.index(key)] + eng + text[text.index(key):] if key in text else text + eng
    sec = _sweep_section(out)
    key = "\n## Verdicts per plant"
    if not sec:
        return text
    if key in text:
        i = text.index(key)
        return text[:i] + sec + text[i:]
    return text + sec


def _sweep_section(out: Path) -> str:
    """The reconstruction sweep's section (issue 8) when ``out/sweep/`` holds a sweep, else ''.

    ``python -m paper_repro run`` replaces its folder whole, so the committed results are made by
    ``run``, then ``sweep --out results``, then ``report`` (which appends this section)."""
    if not (Path(out) / "sweep" / "robust.csv").is_file():
        return ""
    return "\n" + sweep_section(out)


def _flag(consistent) -> str:
    return "n/a" if consistent is None else ("yes" if consistent else "NO")


def render(rows, run, cal) -> str:
    L = ["# Reproduction report: Wei et al. 2026, Sci Rep 16:4190", "",
         f"Generated by `python -m paper_repro run --jobs {run['jobs']}`; wall time **{run['wall_seconds']:.1f} s**.",
         "Every row of `claims.csv` names the trace CSV and column(s) it was computed from, and the recipe "
         "(core.metrics function + arguments) that recomputes it.", ""]
    if run.get("robot"):  # a --robot run: which robot, how to read its verdicts (paper_repro/robot_task.py)
        L += report_lines(run)
    hc = headline_counts(rows)
    L += ["## Headline", "",
          f"Distinct validation results: **{hc['reproduced']} reproduced**, {hc['deviates']} deviate, "
          f"{hc['not-simulable']} not simulable. Calibration rows are not counted; a claim whose rows are identical on "
          "every 6-DOF plant (same value and verdict, as the shared analytic contact makes them) counts once.", ""]
    prim = [r for r in rows if r["variant"] in ("primary", "") and r["role"] not in _CAL_ROLES
            and not r.get("source", "").lower().startswith("ours")]  # the suite's own sanity checks
    backs = sorted({r["backend"] for r in prim})
    L += ["## Verdicts per plant (primary variant, calibration rows excluded)", "",
          "| plant | reproduced | deviates | not-simulable |", "|---|---|---|---|"]
    for b in backs:
        rb = [r for r in prim if r["backend"] == b]
        L.append(f"| {b} | " + " | ".join(str(sum(r['verdict'] == v for r in rb))
                                          for v in ("reproduced", "deviates", "not-simulable")) + " |")
    L += ["", "Plants: `model` = closed forms / double integrator; `force1d` = the 1-DOF normal-direction force "
          "plant (backends/reference/force1d.py); the others are the 6-DOF plants (same controller code).", ""]
    varis = sorted({r["variant"] for r in rows if r["variant"] not in ("primary", "")})
    if varis:
        L += ["## Variants (gain convention, step vs ramp)", "", "| variant | plant | reproduced | deviates |",
              "|---|---|---|---|"]
        for v in ["primary", *varis]:
            for b in backs:
                rv = [r for r in rows if r["variant"] == v and r["backend"] == b and r["role"] == "validate"]
                if rv and (v != "primary" or b in ("force1d", "reference")):
                    L.append(f"| {v} | {b} | {sum(r['verdict'] == 'reproduced' for r in rv)} | "
                             f"{sum(r['verdict'] == 'deviates' for r in rv)} |")
        L += ["", "Counts over validation claims only. Primary = what the paper literally says (Gamma = P^-1 in (57), "
              "ideal steps in Fig. 10, literal K1/K2 multipliers in (13)).", ""]
    L += ["## Calibration split", "", "Calibrated on (and only on): " + ", ".join(f"`{k}` = {v}" for k, v in
                                                                               cal["subset"].items()) + ".",
          f"Objective: {cal['objective_definition']}; exhaustive grid {cal['grid']}; fixed {cal['fixed']}. "
          f"Recompute: `{cal['command']}`.", "",
          "| convention | b | k | x_e0 | k_e0 | objective | max [N] | settling [s] |",
          "|---|---|---|---|---|---|---|---|"]
    for conv, c in cal["conventions"].items():
        L.append(f"| {conv} | {c['b']} | {c['k']} | {c['x_e0']} | {c.get('k_e0', 3000.0)} | {c['objective']:.4g} | "
                 f"{c['max']:.4g} | "
                 f"{c['settling']:.4g} |")
    for conv, why in cal.get("stale", {}).items():
        L.append(f"| {conv} | **STALE** | | | | recomputed {why['recomputed_objective']:.4g} | "
                 f"{why['recomputed_max']:.4g} | {why['recomputed_settling']:.4g} |")
    if cal.get("stale"):
        L += ["", "**The calibration file is stale**: the stored objective does not match the one recomputed at the "
              "stored point (or the point is off the grid); run `python -m paper_repro calibrate`."]
    cal_ids = sorted({r["claim_id"] for r in rows if r["role"].startswith("calibrate")})
    L += ["", f"Calibration claims (never used to validate): {', '.join(cal_ids)}. Every other simulable claim "
          "validates. Not calibrated (a-priori defaults): NFTSMC m = n = 5, h = kappa = 0.5, phi = 0.01; DOB Y = 20 I; "
          "SMC c = 5; the network (Table 1).", ""]
    L += ["## Table 1 (lost in the paper): the network parameters we use (ours)", "", "| parameter | value |",
          "|---|---|"]
    for k, v in rnn_table(cal).items():
        L.append(f"| {k} | {v} |")
    L += ["", "## Audit of the paper's own numbers", "", "| item | statements | computed | consistent | comment |",
          "|---|---|---|---|---|"]
    for a in audit():
        L.append(f"| {a['item']} | {a['statements']} | {a['computed']} | {_flag(a['consistent'])} | "
                 f"{a['comment']} |")
    L += ["", "## Scenario choices", ""]
    for k, v in sorted(run["choices"].items()):
        L.append(f"- **{k}**: {v}")
    if run.get("n_clipped_fig7"):
        L.append(f"- Fig. 7 clipped singular evaluations: {run['n_clipped_fig7']}")
    L += ["", "## Every claim row", "", "| claim | plant | variant | paper | measured | tol | verdict | expected | "
          "trace:signal |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        tr = f"[{r['trace']}]({r['trace']}):`{r['signal'][:40]}`" if r["trace"] else ""
        L.append(f"| {r['claim_id']} | {r['backend']} | {r['variant']} | {_num(r['paper_value'])} {r['unit']} | "
                 f"{_num(r['measured'])} | {r['tolerance']} | **{r['verdict']}** | {r['expected']} | {tr} |")
    notes = {r["claim_id"]: r["note"] for r in rows if r["note"]}
    if notes:
        L += ["", "## Causes and notes", ""]
        for k, v in notes.items():
            L.append(f"- `{k}`: {v}")
    L += removal_report.report_lines(run.get("removal", []))
    L += ["", "## Figures", ""]
    figdir = Path("figures")
    for name, what in FIGURE_FILES:
        L.append(f"- [{name}]({figdir / (name + '.png')}): {what}")
    L += ["", "Paper figures without a simulated counterpart:", ""]
    L += [f"- {fig}: {why}" for fig, why in NO_COUNTERPART]
    L += ["", "## Versions", "", ", ".join(f"{k} {v}" for k, v in sorted(run["versions"].items())),
          "", "Job times (s): " + ", ".join(f"{k} {v}" for k, v in sorted(run["job_seconds"].items()))]
    if run["errors"]:
        L += ["", "## ERRORS", "", *[f"- {e}" for e in run["errors"]]]
    return "\n".join(L) + "\n"
