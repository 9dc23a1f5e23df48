"""The tolerance rule (issue 19 item 4): one band per kind of quantity, derived from how the paper states it.

Every claim row names its rule in ``tol_rule`` (claims.csv); :func:`derived` gives the tolerance
the rule implies, and a row whose ``tolerance`` differs must say why in ``tol_reason``, starting
with ``departs from rule:`` (checked when the registry loads).  Declared before any run; the
reasons are in docs/RECONSTRUCTION.md, "Tolerance rule".

``printed``
    A number the paper prints (text or a value read off one of its figures, with or without
    "about"/"approximately"): ``|m - p| <= max(R * |p|, q)``, ``R = 10 %`` (the reproduction band:
    the plant, Table 1 and the open parameters are reconstructions) and ``q`` half a unit of the
    last printed digit (the number's own precision: ``0.3 N`` -> 0.05 N, ``20.76 N`` -> 0.005 N,
    ``38 %`` -> 0.5 points).  The tolerance is written ``rel:0.1`` when ``R |p|`` is the larger,
    else ``abs:q``.  Percentages are numbers like any other (10 % of the printed percentage).
``printed-difference``
    A difference of two printed numbers ``a - b`` (e.g. an increase the text implies): the sum of
    their ``printed`` bands, ``abs:(band(a) + band(b))``; the operands are listed in ``tol_reason``
    as ``operands a b``.
``as-worded``
    A bound, an interval or a comparison the paper states (``< 0.4 deg``, ``<= 0.5 N``,
    ``within +-0.8 N``, ``0.3 N-0.5 N``): checked exactly as worded (``<`` is ``lt``, ``<=`` and
    "within" are ``le``, an interval is ``range``); no band.
``ordinal``
    "A is better / faster / smaller than B": the sign of the measured difference (``gt:0`` or
    ``lt:0``); a difference within the numerical-noise floor is no difference.
``zero``
    A quantity the paper calls zero or a numerical residual: below the declared residual bound of
    the registry (``lt:0.001`` in the row's unit).
``derived``
    A threshold the paper does not print, derived from its other numbers or its words (a
    sensor's resolution, a repeatability, a discretisation allowance): the derivation is in
    ``tol_reason``.  Not a band around a printed number.
``none``
    Not simulable.

Numerical-noise floor (:data:`NOISE_FLOOR`): a value that differs from a band edge or from zero
by less than ``NOISE_FLOOR * max(1, |reference|)`` is at that edge: a point band is widened by the
floor (so round-off cannot fail a value on the edge) and an ordinal difference must exceed it (so
round-off cannot pass one).  Bounds as worded are compared exactly.
"""
from __future__ import annotations

import math
from decimal import Decimal

from paper_repro.tolspec import parse_tolerance

__all__ = ["RULES", "R_PRINTED", "NOISE_FLOOR", "ZERO_BOUND", "DEPARTS", "derived", "half_unit", "check", "floor"]

RULES = ("printed", "printed-difference", "as-worded", "ordinal", "zero", "derived", "none")
R_PRINTED = 0.10
NOISE_FLOOR = 1e-9
ZERO_BOUND = 1e-3
DEPARTS = "departs from rule:"


def half_unit(p: float) -> float:
    """Half a unit of the last printed digit of ``p`` (the registry stores the paper's digits; a
    trailing zero after the point is not printed by the paper: 40.0 is its "40 %")."""
    exp = min(Decimal(repr(float(p))).normalize().as_tuple().exponent, 0)  # 40.0 -> "40": units are printed
    return 0.5 * 10.0 ** exp


def _printed_band(p: float) -> tuple[str, float]:
    q = half_unit(p)
    r = R_PRINTED * abs(p)
    return ("rel", R_PRINTED) if r >= q else ("abs", q)


def _fmt(x: float) -> str:
    return repr(float(f"{x:.6g}"))


def derived(claim, by_id=None) -> str | None:
    """The tolerance the row's rule implies, or None when the rule fixes the kind of check but not
    its number (as-worded, ordinal, derived: the number is the paper's bound or the derivation)."""
    rule = claim.tol_rule
    if rule == "printed":
        op, v = _printed_band(claim.paper_value)
        return f"rel:{_fmt(v)}" if op == "rel" else f"abs:{_fmt(v)}"
    if rule == "printed-difference":
        ops = _operands(claim)
        if ops is None:
            return None
        return f"abs:{_fmt(sum(_abs_band(x) for x in ops))}"
    if rule == "zero":
        return f"lt:{ZERO_BOUND:g}"
    if rule == "none":
        return "none"
    return None


def _abs_band(p: float) -> float:
    op, v = _printed_band(p)
    return v * abs(p) if op == "rel" else v


def _operands(claim):
    words = claim.tol_reason.split()
    if "operands" not in words:
        return None
    i = words.index("operands")
    try:
        return float(words[i + 1].rstrip(",;")), float(words[i + 2].rstrip(",;)"))
    except (IndexError, ValueError):
        return None


def check(claim) -> str | None:
    """Why the row breaks the rule (None if it keeps it): an unknown rule, a tolerance of the wrong
    kind, or a band that differs from the rule's without ``departs from rule:`` in ``tol_reason``."""
    rule = claim.tol_rule
    if rule not in RULES:
        return f"tol_rule {rule!r} not in {RULES}"
    op = claim.tolerance.split(":")[0]
    departs = claim.tol_reason.startswith(DEPARTS)
    kinds = {"as-worded": ("lt", "le", "gt", "ge", "range"), "ordinal": ("gt", "lt"),
             "derived": ("lt", "le", "gt", "ge", "range", "abs", "rel")}
    if rule in kinds and op not in kinds[rule] and not departs:
        return f"tol_rule {rule} with a {op!r} tolerance"
    if rule == "ordinal" and claim.tolerance not in ("gt:0", "lt:0") and not departs:
        return "an ordinal claim is checked as gt:0 or lt:0 (the sign of the difference)"
    want = derived(claim)
    if rule == "printed-difference" and want is None:
        return "printed-difference needs 'operands a b' in tol_reason"
    if want is not None and not _same(want, claim.tolerance) and not departs:
        return f"tol_rule {rule} gives {want}, the row has {claim.tolerance} without '{DEPARTS} ...' in tol_reason"
    if rule == "printed" and not math.isfinite(claim.paper_value):
        return "tol_rule printed needs a paper_value"
    return None


def _same(a: str, b: str) -> bool:
    (oa, va), (ob, vb) = parse_tolerance(a), parse_tolerance(b)
    return oa == ob and len(va) == len(vb) and all(math.isclose(x, y, rel_tol=1e-9) for x, y in zip(va, vb))


def floor(reference: float) -> float:
    """The numerical-noise floor around ``reference`` (see the module doc)."""
    return NOISE_FLOOR * max(1.0, abs(reference))
