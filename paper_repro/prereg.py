"""Pre-registration of the tolerances (issue 19 item 4): the tolerance columns of claims.csv are frozen in
``paper_repro/sweep/tolerances_prereg.csv`` and enter the sweep's pre-registration.

* :data:`TOL_COLUMNS` (claim_id, paper_value, tolerance, tol_rule, tol_reason) of claims.csv are
  what decides a verdict besides the measured value; :func:`tolerance_hash` hashes them.
* :func:`pending` lists every difference between claims.csv and the pre-registered copy (a row
  added or removed, a column changed): a tolerance edit not yet pre-registered.
* :func:`state` is the sweep's pre-registration entry (``paper_repro.sweep.run.preregistration``):
  ``dirty`` when the pre-registered copy is not committed or claims.csv differs from it, and then
  ``sweep`` refuses to write under ``results/`` (as for space.toml and calibration_set.toml).
* ``python -m paper_repro.prereg`` prints the pending changes; ``--write`` pre-registers them:
  rewrites the copy and appends each change to ``tolerance_changes.csv`` (the history, with the
  label given by ``--label``).  Commit both files: that commit is the new pre-registration.
  REPORT.md lists the pending changes and the last pre-registration's changes (:func:`report_lines`).
"""
from __future__ import annotations

import argparse
import csv
import hashlib
import io
from pathlib import Path

from paper_repro.gitstate import blob_hash, dirty
from paper_repro.registry import CLAIMS_FILE

__all__ = ["TOL_COLUMNS", "PREREG_FILE", "LOG_FILE", "tolerance_hash", "pending", "state", "preregister",
           "report_lines", "main"]

TOL_COLUMNS = ("claim_id", "paper_value", "tolerance", "tol_rule", "tol_reason")
PREREG_FILE = Path(__file__).with_name("sweep") / "tolerances_prereg.csv"
LOG_FILE = Path(__file__).with_name("sweep") / "tolerance_changes.csv"
LOG_COLUMNS = ("preregistration", "claim_id", "column", "before", "after")


def _rows(path) -> dict:
    with open(path, newline="") as f:
        return {r["claim_id"]: {c: r.get(c, "") for c in TOL_COLUMNS} for r in csv.DictReader(f)}


def _text(rows: dict) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(TOL_COLUMNS), lineterminator="\n")
    w.writeheader()
    for cid in sorted(rows):
        w.writerow(rows[cid])
    return buf.getvalue()


def tolerance_hash(claims=CLAIMS_FILE) -> str:
    """sha256 of the tolerance columns of ``claims`` (rows sorted by claim id)."""
    return hashlib.sha256(_text(_rows(claims)).encode()).hexdigest()


def pending(claims=CLAIMS_FILE, prereg=None) -> list[dict]:
    """[{claim_id, column, before, after}] between the pre-registered copy and ``claims``."""
    prereg = PREREG_FILE if prereg is None else prereg
    now = _rows(claims)
    was = _rows(prereg) if Path(prereg).is_file() else {}
    out = []
    for cid in sorted(set(now) | set(was)):
        a, b = was.get(cid), now.get(cid)
        if a is None or b is None:
            out.append({"claim_id": cid, "column": "(row)", "before": "" if a is None else "present",
                        "after": "" if b is None else "present"})
            continue
        out += [{"claim_id": cid, "column": c, "before": a[c], "after": b[c]} for c in TOL_COLUMNS[1:] if a[c] != b[c]]
    return out


def state(claims=CLAIMS_FILE, prereg=None) -> dict:
    """The sweep's pre-registration entry for the tolerances."""
    prereg = PREREG_FILE if prereg is None else Path(prereg)
    changes = pending(claims, prereg)
    return {"path": "paper_repro/sweep/tolerances_prereg.csv", "blob": blob_hash(prereg),
            "dirty": bool(changes) or dirty(prereg), "hash": tolerance_hash(claims), "pending": len(changes)}


def preregister(label: str, claims=CLAIMS_FILE, prereg=None, log=None) -> list[dict]:
    """Write the pre-registered copy from ``claims`` and append the changes to the log; returns them."""
    prereg = PREREG_FILE if prereg is None else Path(prereg)
    log = LOG_FILE if log is None else Path(log)
    changes = pending(claims, prereg)
    prereg.write_text(_text(_rows(claims)))
    new = not log.is_file()
    with open(log, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(LOG_COLUMNS), lineterminator="\n")
        if new:
            w.writeheader()
        w.writerows({"preregistration": label, **c} for c in changes)
    return changes


def _last_logged(log=None) -> tuple[str, list[dict]]:
    log = LOG_FILE if log is None else Path(log)
    if not log.is_file():
        return "", []
    with open(log, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return "", []
    last = rows[-1]["preregistration"]
    return last, [r for r in rows if r["preregistration"] == last]


def _short(s: str, n: int = 60) -> str:
    return s if len(s) <= n else s[: n - 1] + "…"


def report_lines() -> list[str]:
    """REPORT.md lines: the tolerance changes not yet pre-registered, and those of the last pre-registration."""
    pend = pending()
    label, last = _last_logged()
    L = [f"Tolerances: {len(pend)} change(s) to the tolerance columns of claims.csv since the last "
         "pre-registration (`paper_repro/sweep/tolerances_prereg.csv`; `python -m paper_repro.prereg`)"
         + (":" if pend else ".")]
    L += [f"- pending: `{c['claim_id']}` {c['column']}: `{_short(c['before'])}` -> `{_short(c['after'])}`"
          for c in pend if c["column"] != "tol_reason"]
    if last:
        tol = [c for c in last if c["column"] == "tolerance"]
        L.append(f"Tolerance changes made by the last pre-registration ({label}): "
                 + (", ".join(f"`{c['claim_id']}` {c['before']} -> {c['after']}" for c in tol) or "none") + ".")
    return L


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m paper_repro.prereg", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--write", action="store_true", help="pre-register the pending changes (then commit both files)")
    p.add_argument("--label", default="", help="label of this pre-registration in tolerance_changes.csv (e.g. a date)")
    a = p.parse_args(argv)
    changes = pending()
    for c in changes:
        print(f"{c['claim_id']}: {c['column']}: {c['before']!r} -> {c['after']!r}")
    print(f"{len(changes)} pending change(s); tolerance hash {tolerance_hash()}")
    if a.write:
        if not a.label:
            print("error: --write needs --label (e.g. the date)")
            return 2
        preregister(a.label)
        print(f"wrote {PREREG_FILE} and appended to {LOG_FILE}: commit both (the new pre-registration)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
