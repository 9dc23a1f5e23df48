"""Up-front checks of ``python -m paper_repro`` arguments (before any job runs).

Every check raises :class:`CliError` (an :class:`core.errors.HfpcError`) with a
one-line message; the CLI prints it and exits 2 without a traceback.
"""
from __future__ import annotations

import csv
import json
import os
import signal
import tempfile
from pathlib import Path

import backends
from core.errors import HfpcError
from paper_repro.registry import load_claims

__all__ = ["CliError", "positive_jobs", "check_backends", "check_out_dir", "check_report_dir", "coverage_of",
           "refuse_shrinking", "zero_job_plants", "missing_plants", "compare_to_baseline", "missing_claim_rows",
           "sigterm_as_interrupt", "make_world_readable", "read_claims_csv", "REPO_RESULTS"]

REPO_RESULTS = Path(__file__).resolve().parents[1] / "results"


class CliError(HfpcError, ValueError):
    """A command-line argument cannot be used; the message says which and why."""


def positive_int(option: str):
    """argparse ``type=`` for an option that takes an integer >= 1 (``--jobs``, ``--seeds``), naming it."""
    import argparse

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid {option}={text!r}: allowed an integer >= 1") from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"invalid {option}={v}: allowed an integer >= 1")
        return v

    parse.__name__ = option.lstrip("-")  # argparse names the type in its own messages
    return parse


positive_jobs = positive_int("--jobs")


def check_backends(names) -> list[str] | None:
    """Each requested 6-DOF backend exists (else ``UnknownBackend`` with a hint) and is installed
    (else ``BackendNotInstalled`` naming the pip extra).  Returns the list (duplicates removed) or None."""
    if not names:
        return None
    out = []
    for n in names:
        s = backends.spec(n)  # UnknownBackend with "Did you mean ...?"
        if n not in backends.available():
            raise backends.BackendNotInstalled(s.name, s.module, s.extra)
        if n not in out:
            out.append(n)
    return out


def _first_existing_ancestor(p: Path) -> Path:
    for a in (p, *p.parents):
        if os.path.lexists(a):
            return a
    return Path(".")


def _probe_writable(d: Path, what: str) -> None:
    try:
        fd, name = tempfile.mkstemp(prefix=".hfpc-write-probe-", dir=d)
    except OSError as exc:
        raise CliError(f"{what} {str(d)!r} is not writable ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(name)


def check_out_dir(out: str) -> Path:
    """``--out`` of ``run``: non-empty; not an existing file; no file among its ancestors; writable."""
    if out is None or not str(out).strip():
        raise CliError("invalid --out='': give a directory path (e.g. --out results)")
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise CliError(f"--out {out!r} is an existing file, not a directory; refusing to replace it")
    anc = _first_existing_ancestor(p.parent if not p.exists() else p)
    if not anc.is_dir():
        raise CliError(f"--out {out!r} lies under {str(anc)!r}, which is a file, not a directory")
    # the run writes a temp folder next to OUT, then swaps it in: the parent must be writable
    parent = p.parent if p.exists() else anc
    _probe_writable(parent, "the directory holding --out")
    if p.exists():
        _probe_writable(p, "--out")
    return p


def check_report_dir(out: str) -> Path:
    """``--out`` of ``report``: an existing results folder holding claims.csv and run.json."""
    if out is None or not str(out).strip():
        raise CliError("invalid --out='': give the results directory of an earlier run")
    p = Path(out)
    if not p.exists():
        raise CliError(f"--out {out!r} does not exist; run `python -m paper_repro run --out {out}` first")
    if not p.is_dir():
        raise CliError(f"--out {out!r} is a file, not a results directory")
    for f in ("claims.csv", "run.json"):
        if not (p / f).is_file():
            raise CliError(f"--out {out!r} holds no {f}: not a results directory of `python -m paper_repro run`")
    _probe_writable(p, "--out")
    return p


def coverage_of(out: Path) -> set[str]:
    """Jobs (``scenario/plant/part``) whose results an existing results folder holds (from run.json)."""
    rj = Path(out) / "run.json"
    if not rj.is_file():
        return set()
    try:
        with open(rj) as f:
            return set(json.load(f).get("job_seconds", {}))
    except (OSError, ValueError):
        return set()


OWN_RESULTS = REPO_RESULTS.with_name("results-run")  # where a default run that cannot recompute results/ writes


def seeds_of(out: Path) -> int:
    """The seed count of the ensemble an existing results folder holds (the largest ``n_seeds`` of its
    claims.csv; 1 for a folder without seed columns or without claims.csv)."""
    p = Path(out) / "claims.csv"
    if not p.is_file():
        return 1
    try:
        ns = [int(r["n_seeds"]) for r in read_claims_csv(p) if str(r.get("n_seeds") or "").isdigit()]
    except (OSError, ValueError, KeyError):
        return 1
    return max(ns, default=1)


def would_shrink(out: Path, planned, seeds: int = 1) -> bool:
    """True when ``out`` holds results of jobs ``planned`` does not run, or a larger seed ensemble than this
    run's ``seeds`` (replacing it would lose them)."""
    return bool(coverage_of(out) - {"/".join(j[:3]) for j in planned}) or seeds_of(out) > seeds


def refuse_shrinking(out: Path, planned: list[tuple[str, str, str]], force: bool, seeds: int = 1) -> None:
    """Refuse to replace a results folder that covers jobs this run does not run, or holds a larger seed
    ensemble than this run's ``seeds``, unless ``--force``."""
    out = Path(out)
    if not force and out.is_dir() and any(out.iterdir()) and not (out / "run.json").is_file():
        raise CliError(f"--out {str(out)!r} is a non-empty directory that is not a results folder (no run.json); "
                       "the run would replace it as a whole: give a new or results directory, or --force")
    have = coverage_of(out)
    lost = sorted(have - {"/".join(j) for j in planned})
    if lost and not force:
        more = f" and {len(lost) - 4} more" if len(lost) > 4 else ""
        raise CliError(f"--out {str(out)!r} holds results this run would not recompute ({', '.join(lost[:4])}{more}); "
                       "use another --out for a subset run, or --force to replace them")
    held = seeds_of(out) if out.is_dir() else 1
    if held > seeds and not force:
        raise CliError(f"--out {str(out)!r} holds a {held}-seed ensemble (n_seeds in its claims.csv); this run has "
                       f"{seeds} seed(s) and would lose it: give --seeds {held}, another --out, or --force")


def zero_job_plants(requested, planned) -> list[str]:
    """Requested plants for which the plan has no job (e.g. ``--figure fig3 --backend dart``)."""
    if not requested:
        return []
    have = {j[1] for j in planned}
    return [b for b in requested if b not in have]


def missing_plants(requested, rows) -> list[str]:
    if not requested:
        return []
    have = {r["backend"] for r in rows}
    return [b for b in requested if b not in have]


def read_claims_csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _key(r) -> tuple[str, str, str]:
    return r["claim_id"], r["backend"], r["variant"]


def compare_to_baseline(rows, baseline, planned) -> list[str]:
    """Two-way regression check against a baseline claims.csv (the last committed run).

    A row present in both whose verdict differs (in either direction) fails; a baseline row of a
    job this run ran (same scenario module and plant) that has no fresh row fails.  Returns messages.
    """
    module_of = {c.claim_id: _module(c.scenario) for c in load_claims()}
    fresh = {_key(r): r for r in rows}
    ran = {(j[0], j[1]) for j in planned}
    msgs = []
    for b in baseline:
        k = _key(b)
        if k in fresh:
            f = fresh[k]
            if f["verdict"] != b["verdict"]:
                msgs.append(f"{k[0]} on {k[1]} ({k[2] or 'primary'}): verdict {b['verdict']} in the baseline, now "
                            f"{f['verdict']} (measured {f['measured'] or '-'}, baseline {b['measured'] or '-'})")
        elif (module_of.get(k[0]), k[1]) in ran:
            msgs.append(f"{k[0]} on {k[1]} ({k[2] or 'primary'}): in the baseline, but this run produced no row")
    return msgs


def _module(scenario: str) -> str:
    if scenario.startswith("fig10"):
        return "fig10"
    return {"latency": "grinding"}.get(scenario, scenario)


def missing_claim_rows(rows, planned) -> list[str]:
    """Registered simulable claims of the scenario modules this run ran that produced no row."""
    mods = {j[0] for j in planned}
    have = {r["claim_id"] for r in rows}
    return [c.claim_id for c in load_claims()
            if c.simulable and c.scenario != "none" and _module(c.scenario) in mods and c.claim_id not in have]


def sigterm_as_interrupt() -> None:
    """SIGTERM raises KeyboardInterrupt in the main process (so the temp folder is removed as on
    Ctrl-C); a forked worker that inherits the handler exits quietly instead."""
    main_pid = os.getpid()

    def handler(signum, frame):
        if os.getpid() != main_pid:
            os._exit(128 + signum)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second SIGTERM during clean-up is ignored
        raise KeyboardInterrupt("SIGTERM")

    signal.signal(signal.SIGTERM, handler)


def make_world_readable(out: Path) -> None:
    """mkdtemp creates 0700; a results folder is published: 0777 & ~umask (0755 by default)."""
    um = os.umask(0)
    os.umask(um)
    for d in (Path(out), *(p for p in Path(out).rglob("*") if p.is_dir())):
        os.chmod(d, 0o777 & ~um)
