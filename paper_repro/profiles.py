"""Engine profiles in the reproduction: ``run --profile`` and ``python -m paper_repro profiles --out DIR``.

A plant under a profile is named ``ENGINE@PROFILE`` (``mujoco@native``; ``backends.make`` understands
the name).  ``normalised`` is the bare engine name, so a run without ``--profile`` is unchanged.  The
reference plant (Pinocchio ABA) has one profile, ``normalised``: under ``native`` or ``defaults`` it
is left out, and the command says so.

``profiles --out DIR`` runs the 6-DOF scenarios (Fig. 8-9 tracking, the Fig. 10 press and the
grinding run, plus the Fig. 10 1-DOF jobs the Fig. 10 scenario always plans) on every installed
engine under every profile into ``DIR/profiles/`` (a complete results folder of its own: claims,
traces, cross_sim.csv with ``profile`` and ``dt`` columns, REPORT.md), then writes the profile table
``DIR/profiles.csv`` / ``DIR/profiles.md``.  When ``DIR`` is a results folder (``run`` wrote it), its
rows are the ``normalised`` profile and are not run again (``--rerun`` runs them in ``DIR/profiles/`` too).
The table has per claim and variant the min-max band across engines x
profiles (the model-form uncertainty), the verdict counts and ``engine_sensitive`` (the verdict
differs between engines or profiles).  ``python -m paper_repro report --out DIR`` adds its section
to REPORT.md.  ``run`` replaces its folder whole, so run ``profiles`` after it.
"""
from __future__ import annotations

import csv
import io
import json
import math
import sys
from pathlib import Path

import backends
from backends._profiles import PROFILES, SEP, UnknownProfile, check, plant_name
from core.errors import HfpcError
from paper_repro import _cli_checks as chk
from paper_repro._cli_checks import positive_jobs

__all__ = ["add_parser", "parse_profiles", "expand", "profile_table", "write_table", "section", "main_profiles",
           "PROFILE_FIGURES", "TABLE_COLUMNS"]

PROFILE_FIGURES = ("fig8", "fig10", "fig15")  # the scenarios that run on the 6-DOF plants
TABLE_COLUMNS = ("claim_id", "variant", "paper_value", "unit", "dt", "n_runs", "min", "max", "band", "rel_band",
                 "engine_sensitive", "verdicts", *[f"{p}_{k}" for p in PROFILES for k in ("min", "max", "verdicts")],
                 "normalised_max_abs_delta_vs_reference", "deviates_on", "values", "failed_jobs")


def parse_profiles(text) -> list[str]:
    """``"native,defaults"`` (or a list of such strings) -> the profile names; an unknown one is an
    ``UnknownProfile`` error with a "did you mean" hint."""
    items = [text] if isinstance(text, str) else list(text or [])
    out: list[str] = []
    for item in items:
        for p in (x.strip() for x in str(item).split(",")):
            if p and check(p) not in out:
                out.append(p)
    if not out:
        raise UnknownProfile("--profile", text, "one or more of " + ", ".join(PROFILES) + " (comma-separated)")
    return out


def expand(engines, profiles) -> tuple[list[str] | None, list[str]]:
    """(plant names to run, notes).  ``engines`` None = every installed plant.

    ``profiles == ["normalised"]`` (or None) returns ``engines`` unchanged (the default run)."""
    if not profiles or list(profiles) == ["normalised"]:
        return engines, []
    names, notes = [], []
    for p in profiles:
        for e in engines or backends.available():
            if p != "normalised" and e == "reference":
                note = (f"the reference plant has one profile (normalised: Pinocchio ABA, semi-implicit Euler); "
                        f"it is not run under {p!r}")
                if note not in notes:
                    notes.append(note)
                continue
            n = plant_name(e, p)
            if n not in names:
                names.append(n)
    return names, notes


def _split(backend: str) -> tuple[str, str]:
    eng, _, prof = backend.partition(SEP)
    return eng, prof or "normalised"


def _f(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def profile_table(rows, cross=None, errors=()) -> list[dict]:
    """Per (claim, variant) over the 6-DOF plants x profiles of claims.csv rows (see module doc)."""
    six = set(backends.registered())
    groups: dict = {}
    for r in rows:
        eng, prof = _split(r["backend"])
        if eng not in six or r.get("role", "") in ("calibrate", "calibrate-derived"):
            continue
        groups.setdefault((r["claim_id"], r["variant"]), []).append((eng, prof, r))
    dts: dict = {}
    for c in cross or ():
        if c.get("metric") and c.get("dt"):
            dts.setdefault((c["metric"], c["variant"]), set()).add(c["dt"])
    failed = ";".join(sorted(errors))
    out = []
    for (cid, var), rs in sorted(groups.items()):
        vals = [_f(r["measured"]) for _, _, r in rs]
        fin = [v for v in vals if math.isfinite(v)]
        lo, hi = (min(fin), max(fin)) if fin else (math.nan, math.nan)
        mean = sum(abs(v) for v in fin) / len(fin) if fin else math.nan
        verdicts = sorted({r["verdict"] for _, _, r in rs})
        row = {"claim_id": cid, "variant": var, "paper_value": rs[0][2]["paper_value"], "unit": rs[0][2]["unit"],
               "dt": ";".join(sorted(dts.get((cid, var), ()))), "n_runs": len(rs), "min": repr(lo), "max": repr(hi),
               "band": repr(hi - lo), "rel_band": repr((hi - lo) / mean) if mean and math.isfinite(mean) else "",
               "engine_sensitive": len(verdicts) > 1, "verdicts": _counts(r["verdict"] for _, _, r in rs),
               "values": ";".join(f"{e}/{p}={r['measured']}" for e, p, r in rs), "failed_jobs": failed,
               "deviates_on": ";".join(f"{e}/{p}" for e, p, r in rs if r["verdict"] == "deviates")}
        for p in PROFILES:
            sub = [(e, r) for e, pp, r in rs if pp == p]
            pv = [_f(r["measured"]) for _, r in sub if math.isfinite(_f(r["measured"]))]
            row[f"{p}_min"] = repr(min(pv)) if pv else ""
            row[f"{p}_max"] = repr(max(pv)) if pv else ""
            row[f"{p}_verdicts"] = _counts(r["verdict"] for _, r in sub)
            if p == "normalised":
                ref = [_f(r["measured"]) for e, r in sub if e == "reference"]
                d = [abs(_f(r["measured"]) - ref[0]) for e, r in sub if e != "reference"] if ref else []
                row["normalised_max_abs_delta_vs_reference"] = repr(max(d)) if d else ""
        out.append(row)
    return out


def _counts(verdicts) -> str:
    c: dict = {}
    for v in verdicts:
        c[v] = c.get(v, 0) + 1
    return ";".join(f"{k}:{n}" for k, n in sorted(c.items()))


def write_table(out: Path, table: list[dict], seconds: float | None, notes=(), profiles=PROFILES) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(TABLE_COLUMNS), extrasaction="ignore")
    w.writeheader()
    w.writerows(table)
    (Path(out) / "profiles.csv").write_text(buf.getvalue())
    (Path(out) / "profiles.md").write_text(section(table, seconds, notes, profiles))


def _g(s, nd=4) -> str:
    v = _f(s)
    return "" if not math.isfinite(v) else f"{v:.{nd}g}"


def section(table: list[dict], seconds: float | None = None, notes=(), profiles=PROFILES) -> str:
    """The REPORT.md section of the profile table."""
    sens = [r for r in table if str(r["engine_sensitive"]) == "True"]
    L = ["## Engine profiles: the claims across engines x profiles", "",
         "Made by `python -m paper_repro profiles --out results` (the 6-DOF scenarios on every engine under the "
         f"{', '.join(f'`{p}`' for p in profiles)} profiles of docs/BACKENDS.md; full run in `profiles/`, table in "
         "`profiles.csv`)" + (f", {seconds:.0f} s wall on this machine." if seconds else "."),
         f"**{len(sens)} of {len(table)}** claim/variant rows are `engine_sensitive`: their verdict differs between "
         "engines or profiles. The band is min-max of the measured value over every engine x profile run.", ""]
    L += [f"- {n}" for n in notes]
    fails = {r["failed_jobs"] for r in table if r["failed_jobs"]}
    if fails:
        L += [f"- jobs that failed (no rows; see profiles/REPORT.md): {', '.join(sorted(fails))}"]
    L += ["", "| claim | variant | paper | band min | band max | normalised max abs(delta) vs reference | "
          "native min-max | defaults min-max | verdicts | engine sensitive (deviates on) |", "|" + "---|" * 10]
    for r in sorted(table, key=lambda r: (str(r["engine_sensitive"]) != "True", r["claim_id"], r["variant"])):
        L.append(f"| {r['claim_id']} | {r['variant']} | {_g(r['paper_value'])} {r['unit']} | {_g(r['min'])} | "
                 f"{_g(r['max'])} | {_g(r['normalised_max_abs_delta_vs_reference'], 2)} | "
                 f"{_g(r['native_min'])}-{_g(r['native_max'])} | {_g(r['defaults_min'])}-{_g(r['defaults_max'])} | "
                 f"{r['verdicts']} | {_sens(r)} |")
    return "\n".join(L) + "\n"


def _sens(r) -> str:
    if str(r["engine_sensitive"]) != "True":
        return "no"
    dev = r["deviates_on"].split(";")
    return "**yes**" + (f" ({', '.join(dev)})" if len(dev) <= 5 else f" ({len(dev)} runs)")


def add_parser(sub) -> None:
    """The ``profiles`` subcommand of ``python -m paper_repro``."""
    pp = sub.add_parser("profiles", help="the claims across engines x profiles into OUT/profiles.csv (+ OUT/profiles/)",
                        description="Run the 6-DOF scenarios on every installed engine under every engine profile "
                                    "into OUT/profiles/ and write the profile table OUT/profiles.csv and .md; "
                                    "rewrites OUT/REPORT.md if OUT is a results folder. Run it after `run`.")
    pp.add_argument("--out", default="results", help="folder to write into (default: results)")
    pp.add_argument("--profile", default=None, metavar="NAME[,NAME]", help="profiles (default: all three)")
    pp.add_argument("--backend", nargs="+", action="extend", help="engines (default: every installed one)")
    pp.add_argument("--jobs", type=positive_jobs, default=1, help="worker processes (default: 1)")
    pp.add_argument("--quiet", action="store_true", help="no progress bar")
    pp.add_argument("--rerun", action="store_true", help="run the normalised profile again even if OUT holds a run")
    pp.set_defaults(func=main_profiles)


def main_profiles(a) -> int:
    """``python -m paper_repro profiles``."""
    import time

    # why: the CLI imports this module to build its parser; the pipeline (numba kernels) loads only for a run
    from paper_repro.pipeline import run_all

    t0 = time.perf_counter()
    try:
        profiles = parse_profiles(a.profile or ",".join(PROFILES))
        engines = chk.check_backends(a.backend)
        names, notes = expand(engines, profiles)
        if names is None:
            names = backends.available()
        out = Path(a.out)
        if out.exists() and not out.is_dir():
            raise chk.CliError(f"--out {a.out!r} is an existing file, not a directory")
        out.mkdir(parents=True, exist_ok=True)
    except HfpcError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    main_rows = out / "claims.csv"
    reuse = "normalised" in profiles and main_rows.is_file() and (out / "run.json").is_file() and not a.rerun
    if reuse:  # the main run's rows are the normalised profile: do not run them again
        run_names = [n for n in names if SEP in n]
        notes.append("normalised rows: from this folder's claims.csv (the main run; --rerun runs them again here)")
    else:
        run_names = names
    for n in notes:
        print(f"note: {n}")
    rows, cross, s = [], [], {"errors": []}
    if run_names:
        s = run_all(out / "profiles", list(PROFILE_FIGURES), run_names, a.jobs, progress=not a.quiet)
        rows = chk.read_claims_csv(out / "profiles" / "claims.csv")
        cross = chk.read_claims_csv(out / "profiles" / "cross_sim.csv")
        with open(out / "profiles" / "run.json") as f:  # claims a job could not measure there, and why
            for job, claims in sorted(json.load(f).get("not_measured", {}).items()):
                notes += [f"{cid} not measured on {job}: {why}" for cid, why in sorted(claims.items())]
    if reuse:
        six = {n.partition(SEP)[0] for n in names}
        rows += [r for r in chk.read_claims_csv(main_rows) if r["backend"] in six]
        if (out / "cross_sim.csv").is_file():
            cross += chk.read_claims_csv(out / "cross_sim.csv")
    errors = ["/".join(e[0].split("/")[:2]) if isinstance(e[0], str) else str(e[0]) for e in s["errors"]]
    wall = time.perf_counter() - t0
    write_table(out, profile_table(rows, cross, errors), wall, notes, profiles)
    if (out / "REPORT.md").is_file() and (out / "run.json").is_file():
        # why: the CLI imports this module to build its parser; the pipeline (numba kernels) loads only for a run
        from paper_repro import report

        report.rewrite(out)
    print(f"wrote {out / 'profiles.csv'}, {out / 'profiles.md'} and {out / 'profiles'}/ in {wall:.0f} s")
    for e in s["errors"]:
        print("ERROR in", e[0], "\n", e[1].strip().splitlines()[-1], file=sys.stderr)
    return 0
