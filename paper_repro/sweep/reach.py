"""Measured axis reach (issue 19 item 3): which (claim, plant) rows each axis actually moves.

The hand-written ``claims`` list of an axis in ``space.toml`` is a declaration, not a fact.  The
sweep's one-at-a-time runs measure it: an axis *moves* a row when, in a reading that leaves the
literal reading in that axis only, the row's measured value differs from the literal reading's by
more than round-off (``|m - m_lit| > RTOL * max(|m|, |m_lit|) + ATOL``), or one of the two is not
finite and the other is, or the verdict changes.  The record (``reach.csv``) has one row per
(axis, option, job, claim, plant) that ran.

The findings rule (:func:`open_axes`) uses the record, not the hand-written lists: a row that
deviates under every reading run is a finding about the paper (``deviates-everywhere``) only when
every axis that can reach its job ran every declared option on that job.  An axis can reach a job
when the job is one of its declared jobs; an axis whose declared claims name a row of a job it is
not declared for never runs there and counts as *not run* on that job (the declaration says it could
move the row; nothing measured it).  Otherwise the row is ``open``, with the axes and options still
to run.  Interactions are not measured here: an axis that moves nothing one at a time may still move
a row in combination; the findings rule asks only that every axis ran.
"""
from __future__ import annotations

import math

import pandas as pd

from paper_repro.sweep.space import Space

__all__ = ["RTOL", "ATOL", "measure_reach", "moved_rows", "open_axes", "hand_list_check", "axes_moving"]

RTOL = 1e-9
ATOL = 1e-12
COLUMNS = ["axis", "option", "job", "claim_id", "backend", "literal_measured", "measured", "moved"]


def _num(x) -> float:
    if x is None or x == "":
        return math.nan
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _moved(m: float, m0: float, v: str, v0: str) -> bool:
    if v != v0:
        return True
    fm, f0 = math.isfinite(m), math.isfinite(m0)
    if fm != f0:
        return True
    if not fm:
        return False
    return abs(m - m0) > RTOL * max(abs(m), abs(m0)) + ATOL


def _first_seed(cbr: pd.DataFrame) -> pd.DataFrame:
    """One value per (reading, claim, plant): the first seed's when the table has a ``seed`` column."""
    if "seed" in cbr.columns and len(cbr):
        cbr = cbr[cbr.seed == cbr.seed.min()]
    return cbr


def measure_reach(space: Space, readings, cbr: pd.DataFrame) -> pd.DataFrame:
    """The record: every (axis, option, job, claim, plant) measured in a one-at-a-time reading."""
    cbr = _first_seed(cbr)
    lit = space.literal()
    base = {(r.job, r.claim_id, r.backend): (_num(r.measured), r.verdict)
            for r in cbr[cbr.reading_id == lit.rid].itertuples()}
    oat = {}
    for r in readings:
        dev = space.deviations(r)
        if len(dev) == 1:
            (a, o), = dev.items()
            oat[r.rid] = (a, o)
    out = []
    for r in cbr[cbr.reading_id.isin(oat)].itertuples():
        a, o = oat[r.reading_id]
        if r.job not in space.axis(a).jobs:
            continue  # the projection ran this job at the literal reading: nothing measured about the axis
        b = base.get((r.job, r.claim_id, r.backend))
        if b is None:
            continue
        m = _num(r.measured)
        out.append({"axis": a, "option": o, "job": r.job, "claim_id": r.claim_id, "backend": r.backend,
                    "literal_measured": "" if not math.isfinite(b[0]) else repr(b[0]),
                    "measured": "" if not math.isfinite(m) else repr(m), "moved": _moved(m, b[0], r.verdict, b[1])})
    return pd.DataFrame(out, columns=COLUMNS).sort_values(["axis", "option", "job", "claim_id", "backend"],
                                                          ignore_index=True)


def moved_rows(reach: pd.DataFrame) -> dict:
    """axis -> {(claim_id, backend)} it moves under some option."""
    out = {}
    for r in reach[reach.moved.astype(bool)].itertuples():
        out.setdefault(r.axis, set()).add((r.claim_id, r.backend))
    return out


def axes_moving(reach: pd.DataFrame, claim_id: str, backend: str) -> list[str]:
    """The axes whose one-at-a-time runs move this row (sorted)."""
    g = reach[(reach.claim_id == claim_id) & (reach.backend == backend) & reach.moved.astype(bool)]
    return sorted(set(g.axis))


def open_axes(space: Space, reach: pd.DataFrame, job: str, claim_id: str, ran: set) -> list[str]:
    """``axis=option`` entries still to run before a deviating row of ``job`` can be a finding.

    ``ran``: the (axis, option) pairs that some reading run on ``job`` took (any design).  Every axis
    that can reach the job must have run each declared option there: an axis declared for ``job``
    (its reach on the job is measured only for the options that ran; an option that did not run is
    unmeasured, so the row stays open), and an axis whose declared claims name ``claim_id`` but not
    ``job`` (declared to move it, never run on it).  The hand-written claim lists never *close* a row:
    an axis that lists nothing of this row but was not fully run still keeps it open, and each entry
    says whether the measured record shows the axis moving the row.
    """
    moved = {a for a, in reach[(reach.job == job) & (reach.claim_id == claim_id)
                               & reach.moved.astype(bool)][["axis"]].itertuples(index=False)}
    out = []
    for a in space.axes:
        if job in a.jobs:
            note = "moves this row" if a.name in moved else "unmeasured"
            out += [f"{a.name}={o} ({note})" for o in a.options if (a.name, o) not in ran]
        elif claim_id in a.claims:
            out.append(f"{a.name} (declared to move it, not run on {job})")
    return out


def hand_list_check(space: Space, reach: pd.DataFrame) -> pd.DataFrame:
    """Per axis: the hand-written claim list of space.toml against the measured record."""
    mv = moved_rows(reach)
    rows = []
    for a in space.axes:
        ran = reach[reach.axis == a.name]
        if ran.empty:
            rows.append({"axis": a.name, "measured_on": "", "rows_moved": 0, "moved_not_listed": "",
                         "listed_not_moved": "", "n_moved_not_listed": 0, "n_listed_not_moved": 0})
            continue
        moved = {c for c, _ in mv.get(a.name, set())}
        measured = set(ran.claim_id)
        mnl = sorted(moved - set(a.claims))
        lnm = sorted((set(a.claims) & measured) - moved)
        rows.append({"axis": a.name, "measured_on": ";".join(sorted(set(ran.job))),
                     "rows_moved": len(mv.get(a.name, ())), "moved_not_listed": ";".join(mnl),
                     "listed_not_moved": ";".join(lnm), "n_moved_not_listed": len(mnl), "n_listed_not_moved": len(lnm)})
    return pd.DataFrame(rows)
