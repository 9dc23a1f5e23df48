"""The pre-registered calibration set of the sweep: drawn by a committed rule with a committed seed.

``calibration_set.toml`` holds the rule's parameters (``seed``, ``fraction``) and the rows it gives
(``rows = ["claim_id@plant", ...]``); :func:`draw` re-draws them from the rule, and a test checks that
the committed rows are exactly the draw.  Editing the file by hand, or a new claim row in
claims.csv, makes that test fail until the set is re-drawn (``python -m paper_repro.sweep.calset
--write``) and committed before the next sweep.

The rule (:func:`draw`):

1. Universe: every validation row (claim, plant) the sweep measures: each sweep job (scenario,
   plant) of :meth:`paper_repro.scenarios.Suite.job_parts` on the sweep's plants, each simulable
   claim of role ``validate`` that scenario declares.
2. Strata: the claim family (the ``scenario`` column of claims.csv: fig3, fig7, fig8_9, fig10a,
   fig10b, fig10c, fig10d, fig10all, grinding).  A family gets ``fraction`` of its rows, rounded
   by largest remainder so that the set has ``round(fraction * N)`` rows (ties: family name).
3. Within a family, cells (law group x plant; law group ``avic`` when the claim id names AVIC or
   the AIC -> AVIC reduction, else ``other``) share the family's quota by largest remainder (ties:
   cell name), so that AVIC rows and both plants are drawn where the family has them.
4. Within a cell, rows sorted by claim id are permuted by ``numpy.random.default_rng(seed)``
   (one generator, cells visited in sorted order); the first ``quota`` rows are taken.

The objective that chooses a reading on these rows is in :mod:`paper_repro.sweep.holdout`.
"""
from __future__ import annotations

import argparse
import math
import tomllib
from pathlib import Path

import numpy as np

from core.errors import InvalidParameter
from paper_repro import scenarios
from paper_repro.registry import load_claims

__all__ = ["universe", "draw", "load", "family", "law_group", "render", "PLANTS"]

CALSET_FILE = Path(__file__).resolve().with_name("calibration_set.toml")
PLANTS = ("force1d", "reference", "model")


def family(claim) -> str:
    """The claim family of a claim (its ``scenario`` column; the Fig. 10 comparisons are ``fig10all``)."""
    return claim.scenario


def law_group(claim_id: str) -> str:
    return "avic" if (".avic" in claim_id or ".reduction." in claim_id) else "other"


def universe(claims=None, plants=PLANTS) -> list[tuple[str, str]]:
    """Every validation row (claim_id, plant) of the sweep's jobs, sorted."""
    byid = {c.claim_id: c for c in (claims if claims is not None else load_claims())}
    reg = scenarios.registry()
    out = set()
    for mod, be, _ in reg.job_parts().values():
        if be not in plants:
            continue
        for cid in reg[mod].claims:
            c = byid.get(cid)
            if c is not None and c.simulable and c.role == "validate":
                out.add((cid, be))
    return sorted(out)


def _largest_remainder(sizes: dict, total: int) -> dict:
    n = sum(sizes.values())
    if n == 0:
        return {k: 0 for k in sizes}
    exact = {k: total * v / n for k, v in sizes.items()}
    q = {k: math.floor(x) for k, x in exact.items()}
    rest = total - sum(q.values())
    for k in sorted(sizes, key=lambda k: (-(exact[k] - q[k]), k))[:rest]:
        q[k] += 1
    return q


def draw(seed: int, fraction: float, claims=None, rows=None) -> list[tuple[str, str]]:
    """The calibration rows the rule gives for ``seed`` and ``fraction`` (sorted)."""
    if not 0.0 < float(fraction) < 1.0:
        raise InvalidParameter("fraction", fraction, "a fraction in (0, 1)")
    claims = claims if claims is not None else load_claims()
    byid = {c.claim_id: c for c in claims}
    rows = sorted(rows if rows is not None else universe(claims))
    fams = {}
    for cid, be in rows:
        fams.setdefault(family(byid[cid]), []).append((cid, be))
    quota = _largest_remainder({f: len(v) for f, v in fams.items()}, round(fraction * len(rows)))
    # every family of two or more rows calibrates at least one (a family the rounding leaves out could not
    # move its axes); a one-row family keeps its row for validation
    quota = {f: max(q, 1) if len(fams[f]) >= 2 else q for f, q in quota.items()}
    rng = np.random.default_rng(int(seed))
    out = []
    for f in sorted(fams):
        cells = {}
        for cid, be in fams[f]:
            cells.setdefault(f"{law_group(cid)}/{be}", []).append((cid, be))
        cq = _largest_remainder({k: len(v) for k, v in cells.items()}, quota[f])
        for k in sorted(cells):
            members = sorted(cells[k])
            perm = rng.permutation(len(members))
            out += [members[i] for i in perm[:cq[k]]]
    return sorted(out)


def load(path: Path | str = CALSET_FILE) -> dict:
    """{seed, fraction, rows: ((claim_id, plant), ...), objective, reason} of the committed file."""
    with open(path, "rb") as f:
        cal = tomllib.load(f)["calibration"]
    for key in ("seed", "fraction", "rows"):
        if key not in cal:
            raise InvalidParameter(f"{Path(path).name} [calibration]", key, "a declared key")
    rows = []
    for r in cal["rows"]:
        if r.count("@") != 1:
            raise InvalidParameter(f"{Path(path).name} rows", r, "claim_id@plant")
        cid, be = r.split("@")
        rows.append((cid, be))
    return {"seed": int(cal["seed"]), "fraction": float(cal["fraction"]), "rows": tuple(sorted(rows)),
            "objective": cal.get("objective", ""), "reason": cal.get("reason", "")}


HEADER = """# Pre-registered calibration set of the reconstruction sweep (issue 20 item 1).
# Drawn by the committed rule of paper_repro/sweep/calset.py with the seed below and committed
# before any sweep that uses it; `python -m paper_repro.sweep.calset --write` re-draws it, and
# paper_repro/tests/test_sweep_holdout.py checks that `rows` is exactly the draw.  The sweep's
# best reading (per plant, and overall) minimises the objective on these rows only; the held-out
# verdicts (paper_repro/sweep/holdout.py) choose each family's reading on the rows of the other
# families.  These rows stay validation rows of their own family's fold.
"""


def render(seed: int, fraction: float, rows) -> str:
    n = len(universe())
    lines = [HEADER, "[calibration]", f"seed = {int(seed)}", f"fraction = {float(fraction)!r}",
             f"# {len(rows)} of {n} validation rows ({100 * len(rows) / n:.1f} %)",
             "rows = ["] + [f'  "{c}@{b}",' for c, b in rows] + [
        "]",
        'objective = "sum over the rows of (1 - fraction of seeds reproducing it) + 0.1 x mean squashed distance '
        'outside the paper band (paper_repro/sweep/holdout.py::objective)"',
        'reason = "stratified by claim family (and law group x plant inside a family) so that AVIC, event, 6-DOF, '
        'position-loop and grinding axes can all be calibrated; 15-20 % of the validation rows"', ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="draw the calibration set from its committed rule")
    p.add_argument("--write", action="store_true", help="rewrite calibration_set.toml with the draw")
    a = p.parse_args(argv)
    cur = load()
    rows = draw(cur["seed"], cur["fraction"])
    text = render(cur["seed"], cur["fraction"], rows)
    if a.write:
        CALSET_FILE.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
