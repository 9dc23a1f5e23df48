"""Seed ensembles of a run (``run --seeds N``; issue 19 item 1): which jobs repeat, the per-seed table,
the verdict over seeds.

* :func:`seeded_jobs`: the extra jobs of a run under a :class:`~paper_repro.seeds.SeedSet` -- every job
  whose scenario declares a seed stream (``@SUITE.add(seeds=...)``) once per seed index ``1..N-1``;
  a deterministic job runs once (index 0, the main run).
* :func:`apply`: each claim row of the first seed gets ``n_seeds``, ``seed_fraction`` (the fraction
  of seeds whose value reproduces the claim), ``median``, ``p05``, ``p95`` (5-95 % range of the
  measured values over the seeds), ``first_seed_verdict`` and ``seeds`` (``deterministic`` or
  ``N seeds``); ``verdict`` becomes :func:`paper_repro.seeds.ensemble_verdict` of the per-seed
  verdicts (with one seed, the first seed's verdict).  ``measured`` and ``trace`` stay the first
  seed's: only the first seed's traces are stored.
* :func:`seed_table`: every seed's measured value and verdict, one row per (claim row, seed index):
  ``seeds.csv``.
"""
from __future__ import annotations

import math

from paper_repro import seeds as sd
from paper_repro.measure import TRACE_SUFFIX
from paper_repro.registry import load_claims
from paper_repro.verdict import judge

__all__ = ["seeded_jobs", "seed_groups", "apply", "seed_table", "SEED_COLUMNS", "ROW_COLUMNS", "row_key"]

SEED_COLUMNS = ("claim_id", "backend", "variant", "trace", "seed_index", "network_seed", "sensor_seed", "measured",
                "verdict")
ROW_COLUMNS = ("n_seeds", "seed_fraction", "median", "p05", "p95", "first_seed_verdict", "seeds")


def row_key(m) -> tuple:
    """What identifies a claim row across seeds: (claim, plant, variant, trace name)."""
    return (m.claim_id, m.backend, m.variant, m.trace)


def seeded_jobs(todo, seedset, registry) -> list[tuple]:
    """[(job, Draw)] of the seed indices 1..N-1 of every stochastic job of ``todo``."""
    if seedset is None or seedset.n <= 1:
        return []
    out = []
    for job in todo:
        if registry[job[0]].seeds:
            out += [(job, d) for d in seedset.draws()[1:]]
    return out


def seed_groups(todo, seedset, registry, chunks: int = 1) -> list[list[tuple]]:
    """[[(job, Draw), ...], ...]: every job of ``todo`` with its seeds, the seeds of one stochastic job in at most
    ``chunks`` groups of consecutive indices (the first holds index 0, the main run).  A group runs in one
    process (``pipeline._worker_seeds``), so the sub-runs that draw from no seed stream are computed once per
    group (:mod:`paper_repro.shared_runs`); ``chunks`` (the executor's workers) keeps the groups spread over
    the workers.  A deterministic job, or a run without ``--seeds``, is a group of one (index 0)."""
    later = {}
    for job, d in seeded_jobs(todo, seedset, registry):
        later.setdefault(id(job), []).append(d)
    out = []
    for job in todo:
        draws = [sd.FIRST] + later.get(id(job), [])
        k = max(1, min(int(chunks), len(draws)))
        size = -(-len(draws) // k)
        out += [[(job, d) for d in draws[i:i + size]] for i in range(0, len(draws), size)]
    return out


def _fmt(v) -> str:
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else repr(float(v))


def _values(results) -> dict:
    """{row key: value} of one seed's job results."""
    out = {}
    for res in results:
        for r in res["rows"]:
            if r["m"].claim_id:
                out[row_key(r["m"])] = r["value"]
    return out


def _by_seed(first, seed_results) -> dict:
    """{row key: [(Draw, value), ...]} over seed index 0 (``first``) and every later seed run."""
    per: dict = {}
    for res in first:
        for r in res["rows"]:
            if r["m"].claim_id:
                per.setdefault(row_key(r["m"]), []).append((sd.FIRST, r["value"]))
    for res in seed_results:
        for k, v in _values([res]).items():
            if k in per:
                per[k].append((res["draw"], v))
    for v in per.values():
        v.sort(key=lambda dv: dv[0].index)
    return per


def apply(rows, first, seed_results, claims=None) -> list[dict]:
    """``rows`` (pipeline.claim_rows of the first seed) with the ensemble columns; see the module doc."""
    claims = {c.claim_id: c for c in (load_claims() if claims is None else claims)}
    per = _by_seed(first, seed_results)
    out = []
    for row in rows:
        key = (row["claim_id"], row["backend"], row["variant"], _trace_name(row["trace"]))
        draws = per.get(key)
        row = dict(row)
        if not draws or row["verdict"] == "not-simulable":
            out.append({**row, "n_seeds": "", "seed_fraction": "", "median": "", "p05": "", "p95": "",
                        "first_seed_verdict": row["verdict"], "seeds": ""})
            continue
        c = claims[row["claim_id"]]
        vals = [v for _, v in draws]
        verdicts = [judge(c, math.nan if v is None else v) for v in vals]
        s = sd.summary(vals, verdicts)
        label = row["verdict"].partition(":")[0] if row["verdict"].startswith("other-robot:") else ""
        v = s["verdict"]
        out.append({**row, "n_seeds": s["n_seeds"], "seed_fraction": _fmt(s["seed_fraction"]),
                    "median": _fmt(s["median"]), "p05": _fmt(s["p05"]), "p95": _fmt(s["p95"]),
                    "first_seed_verdict": row["verdict"], "verdict": f"{label}:{v}" if label else v,
                    "seeds": f"{len(draws)} seed(s)" if _stochastic(row, first) else "deterministic"})
    return out


def _stochastic(row, first) -> bool:
    for res in first:
        if any(r["m"].claim_id == row["claim_id"] and r["m"].backend == row["backend"] for r in res["rows"]):
            return bool((res.get("info") or {}).get("seed_streams"))
    return False


def _trace_name(path: str) -> str:
    name = path.rpartition("/")[2]
    return name[: -len(TRACE_SUFFIX)] if name.endswith(TRACE_SUFFIX) else name


def seed_table(first, seed_results, claims=None) -> list[dict]:
    """One row per (claim row, seed index): the seeds used, the measured value and its verdict."""
    claims = {c.claim_id: c for c in (load_claims() if claims is None else claims)}
    out = []
    for (cid, be, variant, trace), draws in sorted(_by_seed(first, seed_results).items()):
        c = claims.get(cid)
        if c is None:
            continue
        for d, v in draws:
            s = d.as_dict()
            out.append({"claim_id": cid, "backend": be, "variant": variant, "trace": trace, "seed_index": d.index,
                        "network_seed": s["network"], "sensor_seed": s["sensor"], "measured": _fmt(v),
                        "verdict": judge(c, math.nan if v is None else v)})
    return out
