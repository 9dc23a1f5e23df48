"""``python -m paper_repro diff A B``: two results folders (or claims files) compared row by row.

Rows are keyed by (claim, plant, variant) in ``claims.csv`` (and by (reading, claim, plant, variant) in a
sweep's ``claims_by_reading.csv``, (claim, plant) in ``robust.csv``).  Reported, in this order:

1. **provenance**: the code version of the two runs' traces (``hfpc.code_version`` in the parquet
   metadata, :mod:`paper_repro.trace_store`) when both folders have traces and they differ;
2. **verdict** changes; 3. **value** changes beyond the regression tolerance of the claim's quantity
   kind (:data:`REGRESSION_TOL`: a change passes when ``|b - a| <= abs + rel * |a|``; claims on a wall-clock
   signal, :data:`WALL_CLOCK_SIGNALS`, are compared by verdict only); 4. rows in one only.

**Seed counts** (issue 19: ``run --seeds N``).  A claims row's ``verdict`` is the verdict over its
``n_seeds`` seeds and ``measured`` is the first seed's value.  Where the two rows ran different seed counts
(a 1-seed ``run --check`` against a committed ``run --seeds 20`` baseline), the diff compares like with
like: each side's ``first_seed_verdict`` (the 1-seed side's verdict is its first seed's), and the values as
always.  The seed-count mismatch is reported as a provenance line (``provenance n_seeds``) and in the
summary line ("compared first-seed verdicts"), and is not a failure by itself (:func:`failures`).  Rows
with the same seed count compare their verdicts.

Output: a table on stdout and, with ``--csv FILE``, the same rows as CSV.  Exit status 1 when anything
differs (the seed-count note alone does not count), 0 otherwise.  ``run --check`` is this diff against
the baseline; ``sweep --check`` compares the sweep's ``claims_by_reading.csv`` and ``robust.csv`` the same way.
"""
from __future__ import annotations

import argparse
import csv
import io
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from paper_repro.registry import load_claims
from paper_repro.sweep import tables
from paper_repro.trace_store import metadata

__all__ = ["REGRESSION_TOL", "SEED_KEY", "Change", "diff_rows", "diff_folders", "diff_sweeps", "failures",
           "provenance_of", "seed_count", "table", "to_csv", "main"]

#: regression tolerance (relative, absolute) per quantity kind of claims.csv: a value change within it is
#: round-off, not a change.  Signals are stored in float32 (6e-8 relative), and every claim is computed from the
#: stored trace, so two runs of the same code on one machine agree exactly; the bands (about 16 float32 ulps)
#: absorb the round-off another machine's floating point can leave after storage.  Ordinal claims are margins
#: and differences (often near 0), hence their larger absolute band.
REGRESSION_TOL = {"quantitative": (1e-6, 1e-9), "qualitative": (1e-6, 1e-9), "ordinal": (1e-6, 1e-6),
                  "not-simulable": (0.0, 0.0), "": (1e-6, 1e-9)}

#: signals that are wall-clock measurements (the controller's step time): a claim on them is compared by
#: verdict only, since no two runs share their values
WALL_CLOCK_SIGNALS = ("step_ms",)

CHANGE_COLUMNS = ("what", "key", "a", "b", "detail")
SEED_KEY = "n_seeds"  # the key of the provenance line on different seed counts (informational, not a failure)


@dataclass(frozen=True)
class Change:
    what: str  # provenance | verdict | value | only-in-a | only-in-b
    key: str
    a: str = ""
    b: str = ""
    detail: str = ""


def _read(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _kind_of() -> dict:
    return {c.claim_id: c.kind for c in load_claims()}


def _float(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return None


def _value_changed(a, b, kind) -> str:
    """'' when the values agree within the regression tolerance of ``kind``, else a description."""
    x, y = _float(a), _float(b)
    if x is None and y is None:
        return "" if (a or "") == (b or "") else f"{a!r} -> {b!r}"
    if x is None or y is None:
        return f"{a or '-'} -> {b or '-'}"
    if math.isnan(x) and math.isnan(y) or x == y:
        return ""
    if not (math.isfinite(x) and math.isfinite(y)):
        return f"{x!r} -> {y!r}"
    rel, ab = REGRESSION_TOL.get(kind, REGRESSION_TOL[""])
    if abs(y - x) <= ab + rel * abs(x):
        return ""
    return f"{x!r} -> {y!r} (rel {abs(y - x) / abs(x):.2e})" if x else f"{x!r} -> {y!r}"


def seed_count(row: dict) -> int:
    """The seeds a claims row's verdict was taken over (``n_seeds``; 1 when empty or absent: one run)."""
    try:
        return max(1, int(float(row.get("n_seeds") or 1)))
    except (TypeError, ValueError):
        return 1


def _first_seed(row: dict, verdict: str) -> str:
    return row.get("first_seed_verdict") or row.get(verdict, "")


def failures(changes: list[Change]) -> list[Change]:
    """The changes that fail a check: all but the seed-count provenance note."""
    return [c for c in changes if not (c.what == "provenance" and c.key == SEED_KEY)]


def diff_rows(a: list[dict], b: list[dict], keys=("claim_id", "backend", "variant"), value="measured",
              verdict="verdict", kind_of=None) -> list[Change]:
    """Changes between two lists of rows (see the module docstring; rows of different seed counts compare
    their first seeds' verdicts, and one ``provenance n_seeds`` change says so)."""
    kind_of = _kind_of() if kind_of is None else kind_of
    ka = {tuple(r.get(k, "") for k in keys): r for r in a}
    kb = {tuple(r.get(k, "") for k in keys): r for r in b}
    out = []
    mixed = [k for k in set(ka) & set(kb) if seed_count(ka[k]) != seed_count(kb[k])
             and max((ka[k], kb[k]), key=seed_count).get("first_seed_verdict")]  # the ensemble side records it
    if mixed:
        na = sorted({seed_count(ka[k]) for k in mixed})
        nb = sorted({seed_count(kb[k]) for k in mixed})
        out.append(Change("provenance", SEED_KEY, ";".join(map(str, na)), ";".join(map(str, nb)),
                          f"different seed counts on {len(mixed)} row(s): compared first-seed verdicts there "
                          "(first_seed_verdict), values as always; not a failure by itself"))
    mixed = set(mixed)
    for k in sorted(set(ka) | set(kb)):
        name = "/".join(x or "primary" for x in k)
        if k not in kb:
            out.append(Change("only-in-a", name, ka[k].get(verdict, ""), "", f"measured {ka[k].get(value, '')}"))
        elif k not in ka:
            out.append(Change("only-in-b", name, "", kb[k].get(verdict, ""), f"measured {kb[k].get(value, '')}"))
        else:
            ra, rb = ka[k], kb[k]
            va, vb = ((_first_seed(ra, verdict), _first_seed(rb, verdict)) if k in mixed
                      else (ra.get(verdict, ""), rb.get(verdict, "")))
            if va != vb:
                first = (f" (first-seed verdicts: {seed_count(ra)} vs {seed_count(rb)} seed(s))" if k in mixed
                         else "")
                out.append(Change("verdict", name, va, vb,
                                  f"measured {ra.get(value, '') or '-'} -> {rb.get(value, '') or '-'}{first}"))
            elif value and not any(w in ra.get("signal", "") for w in WALL_CLOCK_SIGNALS):
                d = _value_changed(ra.get(value, ""), rb.get(value, ""), kind_of.get(ra.get("claim_id", ""), ""))
                if d:
                    out.append(Change("value", name, ra.get(value, ""), rb.get(value, ""), d))
    return out


def provenance_of(folder: Path) -> set[str]:
    """The code versions recorded in a results folder's traces (empty for older results)."""
    td = Path(folder) / "traces"
    out = set()
    for p in sorted(td.glob("*.parquet"))[:20]:  # every trace of one run carries the same code version
        try:
            v = metadata(p).get("code_version")
        except (OSError, ValueError):
            v = None
        if v:
            out.add(v)
    return out


def _claims_path(p: Path) -> Path:
    return p / "claims.csv" if p.is_dir() else p


def diff_folders(a, b) -> list[Change]:
    """Provenance first, then the claims.csv changes, of two results folders (or two claims.csv files)."""
    a, b = Path(a), Path(b)
    out = []
    if a.is_dir() and b.is_dir():
        pa, pb = provenance_of(a), provenance_of(b)
        if pa and pb and pa != pb:
            out.append(Change("provenance", "code_version", ";".join(sorted(pa)), ";".join(sorted(pb)),
                              "the two runs ran different code"))
    return out + diff_rows(_read(_claims_path(a)), _read(_claims_path(b)))


def diff_sweeps(a, b) -> list[Change]:
    """``claims_by_reading.csv`` and ``robust.csv`` of two sweep folders (``OUT`` or ``OUT/sweep``)."""
    a, b = (Path(x) / "sweep" if (Path(x) / "sweep").is_dir() else Path(x) for x in (a, b))
    out = []
    for name, keys, value, verdict in (("claims_by_reading.csv", ("reading_id", "claim_id", "backend", "variant"),
                                        "measured", "verdict"),
                                       ("robust.csv", ("claim_id", "backend"), "", "robust_verdict")):
        if not tables.exists(a, name) or not tables.exists(b, name):  # .csv or .parquet (paper_repro/sweep/tables)
            out.append(Change("only-in-a" if tables.exists(a, name) else "only-in-b", name, detail="file missing"))
            continue
        out += [Change(c.what, f"{name}:{c.key}", c.a, c.b, c.detail)
                for c in diff_rows(tables.read_records(a, name), tables.read_records(b, name), keys, value, verdict)]
    return out


def table(changes: list[Change], limit: int | None = None) -> list[str]:
    """Markdown table lines of ``changes`` (at most ``limit`` rows, then a count of the rest)."""
    if not changes:
        return []
    L = ["| change | row | A | B | detail |", "|---|---|---|---|---|"]
    shown = changes if limit is None else changes[:limit]
    for c in shown:
        L.append(f"| {c.what} | {c.key} | {c.a} | {c.b} | {c.detail} |")
    if limit is not None and len(changes) > limit:
        L.append(f"| ... | {len(changes) - limit} more | | | |")
    return L


def to_csv(changes: list[Change]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(CHANGE_COLUMNS)
    for c in changes:
        w.writerow([c.what, c.key, c.a, c.b, c.detail])
    return buf.getvalue()


def summary_line(changes: list[Change], a, b) -> str:
    """One line: same verdicts and values, or the counts of each kind of difference; where the seed counts
    differ, it says that it compared first-seed verdicts."""
    seeds = [c for c in changes if c.what == "provenance" and c.key == SEED_KEY]
    note = "".join(f" (compared first-seed verdicts: {c.detail.split(':')[0]}, {a} ran {c.a} seed(s), {b} ran "
                   f"{c.b})" for c in seeds)
    fails = failures(changes)
    if not fails:
        return f"compared with {a}: same rows, same verdicts, values equal within the regression tolerance" + note
    n = {}
    for c in fails:
        n[c.what] = n.get(c.what, 0) + 1
    return f"compared with {a}: " + ", ".join(f"{v} {k}" for k, v in n.items()) + " difference(s)" + note


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m paper_repro diff", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", help="baseline results folder (or claims.csv)")
    p.add_argument("b", help="results folder (or claims.csv) compared with it")
    p.add_argument("--csv", metavar="FILE", help="also write the changes as CSV")
    p.add_argument("--sweep", action="store_true", help="compare the sweep tables instead")
    a = p.parse_args(argv)
    for x in (a.a, a.b):
        if not Path(x).exists():
            print(f"error: {x!r} does not exist", file=sys.stderr)
            return 2
    changes = diff_sweeps(a.a, a.b) if a.sweep else diff_folders(a.a, a.b)
    for line in table(changes):
        print(line)
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            f.write(to_csv(changes))
    print(summary_line(changes, a.a, a.b))
    return 1 if failures(changes) else 0
