"""Load and validate the claims registry ``paper_repro/claims.csv``.

One row per checkable statement of the article.  Columns:

``claim_id`` (starts with the figure/section it comes from), ``source``, ``sentence``
(the paper's own words), ``quantity`` (how we measure it), ``paper_value``, ``unit``,
``tolerance`` (``rel:x``, ``abs:x``, ``factor:x``, ``lt:/le:/gt:/ge:x`` inequalities,
``range:lo:hi``, ``none``), ``tol_reason`` (justification, declared up front; a band that departs
from its rule starts with ``departs from rule:``), ``tol_rule`` (the tolerance rule of
:mod:`paper_repro.tolerance` the band follows: printed / printed-difference / as-worded / ordinal /
zero / derived / none; checked on load),
``kind`` (quantitative / ordinal / qualitative / not-simulable), ``scenario``,
``backends`` (``model``, ``force1d``, ``6dof``, ``force1d+6dof``, ``none``), ``role``
(``validate``, ``calibrate``, ``calibrate-derived``, ``none``), ``expect`` (a verdict,
or per-backend ``*=verdict;backend=verdict;...``: ``*`` is the default for every
backend not named, so a newly registered plant needs no edit here; a per-backend cell
without ``*=`` is an error), ``note``.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

from paper_repro.tolerance import check
from paper_repro.tolspec import RegistryError, parse_tolerance

__all__ = ["Claim", "load_claims", "CLAIMS_FILE", "KINDS", "ROLES", "VERDICTS", "parse_tolerance", "parse_expect"]

CLAIMS_FILE = Path(__file__).with_name("claims.csv")
KINDS = ("quantitative", "ordinal", "qualitative", "not-simulable")
ROLES = ("validate", "calibrate", "calibrate-derived", "none")
VERDICTS = ("reproduced", "deviates", "not-simulable", "fragile")  # fragile: paper_repro.seeds.ensemble_verdict
BACKEND_SETS = ("model", "force1d", "6dof", "force1d+6dof", "none")
COLUMNS = ("claim_id", "source", "sentence", "quantity", "paper_value", "unit", "tolerance", "tol_reason", "tol_rule",
           "kind",
           "scenario", "backends", "role", "expect", "note")


def parse_expect(spec: str) -> tuple[str, dict[str, str]]:
    """``"*=reproduced;force1d=deviates"`` -> ("reproduced", {"force1d": "deviates"}); ``"deviates"`` ->
    ("deviates", {}).  Raises RegistryError on an unknown verdict, a bad or repeated key, or a table without
    a ``*`` default."""
    allowed = VERDICTS + ("unknown",)
    if "=" not in spec:
        if spec not in allowed:
            raise RegistryError(f"expect {spec!r}: not one of {allowed}")
        return spec, {}
    table: dict[str, str] = {}
    for item in spec.split(";"):
        key, sep, verdict = item.partition("=")
        if not sep or not (key == "*" or key.isidentifier()) or verdict not in allowed or key in table:
            raise RegistryError(f"expect {spec!r}: bad item {item!r} (want backend=verdict, verdict in {allowed})")
        table[key] = verdict
    if "*" not in table:
        raise RegistryError(f"expect {spec!r}: a per-backend table needs a '*=verdict' default")
    return table.pop("*"), table


@dataclass(frozen=True)
class Claim:
    claim_id: str
    source: str
    sentence: str
    quantity: str
    paper_value: float
    unit: str
    tolerance: str
    tol_reason: str
    tol_rule: str
    kind: str
    scenario: str
    backends: str
    role: str
    expect: str
    note: str

    def expected(self, backend: str) -> str:
        """Expected verdict on ``backend`` (from ``expect``; ``*`` for a backend not named)."""
        default, table = parse_expect(self.expect)
        return table.get(backend, default)

    @property
    def simulable(self) -> bool:
        return self.kind != "not-simulable"


def load_claims(path: str | Path | None = None) -> list[Claim]:
    """The claims of ``path`` (default: :data:`CLAIMS_FILE`, read at call time: a test can point it at a
    registry with extra rows)."""
    path = CLAIMS_FILE if path is None else path
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or tuple(rows[0]) != COLUMNS:
        raise RegistryError(f"{path}: columns must be {COLUMNS}")
    out, seen = [], set()
    for i, r in enumerate(rows, start=2):
        cid = r["claim_id"]
        if not cid or cid in seen:
            raise RegistryError(f"{path}:{i}: empty or duplicate claim_id {cid!r}")
        seen.add(cid)
        if r["kind"] not in KINDS:
            raise RegistryError(f"{path}:{i}: kind {r['kind']!r} not in {KINDS}")
        if r["role"] not in ROLES:
            raise RegistryError(f"{path}:{i}: role {r['role']!r} not in {ROLES}")
        if r["backends"] not in BACKEND_SETS:
            raise RegistryError(f"{path}:{i}: backends {r['backends']!r} not in {BACKEND_SETS}")
        parse_tolerance(r["tolerance"])
        if r["kind"] != "not-simulable" and (r["tolerance"] == "none" or not r["tol_reason"]):
            raise RegistryError(f"{path}:{i}: a simulable claim needs a tolerance and its justification")
        if r["kind"] == "not-simulable" and not r["note"]:
            raise RegistryError(f"{path}:{i}: a not-simulable claim needs the reason in 'note'")
        try:
            parse_expect(r["expect"])
        except RegistryError as e:
            raise RegistryError(f"{path}:{i}: {e}") from None
        pv = float(r["paper_value"]) if r["paper_value"] not in ("", None) else math.nan
        claim = Claim(**{**r, "paper_value": pv})
        why = check(claim)
        if why:
            raise RegistryError(f"{path}:{i}: {cid}: {why} (the tolerance rule: paper_repro/tolerance.py)")
        out.append(claim)
    return out
