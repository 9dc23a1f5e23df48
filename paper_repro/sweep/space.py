"""The declared reconstruction space (``paper_repro/space.toml``), readings and designs.

A *reading* is a frozen, hashable assignment axis -> option over every declared axis.
Its id is a stable hash (sha256 of the sorted ``axis=option`` lines, 12 hex digits),
independent of Python's hash seed and of the axis order in the file.

Designs (all deterministic):

* ``oat``: the literal reading, then one axis at a time away from it (every declared
  option of every axis, implemented or not: the unimplemented ones are reported as
  declared-not-run, never dropped);
* ``factorial``: the full factorial over the named axes (others literal);
* ``random``: ``n`` seeded samples of the implemented part of the space (options that run
  on none of their axis's jobs stay literal; an option that runs on some jobs only is
  sampled and reported as declared-not-run on the others).
"""
from __future__ import annotations

import hashlib
import itertools
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.errors import InvalidParameter
from paper_repro.gitstate import blob_hash, dirty
from paper_repro.sweep.calset import load as load_calset

__all__ = ["SPACE_FILE", "Axis", "Space", "Reading", "load_space", "oat", "factorial", "random_design",
           "blob_hash", "dirty", "CALSET_FILE", "AVIC_AXES", "JOBS", "Incompatible"]

SPACE_FILE = Path(__file__).resolve().parents[1] / "space.toml"
CALSET_FILE = Path(__file__).resolve().with_name("calibration_set.toml")
#: the sweep jobs an axis can move (scenario/backend)
JOBS = ("fig10/force1d", "fig10/reference", "fig8_9/reference", "grinding/reference")
#: the default factorial: the AVIC axes with avic_outputs (issue 20).  activation and rate_unit stay one at a
#: time (with activation the factorial has 522 runnable readings and claims_by_reading.csv grows to ~7 MB;
#: rate_unit would double every press run); their option pairs with the others are listed in not_run.csv
#: (paper_repro/sweep/coverage.py) unless the optuna study ran them
AVIC_AXES = ("avic_eta", "avic_start", "avic_input", "avic_loss", "avic_outputs")


@dataclass(frozen=True)
class Axis:
    name: str
    title: str
    options: tuple
    literal: str
    jobs: tuple
    implemented: bool
    not_implemented: tuple  # ((option or option@job, reason), ...)
    claims: tuple
    evidence: tuple  # ((option, where, quote, reading), ...)
    reason: str = ""

    def runnable(self, option: str, job: str) -> bool:
        """Can ``option`` be run on ``job`` (the literal option always can)?"""
        if option == self.literal:
            return True
        if not self.implemented:
            return False
        blocked = dict(self.not_implemented)
        return option not in blocked and f"{option}@{job}" not in blocked

    def why_not(self, option: str, job: str) -> str:
        blocked = dict(self.not_implemented)
        return blocked.get(option) or blocked.get(f"{option}@{job}") or self.reason or "not implemented"


@dataclass(frozen=True)
class Reading:
    """A frozen assignment axis -> option (sorted by axis name)."""

    items: tuple

    @classmethod
    def of(cls, mapping: dict) -> Reading:
        return cls(tuple(sorted((str(k), str(v)) for k, v in mapping.items())))

    def __getitem__(self, axis: str) -> str:
        return dict(self.items)[axis]

    def as_dict(self) -> dict:
        return dict(self.items)

    @property
    def rid(self) -> str:
        return digest("\n".join(f"{k}={v}" for k, v in self.items))

    def replace(self, **changes) -> Reading:
        d = self.as_dict()
        d.update(changes)
        return Reading.of(d)


def digest(text: str, n: int = 12) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:n]


@dataclass(frozen=True)
class Incompatible:
    """Options of several axes that no declared law combines (``[[incompatible]]`` in space.toml):
    a reading holding one listed option of *every* axis of ``options`` does not run, with ``reason``."""

    options: tuple  # ((axis, (option, ...)), ...)
    reason: str

    def blocks(self, reading: Reading) -> bool:
        return all(reading[a] in opts for a, opts in self.options)

    def entry(self, reading: Reading) -> tuple[str, str, str]:
        return ("+".join(a for a, _ in self.options), "+".join(reading[a] for a, _ in self.options), self.reason)


@dataclass(frozen=True)
class Space:
    axes: tuple
    calibration: tuple  # ((claim_id, plant), ...): the pre-registered calibration rows (calset.py)
    calibration_reason: str
    incompatible: tuple = ()

    def axis(self, name: str) -> Axis:
        for a in self.axes:
            if a.name == name:
                return a
        raise InvalidParameter("axis", name, "one of " + ", ".join(a.name for a in self.axes))

    @property
    def names(self) -> tuple:
        return tuple(a.name for a in self.axes)

    def literal(self) -> Reading:
        return Reading.of({a.name: a.literal for a in self.axes})

    def check(self, reading: Reading) -> Reading:
        d = reading.as_dict()
        if set(d) != set(self.names):
            raise InvalidParameter("reading", sorted(set(d) ^ set(self.names)), "every declared axis exactly once")
        for k, v in d.items():
            if v not in self.axis(k).options:
                raise InvalidParameter(f"reading[{k}]", v, "one of " + ", ".join(self.axis(k).options))
        return reading

    def deviations(self, reading: Reading) -> dict:
        """axis -> option where ``reading`` leaves the literal reading."""
        lit = self.literal().as_dict()
        return {k: v for k, v in reading.items if lit[k] != v}

    def not_run(self, reading: Reading, job: str) -> list[tuple[str, str, str]]:
        """(axis, option, reason) that stop ``reading`` from running on ``job``."""
        out = []
        for k, v in self.deviations(reading).items():
            a = self.axis(k)
            if job in a.jobs and not a.runnable(v, job):
                out.append((k, v, a.why_not(v, job)))
        for inc in self.incompatible:
            if inc.blocks(reading) and any(job in self.axis(a).jobs for a, _ in inc.options):
                out.append(inc.entry(reading))
        return out

    def projection(self, reading: Reading, job: str) -> Reading:
        """The part of ``reading`` that can move ``job`` (other axes at their literal option)."""
        lit = self.literal().as_dict()
        return Reading.of({a.name: (reading[a.name] if job in a.jobs else lit[a.name]) for a in self.axes})


def _axis(raw: dict) -> Axis:
    name = raw.get("name", "?")
    for key in ("name", "title", "options", "literal", "jobs", "implemented", "claims", "evidence"):
        if key not in raw:
            raise InvalidParameter(f"space.toml axis {name}", key, "a declared key")
    opts = tuple(str(o) for o in raw["options"])
    if not 2 <= len(opts) <= 5 or len(set(opts)) != len(opts):
        raise InvalidParameter(f"axis {name}.options", opts, "2-5 distinct options")
    if raw["literal"] not in opts:
        raise InvalidParameter(f"axis {name}.literal", raw["literal"], "one of its options")
    for j in raw["jobs"]:
        if j not in JOBS:
            raise InvalidParameter(f"axis {name}.jobs", j, "one of " + ", ".join(JOBS))
    ev = []
    for o in opts:
        e = raw["evidence"].get(o)
        if not e or not e.get("quote") or not e.get("where"):
            raise InvalidParameter(f"axis {name}.evidence", o, "where + quote for every option")
        ev.append((o, e["where"], e["quote"], e.get("reading", "")))
    if not raw["implemented"] and not raw.get("reason"):
        raise InvalidParameter(f"axis {name}.reason", "", "a reason when implemented = false")
    ni = tuple(sorted(raw.get("not_implemented", {}).items()))
    for key, _ in ni:
        if key.split("@")[0] not in opts:
            raise InvalidParameter(f"axis {name}.not_implemented", key, "an option (or option@job)")
    return Axis(name, raw["title"], opts, str(raw["literal"]), tuple(raw["jobs"]), bool(raw["implemented"]), ni,
                tuple(raw["claims"]), tuple(ev), raw.get("reason", ""))


def load_space(path: Path | str = SPACE_FILE, calset: Path | str = CALSET_FILE) -> Space:
    with open(path, "rb") as f:
        raw = tomllib.load(f)
    cal = load_calset(calset)
    axes = tuple(_axis(a) for a in raw["axis"])
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise InvalidParameter("space.toml", names, "unique axis names")
    return Space(axes, cal["rows"], cal["reason"],
                 tuple(_incompatible(raw_i, axes) for raw_i in raw.get("incompatible", [])))


def _incompatible(raw: dict, axes: tuple) -> Incompatible:
    by_name = {a.name: a for a in axes}
    opts = raw.get("options")
    if not isinstance(opts, dict) or len(opts) < 2 or not raw.get("reason"):
        raise InvalidParameter("space.toml incompatible", raw, "options = {axis = [option, ...], ...} over >= 2 axes "
                               "and a reason")
    for a, os_ in opts.items():
        if a not in by_name:
            raise InvalidParameter("space.toml incompatible.options", a, "a declared axis")
        for o in os_:
            if o not in by_name[a].options:
                raise InvalidParameter(f"space.toml incompatible.options.{a}", o, "one of its options")
    return Incompatible(tuple((a, tuple(os_)) for a, os_ in sorted(opts.items())), str(raw["reason"]))


# ------------------------------------------------------------------ designs
def oat(space: Space, axes=None) -> list[Reading]:
    lit = space.literal()
    out = [lit]
    for a in space.axes:
        if axes is not None and a.name not in axes:
            continue
        out += [lit.replace(**{a.name: o}) for o in a.options if o != a.literal]
    return out


def factorial(space: Space, axes) -> list[Reading]:
    lit = space.literal()
    ax = [space.axis(n) for n in axes]
    return [lit.replace(**dict(zip(axes, combo))) for combo in itertools.product(*(a.options for a in ax))]


def random_design(space: Space, n: int, seed: int, axes=None) -> list[Reading]:
    """``n`` distinct seeded samples of the runnable space (the literal reading first)."""
    rng = np.random.default_rng(seed)
    choices = []
    for a in space.axes:
        ok = [o for o in a.options if any(a.runnable(o, j) for j in a.jobs)] if (axes is None or a.name in axes) \
            else [a.literal]
        choices.append((a.name, ok))
    size = int(np.prod([len(c) for _, c in choices]))
    out, seen = [space.literal()], {space.literal()}
    while len(out) < min(n, size):
        r = Reading.of({k: c[int(rng.integers(len(c)))] for k, c in choices})
        if r not in seen:
            seen.add(r)
            out.append(r)
    return out[:n]
