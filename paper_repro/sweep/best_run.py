"""``python -m paper_repro run --reading ID|best|literal``: the full reproduction under one sweep reading.

The reading comes from a sweep's output (``SWEEP_DIR/sweep/readings.csv``; ``best`` is the
calibrated best reading of ``SWEEP_DIR/sweep/meta.json``); ``literal`` needs no sweep.  Every job
of the normal run (every figure, every requested plant) runs with the context the sweep gives that
scenario (:func:`paper_repro.sweep.engine.job_ctx`: the scenario's declared ``reading``).  A 6-DOF
plant takes the options declared for the reference plant's job (``fig10/reference`` holds for the
press on MuJoCo, PyBullet and DART too).  An option that cannot apply to a job of a scenario its axis
names (the axis is declared for other plants only, e.g. ``fig10_servo`` on the press, or the option is
declared-not-run there, e.g. ``dob_gain`` on the grinding run) is not applied there, and each such case is listed in
``reading.json`` and REPORT.md: nothing is dropped silently.  On the 1-DOF plant Fig. 10 runs once,
under the reading's convention and event shape (variant ``primary``), instead of the literal run's
four convention x event variants.

The folder gets ``reading.json`` (the reading, where it came from, what applied where), a
``reading`` column in ``claims.csv`` and a section at the top of REPORT.md; it is written into a
temporary folder and swapped in whole, like a normal run.
"""
from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from core.errors import HfpcError
from paper_repro import calibration, report, scenarios
from paper_repro.pipeline import plan, run_all
from paper_repro.sweep import engine
from paper_repro.sweep.reading_section import reading_section
from paper_repro.sweep.space import Reading, Space, load_space

__all__ = ["ReadingError", "resolve", "plan_reading", "run_reading", "reading_section", "job_key"]


class ReadingError(HfpcError, ValueError):
    """The requested reading cannot be resolved (no sweep output, unknown id, unknown option)."""


def resolve(spec: str, sweep_dir, space: Space | None = None) -> tuple[Reading, dict]:
    """(reading, source) for ``spec`` = ``literal``, ``best`` or a reading id of the sweep in ``sweep_dir``.

    Axes the sweep's readings.csv does not have (declared after it ran) are set to their literal
    option and named in ``source["axes_filled_literal"]``."""
    space = space or load_space()
    if spec == "literal":
        return space.literal(), {"spec": spec, "sweep": "", "axes_filled_literal": []}
    d = Path(sweep_dir) / "sweep"
    meta_p, rd_p = d / "meta.json", d / "readings.csv"
    if not (meta_p.is_file() and rd_p.is_file()):
        raise ReadingError(f"--reading {spec}: no sweep output in {str(d)!r} (needs meta.json and readings.csv); "
                           f"run `python -m paper_repro sweep --out {sweep_dir}` first or give --sweep DIR")
    meta = json.loads(meta_p.read_text())
    rid = meta.get("best", "") if spec == "best" else spec
    if not rid:
        raise ReadingError(f"the sweep in {str(d)!r} chose no best reading (its calibration claims were not measured)")
    with open(rd_p, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["reading_id"] == rid]
    if not rows:
        raise ReadingError(f"--reading {spec}: reading {rid!r} is not in {str(rd_p)!r}")
    row = rows[0]
    values, filled = {}, []
    for a in space.axes:
        v = row.get(a.name, "")
        if v == "":
            filled.append(a.name)
            v = a.literal
        if v not in a.options:
            raise ReadingError(f"reading {rid}: option {v!r} of axis {a.name!r} is no longer declared "
                               f"(options: {', '.join(a.options)})")
        values[a.name] = v
    r = Reading.of(values)
    return r, {"spec": spec, "sweep": str(d), "sweep_reading_id": rid, "axes_filled_literal": filled,
               "sweep_code_version": meta.get("code_version", ""), "sweep_exploratory": bool(meta.get("exploratory")),
               "sweep_best_objective": meta.get("best_objective") if spec == "best" else None}


def job_key(mod: str, be: str) -> str:
    """The sweep job whose declared options hold for scenario ``mod`` on plant ``be``: the scenario's declared
    sweep job on that plant (a 6-DOF plant takes the reference plant's)."""
    plant = be if be in ("force1d", "model") else "reference"
    for job, sj in scenarios.registry()[mod].sweep.items():
        if sj.plant == plant:
            return job
    return f"{mod}/{plant}"


def plan_reading(todo, reading: Reading, cal: dict, space: Space | None = None) -> tuple[list, list]:
    """(jobs ``(mod, be, part, ctx)``, applicability rows) of the normal-run jobs ``todo`` under ``reading``."""
    space = space or load_space()
    dev = space.deviations(reading)
    lit = space.literal()
    jobs, seen, rows = [], set(), []
    for mod, be, part in todo:
        key = job_key(mod, be)
        eff = reading
        for axis, opt in sorted(dev.items()):
            a = space.axis(axis)
            if not set(a.jobs) & set(scenarios.registry()[mod].sweep):
                continue  # the axis does not concern this scenario at all
            if key not in a.jobs:
                why = f"declared for {', '.join(a.jobs)} only"
            elif not a.runnable(opt, key):
                why = a.why_not(opt, key)
            elif mod not in engine.READING_MODULES:
                raise ReadingError(f"axis {axis}={opt} is declared runnable on {key}, but scenario {mod!r} takes "
                                   "no reading (its @SUITE.add declares no reading=...)")
            else:
                rows.append({"axis": axis, "option": opt, "job": f"{mod}/{be}", "applied": True, "reason": ""})
                continue
            eff = eff.replace(**{axis: lit[axis]})
            rows.append({"axis": axis, "option": opt, "job": f"{mod}/{be}", "applied": False, "reason": why})
        # RunContext(cal=cal) for a scenario without readings; a full run (the scenario's variant runs too)
        new_part, ctx = engine.job_ctx(mod, be, part, eff, cal, full_run=True)
        if (mod, be, new_part) in seen:  # fig10 on force1d: one job (the reading's convention), not two
            continue
        seen.add((mod, be, new_part))
        jobs.append((mod, be, new_part, ctx))
    uniq = []
    for r in rows:
        if r not in uniq:
            uniq.append(r)
    return jobs, uniq


def run_reading(out, spec: str, sweep_dir, figures=None, backend_names=None, jobs: int = 1, progress=True) -> dict:
    """Run the reproduction under the reading ``spec`` into ``out`` (swapped in whole); the run's summary."""
    space = load_space()
    reading, source = resolve(spec, sweep_dir, space)
    cal = calibration.load()
    planned, applicability = plan_reading(plan(figures, backend_names), reading, cal, space)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage_dir = Path(tempfile.mkdtemp(prefix=f".{out.name}.reading-", dir=out.parent))
    stage = stage_dir / "run"
    try:
        summary = run_all(stage, figures, backend_names, jobs, progress, planned=planned, reading=reading.rid)
        info = {"reading_id": reading.rid, "deviations": space.deviations(reading), "reading": reading.as_dict(),
                "source": source, "code_version": engine.code_version(), "applicability": applicability,
                "jobs": ["/".join(map(str, j[:3])) for j in planned]}
        with open(stage / "reading.json", "w") as f:
            json.dump(info, f, indent=2, sort_keys=True)
            f.write("\n")
        _add_reading_column(stage / "claims.csv", reading.rid)
        info["shared_traces"] = share_traces(stage / "traces", Path(sweep_dir) / "traces")
        report.rewrite(stage)  # REPORT.md with the reading section (report._with_sweep); links shared traces
        with open(stage / "reading.json", "w") as f:
            json.dump(info, f, indent=2, sort_keys=True)
            f.write("\n")
        old = None
        if out.exists():
            old = out.with_name(f".{out.name}.old-{os.getpid()}")
            os.replace(out, old)
        os.replace(stage, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        shutil.rmtree(stage_dir, ignore_errors=True)
    summary["reading"] = info
    return summary


def share_traces(traces: Path, literal: Path) -> list[str]:
    """Delete the traces of ``traces`` that equal, column by column and bit for bit, the trace of the same
    name in the literal run's ``literal`` folder (the 6-DOF runs of a reading that moves only the 1-DOF
    plant, e.g.), and list them in ``traces/SHARED.json``; their claim rows read the same numbers from
    the literal trace.  A trace with a wall-clock column (latency) is always kept.  Returns the names."""
    from paper_repro.measure import read_trace

    shared = []
    for f in sorted(Path(traces).glob("*.parquet")):
        g = Path(literal) / f.name
        if not g.is_file():
            continue
        a, b = read_trace(f), read_trace(g)  # decoded (delta traces), float64
        if any("latency" in c or "step_ms" in c for c in a.columns) or list(a.columns) != list(b.columns) \
                or len(a) != len(b):
            continue
        if all(np.array_equal(a[c].to_numpy(), b[c].to_numpy(), equal_nan=True) for c in a.columns):
            shared.append(f.name)
    for name in shared:
        (Path(traces) / name).unlink()
    with open(Path(traces) / "SHARED.json", "w") as fh:
        json.dump({"same_as": str(Path(literal).name), "note": "these traces equal the literal run's traces of "
                   "the same name bit for bit (results/traces/) and are not stored twice", "names": shared},
                  fh, indent=2)
        fh.write("\n")
    return shared


def _add_reading_column(path: Path, rid: str) -> None:
    with open(path, newline="") as f:
        rd = csv.DictReader(f)
        cols, rows = list(rd.fieldnames or []), list(rd)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols + ["reading"])
        w.writeheader()
        w.writerows({**r, "reading": rid} for r in rows)
