"""Declared, deterministic calibration of the parameters the paper leaves open.

Calibrated (force loop only): the target impedance ``b`` (damping) and ``k``
(stiffness) shared by AIC and by the initial AVIC impedance (the paper's "identical
initial impedance parameters"), and the initial environment estimates ``x_e0`` and
``k_e0`` of (57) (the paper gives none of them).
Calibration subset (and nothing else): the AIC curve of Fig. 10a, its maximum force
(20.76 N) and settling time (0.63 s); claims ``fig10a.aic.max`` and
``fig10a.aic.settling`` (role ``calibrate`` in claims.csv).  ``fig10a.aic.overshoot``
is a function of the maximum (role ``calibrate-derived``) and is not used to
validate.  Every other Fig. 10 number validates.

Method: exhaustive grid (below), objective
``J = ((max - 20.76)/20.76)^2 + ((settling - 0.63)/0.63)^2`` on the 1-DOF plant
(ideal servo, 0.2 ms), one grid per gain convention of (57) (``inverse`` = the
literal Gamma = P^-1, ``direct`` = Gamma = P); the best point is cached in
``paper_repro/data/calibration.json``.  ``python -m paper_repro calibrate``
recomputes it.  Everything else open (NFTSMC m, n, h, kappa, phi; DOB gain; SMC c;
the network, Table 1) keeps its documented a-priori default: not calibrated.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
from pathlib import Path

from core import metrics
from core._io import write_json
from core.errors import HfpcError
from core.force.params import EstimatorParams, ImpedanceParams
from paper_repro.scenarios.fig10_1d import fig10_scenario

__all__ = ["GRID", "SUBSET", "objective", "calibrate", "load", "verify", "CAL_FILE", "CalibrationError", "SCHEMA"]

CAL_FILE = Path(__file__).parent / "data" / "calibration.json"
GRID = {"b": (10.0, 15.0, 20.0, 30.0, 45.0, 60.0, 90.0), "k": (10.0, 25.0, 50.0, 100.0, 200.0),
        "x_e0": (0.045, 0.048, 0.050, 0.052, 0.054), "k_e0": (2000.0, 3000.0, 4000.0, 5000.0)}
SUBSET = {"fig10a.aic.max": 20.76, "fig10a.aic.settling": 0.63}
CONVENTIONS = ("inverse", "direct")
#: the plant the calibration is fitted on (the Fig. 10a AIC run of the 1-DOF plant, fig10 scenario): a claim of
#: role calibrate / calibrate-derived is calibration there only, a validation on every other plant (issue 19)
PLANT = "force1d"


def _estimator(conv: str, x_e0: float, k_e0: float = 3000.0) -> EstimatorParams:
    return EstimatorParams(lambdas=(0.74, 4.26, 7.79), gain_convention=conv, x_e0=x_e0, k_e0=k_e0)


def aic_case_a(b: float, k: float, x_e0: float, conv: str, k_e0: float = 3000.0):
    """AIC trace of Fig. 10a (1-DOF) for one grid point."""
    scen = fig10_scenario("a", gain_convention=conv)
    ctrl = scen.controller("aic", impedance=ImpedanceParams(m=1.0, b=b, k=k), estimator=_estimator(conv, x_e0, k_e0))
    return scen.run(controller=ctrl)


def objective(b: float, k: float, x_e0: float, conv: str, k_e0: float = 3000.0) -> tuple[float, float, float]:
    df = aic_case_a(b, k, x_e0, conv, k_e0)
    t, f = df["t"].to_numpy(), df["f_e"].to_numpy()
    mx = metrics.peak(t, f)
    st = metrics.settling_time(t, f, 15.0, 0.0, 0.02)
    st_j = st if math.isfinite(st) else 10.0
    J = ((mx - SUBSET["fig10a.aic.max"]) / SUBSET["fig10a.aic.max"]) ** 2 + (
        (st_j - SUBSET["fig10a.aic.settling"]) / SUBSET["fig10a.aic.settling"]) ** 2
    return J, mx, st


def calibrate(grid: dict | None = None, progress=None) -> dict:
    grid = GRID if grid is None else grid
    out = {"subset": SUBSET, "grid": {k: list(v) for k, v in grid.items()},
           "objective_definition": "((max-20.76)/20.76)^2 + ((settling-0.63)/0.63)^2, AIC, Fig. 10a, 1-DOF",
           "command": "python -m paper_repro calibrate", "fixed": {"m": 1.0, "b_e0": 0.0},
           "conventions": {}}
    for conv in CONVENTIONS:
        best = None
        for b, k, x0, ke0 in itertools.product(grid["b"], grid["k"], grid["x_e0"], grid["k_e0"]):
            J, mx, st = objective(b, k, x0, conv, ke0)
            if progress:
                progress()
            if best is None or J < best["objective"]:
                best = {"b": b, "k": k, "x_e0": x0, "k_e0": ke0, "objective": J, "max": mx, "settling": st}
        out["conventions"][conv] = best
    return out


def save(cal: dict, path: Path = CAL_FILE) -> None:
    write_json(path, cal)


class CalibrationError(HfpcError, ValueError):
    """calibration.json is unreadable or does not match :data:`SCHEMA`; names the file and the field."""

    def __init__(self, path, field: str, problem: str) -> None:
        self.path, self.field = str(path), field
        super().__init__(f"{path}: field {field!r}: {problem} (recompute it with `python -m paper_repro calibrate`)")


_POS = ("number", 0.0, None)  # (type, exclusive lower bound, upper bound)
_POINT = {"b": _POS, "k": _POS, "x_e0": _POS, "k_e0": _POS, "objective": ("number", None, None),
          "max": ("number", None, None), "settling": ("number_or_inf", None, None)}
#: Every field calibration.json must hold, with its type and range (a point's values are > 0).
SCHEMA = {"subset": "subset", "grid": "grid", "objective_definition": "str", "command": "str",
          "fixed": {"m": _POS, "b_e0": ("number", None, None)},
          "conventions": {conv: _POINT for conv in CONVENTIONS}}


def _number(path, field, v, spec) -> None:
    kind, lo, hi = spec
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise CalibrationError(path, field, f"expected a number, got {v!r}")
    if not math.isfinite(v) and not (kind == "number_or_inf" and v == math.inf):
        raise CalibrationError(path, field, f"expected a finite number, got {v!r}")
    if lo is not None and not v > lo:
        raise CalibrationError(path, field, f"expected > {lo:g}, got {v!r}")


def validate(cal, path="calibration.json") -> dict:
    """Check ``cal`` against :data:`SCHEMA`; raise :class:`CalibrationError` naming the file and field."""
    if not isinstance(cal, dict):
        raise CalibrationError(path, "<top level>", f"expected a JSON object, got {type(cal).__name__}")
    for key, spec in SCHEMA.items():
        if key not in cal:
            raise CalibrationError(path, key, "missing")
        v = cal[key]
        if spec == "str":
            if not isinstance(v, str):
                raise CalibrationError(path, key, f"expected a string, got {v!r}")
        elif spec == "subset":
            if v != SUBSET:
                raise CalibrationError(path, key, f"expected {SUBSET} (the declared calibration subset), got {v!r}")
        elif spec == "grid":
            if not isinstance(v, dict) or set(v) != set(GRID):
                raise CalibrationError(path, key, f"expected an object with keys {sorted(GRID)}, got {v!r}")
            for g, vals in v.items():
                if not isinstance(vals, list) or not vals:
                    raise CalibrationError(path, f"{key}.{g}", f"expected a non-empty list, got {vals!r}")
                for i, x in enumerate(vals):
                    _number(path, f"{key}.{g}[{i}]", x, _POS)
        else:
            if not isinstance(v, dict):
                raise CalibrationError(path, key, f"expected a JSON object, got {v!r}")
            for sub, sspec in spec.items():
                if sub not in v:
                    raise CalibrationError(path, f"{key}.{sub}", "missing")
                if isinstance(sspec, dict):
                    if not isinstance(v[sub], dict):
                        raise CalibrationError(path, f"{key}.{sub}", f"expected a JSON object, got {v[sub]!r}")
                    for f, fspec in sspec.items():
                        if f not in v[sub]:
                            raise CalibrationError(path, f"{key}.{sub}.{f}", "missing")
                        _number(path, f"{key}.{sub}.{f}", v[sub][f], fspec)
                else:
                    _number(path, f"{key}.{sub}", v[sub], sspec)
    return cal


_VERIFIED: dict[str, dict] = {}  # sha256 of the file -> stale conventions found by verify()


def _read(path: Path) -> tuple[dict, str]:
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise CalibrationError(path, "<file>", f"cannot be read ({exc.strerror or exc})") from None
    if not raw.strip():
        raise CalibrationError(path, "<file>", "is empty")
    try:
        cal = json.loads(raw)
    except (ValueError, UnicodeDecodeError) as exc:
        raise CalibrationError(path, "<file>", f"is not valid JSON ({exc})") from None
    return validate(cal, path), hashlib.sha256(raw).hexdigest()


def load(path: Path | None = None) -> dict:
    """The validated calibration; if :func:`verify` found it stale in this process, ``cal['stale']`` says how."""
    cal, digest = _read(CAL_FILE if path is None else path)
    if _VERIFIED.get(digest):
        cal["stale"] = _VERIFIED[digest]
    return cal


def verify(path: Path | None = None) -> dict:
    """Recompute the objective at each stored point; return ``{convention: why}`` for every stale one.

    Stale: the point is not on the stored grid, or the recomputed objective, maximum or settling
    time differs from the stored one (the computation is deterministic, so they must be equal).
    """
    cal, digest = _read(CAL_FILE if path is None else path)
    stale = {}
    for conv, c in cal["conventions"].items():
        off = [f for f in ("b", "k", "x_e0", "k_e0") if c[f] not in cal["grid"][f]]
        J, mx, st = objective(c["b"], c["k"], c["x_e0"], conv, c["k_e0"])
        if off or (J, mx, st) != (c["objective"], c["max"], c["settling"]):
            stale[conv] = {"off_grid": off, "stored_objective": c["objective"], "recomputed_objective": J,
                           "recomputed_max": mx, "recomputed_settling": st}
    _VERIFIED[digest] = stale
    return stale


def params(cal: dict, conv: str) -> tuple[ImpedanceParams, EstimatorParams]:
    c = cal["conventions"][conv]
    return ImpedanceParams(m=1.0, b=c["b"], k=c["k"]), _estimator(conv, c["x_e0"], c.get("k_e0", 3000.0))
