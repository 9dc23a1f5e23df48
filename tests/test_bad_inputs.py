"""Every bad input a user can give gets a clear, typed answer: one case per row of docs/BAD_INPUTS.md.

The table in ``docs/BAD_INPUTS.md`` is generated from :data:`CASES` (``PYTHONPATH=. python tests/test_bad_inputs.py``
rewrites it) and :func:`test_doc_table_is_generated_from_cases` fails when the two drift apart, so
every row names a test that exists and exercises exactly that input (the style of hypothesis'
``tests/cover/test_validation.py``).  CLI cases call ``paper_repro.cli.main`` in-process and
require the exit code, a message matching the pattern and no traceback; the cases that fail
up front run no job.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from _bad_faults import cases as _fault_cases
from _bad_surfaces import cases as _surface_cases

import backends
from backends.base import PlantDivergence, UnknownBackend
from core.errors import InvalidParameter, InvalidShape

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "BAD_INPUTS.md"


@dataclass(frozen=True)
class Case:
    id: str
    input: str
    happens: str
    run: Callable


def raises(exc, match, f, *a, **k):
    def run(mp, tmp):
        with pytest.raises(exc, match=match):
            f(*a, **k)
    return run


def cli(args, rc, match, setup=None, one_line=True):
    """Run ``python -m paper_repro ARGS`` in-process: exit code ``rc``, output matching ``match``,
    no traceback, and (for our own errors) a one-line message."""
    def run(mp, tmp):
        from paper_repro.cli import main

        if setup:
            setup(mp, tmp)
        argv = [a.format(tmp=tmp) for a in args]
        err, out = io.StringIO(), io.StringIO()
        with redirect_stderr(err), redirect_stdout(out):
            try:
                code = main(argv)
            except SystemExit as e:  # argparse
                code = e.code
        text = err.getvalue() + out.getvalue()
        assert code == rc, (code, text)
        assert re.search(match, text), text
        assert "Traceback" not in text
        if one_line:
            assert len(err.getvalue().strip().splitlines()) == 1, err.getvalue()
    return run


# ------------------------------------------------------------------ set-ups
def _covering(mp, tmp):
    """tmp/r looks like a full results folder (run.json lists jobs of every scenario)."""
    (tmp / "r").mkdir()
    (tmp / "r" / "run.json").write_text(json.dumps({"job_seconds": {"grinding/reference/grinding": 1.0,
                                                                    "fig3/model/fig3": 0.2}}))


def _no_mujoco(mp, tmp):
    mp.setattr(backends, "available", lambda: ["reference"])


def _cal_file(text):
    def setup(mp, tmp):
        from paper_repro import calibration

        p = tmp / "calibration.json"
        p.write_text(text)
        mp.setattr(calibration, "CAL_FILE", p)
    return setup


def _cal_text() -> str:
    from paper_repro import calibration

    return calibration.CAL_FILE.read_text()


def _cal_edit(path_keys, value) -> str:
    d = json.loads(_cal_text())
    o = d
    for k in path_keys[:-1]:
        o = o[k]
    if value is _DEL:
        del o[path_keys[-1]]
    else:
        o[path_keys[-1]] = value
    return json.dumps(d)


_DEL = object()


def _cal_load(text, match):
    def run(mp, tmp):
        from paper_repro import calibration

        p = tmp / "calibration.json"
        p.write_text(text() if callable(text) else text)
        with pytest.raises(calibration.CalibrationError, match=match) as ei:
            calibration.load(p)
        assert str(p) in str(ei.value)  # names the file
    return run


def _stale_b90(mp, tmp):
    from paper_repro import calibration

    p = tmp / "calibration.json"
    p.write_text(_cal_edit(["conventions", "inverse", "b"], 90.0))
    stale = calibration.verify(p)
    assert set(stale) == {"inverse"}
    assert stale["inverse"]["recomputed_objective"] != stale["inverse"]["stored_objective"]
    assert calibration.load(p)["stale"] == stale
    from paper_repro.report import render

    run = {"jobs": 1, "wall_seconds": 0.0, "choices": {}, "versions": {}, "job_seconds": {}, "errors": []}
    text = render([], run, calibration.load(p))
    assert "| inverse | **STALE** |" in text and "The calibration file is stale" in text  # the report says so
    assert calibration.verify() == {}  # the committed file is not stale


def _baseline_flip(direction):
    def run(mp, tmp):
        from paper_repro._cli_checks import compare_to_baseline

        a, b = ("reproduced", "deviates") if direction == "lost" else ("deviates", "reproduced")
        row = {"claim_id": "fig3.fal.continuous", "backend": "model", "variant": "primary", "measured": "0.0"}
        msgs = compare_to_baseline([{**row, "verdict": b}], [{**row, "verdict": a}], [("fig3", "model", "fig3")])
        assert len(msgs) == 1 and "fig3.fal.continuous" in msgs[0] and f"verdict {a}" in msgs[0], msgs
    return run


def _baseline_missing_row(mp, tmp):
    from paper_repro._cli_checks import compare_to_baseline

    row = {"claim_id": "fig3.fal.continuous", "backend": "model", "variant": "primary", "measured": "0.0",
           "verdict": "reproduced"}
    msgs = compare_to_baseline([], [row], [("fig3", "model", "fig3")])
    assert len(msgs) == 1 and "no row" in msgs[0]
    assert compare_to_baseline([], [row], [("fig5", "force1d", "fig5")]) == []  # fig3 not run: not required


def _registered_claim_without_row(mp, tmp):
    from paper_repro._cli_checks import missing_claim_rows

    miss = missing_claim_rows([{"claim_id": "fig3.fal.continuous"}], [("fig3", "model", "fig3")])
    assert "fig3.sgn.discontinuous" in miss and "fig3.fal.continuous" not in miss
    assert not [c for c in miss if not c.startswith("fig3.")]


def _flipped_baseline(mp, tmp):
    with open(ROOT / "results" / "claims.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        if r["claim_id"] == "fig3.sgn.discontinuous":
            r["verdict"] = "deviates"
    with open(tmp / "base.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def _force_subset(mp, tmp):
    _covering(mp, tmp)
    cli(["run", "--figure", "fig3", "--out", "{tmp}/r", "--quiet", "--force"], 0, r"next: read .*REPORT\.md",
        one_line=False)(mp, tmp)
    assert (tmp / "r" / "REPORT.md").is_file()
    um = os.umask(0)
    os.umask(um)
    assert (tmp / "r").stat().st_mode & 0o777 == 0o777 & ~um  # 0755 under the usual umask 022
    assert (tmp / "r" / "traces").stat().st_mode & 0o777 == 0o777 & ~um


def _not_writable(mp, tmp):
    import tempfile

    def deny(*a, **k):
        raise PermissionError(13, "Permission denied")

    mp.setattr(tempfile, "mkstemp", deny)  # as a read-only directory does for a non-root user


def _sigterm(mp, tmp):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-m", "paper_repro", "run", "--figure", "fig8", "--backend", "reference",
                          "--jobs", "2", "--out", str(tmp / "r"), "--quiet"], cwd=ROOT, env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while not list(tmp.glob(".r.tmp-*")):
        assert p.poll() is None and time.monotonic() - t0 < 300, "run ended before it could be interrupted"
        time.sleep(0.05)
    time.sleep(0.5)
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, (p.returncode, err)
    assert not list(tmp.glob(".r*")) and not (tmp / "r").exists()
    assert "Traceback" not in err and "BrokenPipe" not in err, err


def _calibrate_progress(mp, tmp):
    from paper_repro import calibration

    cached = calibration.load()

    def fake(grid=None, progress=None):
        for _ in range(3):
            progress()
        return cached

    mp.setattr(calibration, "calibrate", fake)
    cli(["calibrate", "--dry-run"], 0, r"calibrate: .*3/\d+.*\n(.|\n)*matches", one_line=False)(mp, tmp)


# ------------------------------------------------------------------ API helpers
def _ref(**kw):
    return backends.make("reference", **kw)


def _step(tau):
    p = _ref()
    p.reset(np.zeros(p.dof))
    p.step(tau)


def _reset(q):
    _ref().reset(q)


def _hybrid_dt_mismatch():
    from core.force.controllers import make_force_controller
    from core.hybrid import GrindingTask, HybridController
    from core.model import RobotModel
    from core.params import DOBParams, NFTSMCParams
    from core.runner import run_closed_loop

    model = RobotModel()
    task = GrindingTask.spoke(f_d=25.0)
    ctrl = HybridController(model, task, make_force_controller("aic", 1e-3), NFTSMCParams(6, 1.3, 5, 5),
                            DOBParams(), dt=1e-3)
    run_closed_loop(_ref(dt=2e-3), ctrl, 0.01, task.initial_configuration(model))


def _closed_loop(T=0.01, **kw):
    from core.runner import run_closed_loop

    class Zero:
        def reset(self, t, q, qd):
            pass

        def __call__(self, t, q, qd, w, tau):
            tau[:] = 0.0

    p = _ref()
    run_closed_loop(p, Zero(), T, np.zeros(p.dof), **kw)


def _force1d(f_d=15.0):
    from backends.reference.force1d import ForcePlant1D, run_force_1d
    from core.force.controllers import BasicImpedanceController
    from core.force.params import ContactParams, ImpedanceParams

    ctrl = BasicImpedanceController(1e-3, ImpedanceParams(m=1.0, b=60.0, k=100.0), x_d=0.06)
    run_force_1d(ctrl, ForcePlant1D(contact=ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055)), f_d, 0.01, 1e-3)


def _P(cls_name, **kw):
    from core import params
    from core.force import params as fparams

    cls = getattr(params, cls_name, None) or getattr(fparams, cls_name)
    return lambda: cls(**kw)


def _plant_model(cls_name, **kw):
    from core import plant_models

    return lambda: getattr(plant_models, cls_name)(**kw)


def _disturbance(**kw):
    from core.runner import Disturbance

    return lambda: Disturbance(**{"t_start": 0.0, "duration": 1.0, "tau": np.zeros(6), **kw})


def _nft(**kw):
    return _P("NFTSMCParams", **{"gamma1": 6.0, "gamma2": 1.3, "K1": 5.0, "K2": 5.0, **kw})


def _force_ctrl(kind):
    from core.force.controllers import make_force_controller

    return lambda: make_force_controller(kind, 1e-3)


def _tolerance(spec):
    from paper_repro.registry import parse_tolerance

    return lambda: parse_tolerance(spec)


def _registry_err():
    from paper_repro.registry import RegistryError

    return RegistryError


def _plan(figs):
    from paper_repro.pipeline import plan

    return lambda: plan(figs, ["reference"])


def _path_coordinate():
    from core.process import PathCoordinate

    return PathCoordinate([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])


def _process_surface():
    from core.force.contact import Plane
    from core.process import ProcessDisturbance, ProcessSurface

    return ProcessSurface(Plane([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]), ProcessDisturbance(waviness_amplitude=1e-5),
                          _path_coordinate(), 1e-3)


def _sweep_job(**k):
    from paper_repro.scenarios.suite import SweepJob

    return SweepJob("reference", **k)


IP = InvalidParameter
OUT = ["--out", "{tmp}/r", "--quiet"]

CASES: list[Case] = [
    # ---------------------------------------------------------------- CLI: run
    Case("cli-subset-refused", "`run --figure fig3` into a folder holding results of other jobs",
         "refused up front (exit 2), names the jobs it would lose; use another --out or --force",
         cli(["run", "--figure", "fig3", *OUT], 2, r"would not recompute \(grinding/reference/grinding\).*--force",
             setup=_covering)),
    Case("cli-subset-force", "`run --figure fig3 --force` into such a folder",
         "replaces it; the folder is 0755 (0777 & ~umask), the run prints where to look next (REPORT.md)",
         _force_subset),
    Case("cli-out-foreign-dir", "`run --out DIR` where DIR holds other files (no run.json)",
         "refused up front (it would be replaced as a whole), exit 2",
         cli(["run", *OUT], 2, r"not a results folder",
             setup=lambda mp, tmp: ((tmp / "r").mkdir(), (tmp / "r" / "notes.txt").write_text("mine")))),
    Case("cli-backend-typo", "`run --backend mujuco`", "UnknownBackend: \"Did you mean 'mujoco'?\", exit 2",
         cli(["run", "--backend", "mujuco", *OUT], 2, r"unknown backend 'mujuco'\. Did you mean 'mujoco'")),
    Case("cli-backend-not-installed", "`run --backend mujoco` without MuJoCo installed",
         "BackendNotInstalled naming the pip extra, exit 2",
         cli(["run", "--backend", "mujoco", *OUT], 2, r"needs the Python module 'mujoco'.*hfpc-suite\[mujoco\]",
             setup=_no_mujoco)),
    Case("cli-backend-zero-jobs", "`run --figure fig3 --backend reference` (fig3 has no 6-DOF job)",
         "exit 2: no job runs on the requested plant",
         cli(["run", "--figure", "fig3", "--backend", "reference", *OUT], 2, r"no job runs on the requested plant")),
    Case("cli-figure-unknown", "`run --figure fig19`", "InvalidParameter with \"did you mean 'fig9'?\", exit 2",
         cli(["run", "--figure", "fig19", *OUT], 2, r"did you mean 'fig9'")),
    Case("cli-out-empty", "`run --out ''`", "one-line error, exit 2, nothing runs",
         cli(["run", "--out", "", "--quiet"], 2, r"invalid --out=''")),
    Case("cli-out-file", "`run --out FILE` (an existing file)", "refused (it used to be renamed away), exit 2",
         cli(["run", "--out", "{tmp}/f", "--quiet"], 2, r"is an existing file",
             setup=lambda mp, tmp: (tmp / "f").write_text("keep me"))),
    Case("cli-out-under-file", "`run --out FILE/sub`", "one-line error naming the file, exit 2",
         cli(["run", "--out", "{tmp}/f/sub", "--quiet"], 2, r"lies under .*f', which is a file",
             setup=lambda mp, tmp: (tmp / "f").write_text("x"))),
    Case("cli-out-not-writable", "`run --out DIR/r` with DIR read-only", "one-line error before any job, exit 2",
         cli(["run", *OUT], 2, r"is not writable", setup=_not_writable)),
    Case("cli-profile-typo", "`run --profile nativ`", "UnknownProfile: \"did you mean 'native'?\", exit 2",
         cli(["run", "--profile", "nativ", *OUT], 2, r"invalid profile='nativ'.*did you mean 'native'")),
    Case("api-profile-reference-native", "`backends.make('reference@native')`",
         "InvalidParameter: the reference plant has only the normalised profile (says why)",
         raises(InvalidParameter, r"profile='native'.*allowed 'normalised'", backends.make, "reference@native")),
    Case("cli-robot-without-frame", "`run --robot PATH` without `--tool-frame`",
         "one-line error: the two go together, exit 2",
         cli(["run", "--robot", "/x.urdf", *OUT], 2, r"--robot PATH and --tool-frame NAME go together")),
    Case("cli-robot-missing-file", "`run --robot /nope.urdf --tool-frame tool0`",
         "InvalidParameter: no such file, before any job, exit 2",
         cli(["run", "--robot", "/nope.urdf", "--tool-frame", "tool0", *OUT], 2, r"robot='/nope.urdf'.*no such file")),
    Case("cli-reading-check", "`run --reading literal --check`", "one-line error: --check does not apply, exit 2",
         cli(["run", "--reading", "literal", "--check", *OUT], 2, r"--check .* does not apply to --reading")),
    Case("cli-reading-no-sweep", "`run --reading best --sweep DIR` with no sweep output in DIR",
         "one-line error naming the missing files and the sweep command, exit 2",
         cli(["run", "--reading", "best", "--sweep", "{tmp}/nosweep", *OUT], 2,
             r"no sweep output in .*meta.json and readings.csv")),
    Case("cli-jobs-0", "`run --jobs 0`", "argparse error: an integer >= 1, exit 2",
         cli(["run", "--jobs", "0", *OUT], 2, r"invalid --jobs=0: allowed an integer >= 1", one_line=False)),
    Case("cli-jobs-negative", "`run --jobs -1`", "argparse error: an integer >= 1, exit 2",
         cli(["run", "--jobs", "-1", *OUT], 2, r"invalid --jobs=-1", one_line=False)),
    Case("cli-jobs-text", "`run --jobs two`", "argparse error: an integer >= 1, exit 2",
         cli(["run", "--jobs", "two", *OUT], 2, r"invalid --jobs='two'", one_line=False)),
    Case("cli-unknown-option", "`run --figures fig3` (misspelt option)", "argparse error, exit 2",
         cli(["run", "--figures", "fig3"], 2, r"unrecognized arguments", one_line=False)),
    Case("cli-check-no-baseline", "`run --check --baseline MISSING`", "one-line error before any job, exit 2",
         cli(["run", "--figure", "fig3", "--check", "--baseline", "{tmp}/none.csv", *OUT], 2,
             r"needs a baseline claims\.csv")),
    Case("cli-check-verdict-changed", "`run --check` when a verdict differs from the baseline",
         "exit 1, `CHECK FAILED` names the claim and both verdicts",
         cli(["run", "--figure", "fig3", "--check", "--baseline", "{tmp}/base.csv", *OUT], 1,
             r"CHECK FAILED: fig3\.sgn\.discontinuous on model.*verdict deviates in the baseline, now reproduced",
             setup=_flipped_baseline, one_line=False)),
    Case("check-lost-reproduction", "a claim reproduced in the baseline deviates now", "a `--check` failure naming it",
         _baseline_flip("lost")),
    Case("check-new-reproduction", "a claim that deviated in the baseline reproduces now",
         "a `--check` failure naming it (a change in either direction fails)", _baseline_flip("gained")),
    Case("check-row-missing", "a baseline row of a job that ran has no fresh row", "a `--check` failure",
         _baseline_missing_row),
    Case("check-claim-missing", "a registered simulable claim of a scenario that ran produced no row",
         "a `--check` failure naming the claim", _registered_claim_without_row),
    Case("cli-sigterm", "SIGTERM during `run --jobs 2`",
         "exit 130, the hidden temp folder is removed, no traceback or BrokenPipe noise", _sigterm),
    Case("cli-report-missing-dir", "`report --out MISSING`", "one-line error, exit 2",
         cli(["report", "--out", "{tmp}/none"], 2, r"does not exist")),
    Case("cli-report-file", "`report --out FILE`", "one-line error, exit 2",
         cli(["report", "--out", "{tmp}/f"], 2, r"is a file", setup=lambda mp, tmp: (tmp / "f").write_text("x"))),
    Case("cli-report-not-results", "`report --out DIR` without claims.csv", "one-line error, exit 2",
         cli(["report", "--out", "{tmp}"], 2, r"holds no claims\.csv")),
    Case("cli-calibrate-progress", "`calibrate --dry-run`", "shows a progress bar (it used to print nothing for 99 s)",
         _calibrate_progress),
    Case("cli-no-command", "`python -m paper_repro` (no sub-command)", "argparse error, exit 2",
         cli([], 2, r"required: cmd|arguments are required", one_line=False)),
    # ------------------------------------------------------------- calibration.json
    Case("cal-empty", "an empty calibration.json", "CalibrationError naming the file: is empty",
         _cal_load("", r"is empty")),
    Case("cal-truncated", "a truncated calibration.json", "CalibrationError naming the file: not valid JSON",
         _cal_load(lambda: _cal_text()[:120], r"not valid JSON")),
    Case("cal-empty-object", "calibration.json = `{}`", "CalibrationError naming the missing field",
         _cal_load("{}", r"field 'subset': missing")),
    Case("cal-not-object", "calibration.json = `[1, 2]`", "CalibrationError: expected a JSON object",
         _cal_load("[1, 2]", r"expected a JSON object")),
    Case("cal-b-text", "`conventions.inverse.b = \"45\"` (a string)", "CalibrationError naming the field",
         _cal_load(lambda: _cal_edit(["conventions", "inverse", "b"], "45"), r"conventions\.inverse\.b.*number")),
    Case("cal-b-negative", "`conventions.inverse.b = -45`", "CalibrationError naming the field and range",
         _cal_load(lambda: _cal_edit(["conventions", "inverse", "b"], -45.0), r"conventions\.inverse\.b.*> 0")),
    Case("cal-convention-missing", "no `conventions.direct`", "CalibrationError naming the field",
         _cal_load(lambda: _cal_edit(["conventions", "direct"], _DEL), r"conventions\.direct'?: missing")),
    Case("cal-subset-edited", "an edited calibration subset", "CalibrationError: the subset is declared in code",
         _cal_load(lambda: _cal_edit(["subset", "fig10a.aic.max"], 21.0), r"field 'subset'")),
    Case("cal-stale-b90", "a plausible edit `conventions.inverse.b = 90`",
         "flagged stale: the objective is recomputed at the stored point and the report prints both", _stale_b90),
    Case("cli-cal-broken", "`run` with a broken calibration.json", "one-line error naming the file, exit 2, no job",
         cli(["run", "--figure", "fig3", *OUT], 2, r"calibration\.json: field '<file>': is not valid JSON",
             setup=_cal_file("{\"subset\": "))),
    # ------------------------------------------------------------- API: plants
    Case("make-qd-max-negative", "`backends.make('reference', qd_max=-1)`", "InvalidParameter: qd_max > 0",
         raises(IP, r"qd_max=-1.*qd_max > 0", _ref, qd_max=-1.0)),
    Case("make-qd-max-nan", "`backends.make('reference', qd_max=nan)`", "InvalidParameter: a finite real number",
         raises(IP, r"qd_max", _ref, qd_max=math.nan)),
    Case("make-unknown-backend", "`backends.make('mujuco')`", "UnknownBackend with a close-match hint",
         raises(UnknownBackend, r"Did you mean 'mujoco'", backends.make, "mujuco")),
    Case("make-backend-not-str", "`backends.make(3)`", "UnknownBackend: must be a str",
         raises(UnknownBackend, r"must be a str", backends.make, 3)),
    Case("make-dt-zero", "`backends.make('reference', dt=0)`", "InvalidParameter: 0 < dt <= 0.05 s",
         raises(IP, r"0 < dt <= 0.05", _ref, dt=0.0)),
    Case("make-dt-large", "`backends.make('reference', dt=1)`", "InvalidParameter: 0 < dt <= 0.05 s",
         raises(IP, r"0 < dt <= 0.05", _ref, dt=1.0)),
    Case("make-unknown-keyword", "`backends.make('reference', frction=...)`", "TypeError (no **kwargs sink)",
         raises(TypeError, r"frction", _ref, frction=None)),
    Case("make-contact-type", "`backends.make('reference', contact='plane')`", "InvalidParameter: a Contact",
         raises(IP, r"contact", _ref, contact="plane")),
    Case("step-text", "`plant.step(['a'] * 6)`", "InvalidParameter naming tau (was a bare ValueError)",
         raises(IP, r"invalid tau=.*a real vector of shape \(6,\)", _step, ["a"] * 6)),
    Case("step-shape", "`plant.step(np.zeros(5))`", "InvalidShape: shape (6,)",
         raises(InvalidShape, r"tau.*shape \(6,\)", _step, np.zeros(5))),
    Case("step-nan", "`plant.step([nan] * 6)`", "PlantDivergence: non-finite torque command",
         raises(PlantDivergence, r"non-finite torque", _step, [math.nan] * 6)),
    Case("reset-text", "`plant.reset(['a'] * 6)`", "InvalidParameter naming q",
         raises(IP, r"\bq\b", _reset, ["a"] * 6)),
    Case("reset-shape", "`plant.reset(np.zeros(3))`", "InvalidShape naming q",
         raises(InvalidShape, r"\bq\b", _reset, np.zeros(3))),
    # ------------------------------------------------------------- API: loops
    Case("hybrid-dt-mismatch", "HybridController(dt=1e-3) on a 2e-3 s plant in `run_closed_loop`",
         "InvalidParameter: the plant's control step (was silently wrong)",
         raises(IP, r"HybridController\.dt=0\.001.*plant's control step dt = 0\.002", _hybrid_dt_mismatch)),
    Case("loop-T-negative", "`run_closed_loop(..., T=-1)`", "InvalidParameter: T > 0",
         raises(IP, r"T > 0", _closed_loop, T=-1.0)),
    Case("loop-T-nan", "`run_closed_loop(..., T=nan)`", "InvalidParameter: a finite real number",
         raises(IP, r"invalid T=nan", _closed_loop, T=math.nan)),
    Case("loop-log-every-0", "`run_closed_loop(..., log_every=0)`", "InvalidParameter: an integer >= 1",
         raises(IP, r"log_every", _closed_loop, log_every=0)),
    Case("loop-disturbance-type", "`run_closed_loop(..., disturbances=[1])`", "InvalidParameter: a Disturbance",
         raises(IP, r"disturbances", _closed_loop, disturbances=[1])),
    Case("force1d-fd-negative", "`run_force_1d(..., f_d=-15)`", "InvalidParameter: 0 <= f_d (used to press with 0 N)",
         raises(IP, r"f_d=-15.*0 <= f_d", _force1d, -15.0)),
    Case("force1d-fd-text", "`run_force_1d(..., f_d='15')`", "InvalidParameter: a finite real number",
         raises(IP, r"f_d", _force1d, "15")),
    Case("force-controller-kind", "`make_force_controller('avx', 1e-3)`", "InvalidParameter listing the kinds",
         raises(IP, r"kind='avx'.*'avic'", _force_ctrl("avx"))),
    # ------------------------------------------------------------- API: parameters
    Case("estimator-b-e0-negative", "`EstimatorParams(b_e0=-100)`", "InvalidParameter: 0 <= b_e0",
         raises(IP, r"b_e0=-100.*0.0 <= b_e0", _P("EstimatorParams", b_e0=-100.0))),
    Case("estimator-lambda-zero", "`EstimatorParams(lambdas=(0, 1, 1))`", "InvalidParameter: 0 < lambdas",
         raises(IP, r"lambdas", _P("EstimatorParams", lambdas=(0.0, 1.0, 1.0)))),
    Case("estimator-convention", "`EstimatorParams(gain_convention='inv')`", "InvalidParameter listing the choices",
         raises(IP, r"gain_convention.*'inverse'", _P("EstimatorParams", gain_convention="inv"))),
    Case("estimator-k-e0-below-floor", "`EstimatorParams(k_e0=10)` (below k_min = 100)", "InvalidParameter",
         raises(IP, r"k_e0", _P("EstimatorParams", k_e0=10.0))),
    Case("estimator-threshold", "`EstimatorParams(contact_threshold=-1)`", "InvalidParameter",
         raises(IP, r"contact_threshold", _P("EstimatorParams", contact_threshold=-1.0))),
    Case("rnn-eta-huge", "`RNNParams(eta=1e10, rate_basis='per_step')`",
         "InvalidParameter stating eta's range (K_d used to collapse to 1)",
         raises(IP, r"eta=1.*eta_step <= wo_max / \(delta_max max\(K_d0, B_d0\)\) = 0\.05",
                _P("RNNParams", eta=1e10, rate_basis="per_step"))),
    Case("rnn-eta-huge-per-second", "`make_force_controller('avic', 1e-3, rnn=RNNParams(eta=1e10))`",
         "InvalidParameter stating the per-step range once dt is known (eta is per second)",
         raises(IP, r"eta=1.*eta_step <= wo_max / \(delta_max max\(K_d0, B_d0\)\) = 0\.05",
                lambda: __import__("core.force.controllers", fromlist=["x"]).make_force_controller(
                    "avic", 1e-3, rnn=_P("RNNParams", eta=1e10)()))),
    Case("rnn-eta-negative", "`RNNParams(eta=-1e-5)`", "InvalidParameter: 0 <= eta",
         raises(IP, r"eta", _P("RNNParams", eta=-1e-5))),
    Case("rnn-momentum", "`RNNParams(momentum=1.5, rate_basis='per_step')`",
         "InvalidParameter: a per-step momentum factor 0 <= momentum < 1",
         raises(IP, r"momentum", _P("RNNParams", momentum=1.5, rate_basis="per_step"))),
    Case("rnn-momentum-negative", "`RNNParams(momentum=-1e-3)` (a per-second time constant)",
         "InvalidParameter: momentum time constant >= 0",
         raises(IP, r"momentum", _P("RNNParams", momentum=-1e-3))),
    Case("rnn-rate-basis", "`RNNParams(rate_basis='per_minute')`", "InvalidParameter: 'per_second' or 'per_step'",
         raises(IP, r"rate_basis", _P("RNNParams", rate_basis="per_minute"))),
    Case("rnn-n-in", "`RNNParams(n_in=3)`", "InvalidParameter: an integer in [1, 2]",
         raises(IP, r"n_in", _P("RNNParams", n_in=3))),
    Case("rnn-kd0-outside", "`RNNParams(K_d0=5000)` (above K_max)", "InvalidParameter",
         raises(IP, r"K_d0", _P("RNNParams", K_d0=5000.0))),
    Case("rnn-floor-choice", "`RNNParams(damping_floor='closed')`", "InvalidParameter listing the choices",
         raises(IP, r"damping_floor", _P("RNNParams", damping_floor="closed"))),
    Case("rnn-seed", "`RNNParams(seed=-1)`", "InvalidParameter: a non-negative integer",
         raises(IP, r"seed", _P("RNNParams", seed=-1))),
    Case("rnn-unknown-keyword", "`RNNParams(learning_rate=1e-5)`", "TypeError (unknown keyword)",
         raises(TypeError, r"learning_rate", _P("RNNParams", learning_rate=1e-5))),
    Case("impedance-m-zero", "`ImpedanceParams(m=0)`", "InvalidParameter: 0 < m",
         raises(IP, r"\bm\b", _P("ImpedanceParams", m=0.0))),
    Case("impedance-b-negative", "`ImpedanceParams(b=-1)`", "InvalidParameter: 0 <= b",
         raises(IP, r"\bb\b", _P("ImpedanceParams", b=-1.0))),
    Case("impedance-k-nan", "`ImpedanceParams(k=nan)`", "InvalidParameter: a finite real number",
         raises(IP, r"\bk\b", _P("ImpedanceParams", k=math.nan))),
    Case("contact-ke-zero", "`ContactParams(k_e=0)`", "InvalidParameter: 0 < k_e",
         raises(IP, r"k_e", _P("ContactParams", k_e=0.0))),
    Case("contact-be-negative", "`ContactParams(b_e=-1)`", "InvalidParameter: 0 <= b_e",
         raises(IP, r"b_e", _P("ContactParams", b_e=-1.0))),
    Case("kalman-r-std", "`KalmanEstimatorParams(r_std=0)`", "InvalidParameter: 0 < r_std",
         raises(IP, r"r_std", _P("KalmanEstimatorParams", r_std=0.0))),
    Case("nftsmc-gamma2-range", "`NFTSMCParams(gamma2=2.5, ...)`", "InvalidParameter: 1 < gamma2 < 2",
         raises(IP, r"gamma2", _nft(gamma2=2.5))),
    Case("nftsmc-gamma1-below", "`NFTSMCParams(gamma1=1.2, gamma2=1.3, ...)`", "InvalidParameter: gamma1 > gamma2",
         raises(IP, r"gamma1", _nft(gamma1=1.2))),
    Case("nftsmc-k1-negative", "`NFTSMCParams(K1=-5, ...)`", "InvalidParameter naming K1",
         raises(IP, r"K1", _nft(K1=-5.0))),
    Case("nftsmc-k1-text", "`NFTSMCParams(K1=['a'] * 6, ...)`", "InvalidParameter naming K1",
         raises(IP, r"K1", _nft(K1=["a"] * 6))),
    Case("nftsmc-k1-shape", "`NFTSMCParams(K1=np.ones(5), ...)`", "InvalidShape naming K1",
         raises(InvalidShape, r"K1", _nft(K1=np.ones(5)))),
    Case("nftsmc-switching", "`NFTSMCParams(switching='sign', ...)`", "InvalidParameter listing the choices",
         raises(IP, r"switching", _nft(switching="sign"))),
    Case("nftsmc-convention", "`NFTSMCParams(convention='inverse', ...)`", "InvalidParameter listing the choices",
         raises(IP, r"convention", _nft(convention="inverse"))),
    Case("nftsmc-dof", "`NFTSMCParams(dof=0, ...)`", "InvalidParameter: an integer >= 1",
         raises(IP, r"dof", _nft(dof=0))),
    Case("dob-y-negative", "`DOBParams(Y=-1)`", "InvalidParameter naming Y",
         raises(IP, r"\bY\b", _P("DOBParams", Y=-1.0))),
    Case("pid-kp-negative", "`PIDParams(Kp=-1, Kd=1)`", "InvalidParameter naming Kp",
         raises(IP, r"Kp", _P("PIDParams", Kp=-1.0, Kd=1.0))),
    Case("pid-kd-nan", "`PIDParams(Kp=1, Kd=nan)`", "InvalidParameter naming Kd",
         raises(IP, r"Kd", _P("PIDParams", Kp=1.0, Kd=math.nan))),
    Case("smc-c-zero", "`SMCParams(c=0)`", "InvalidParameter naming c",
         raises(IP, r"\bc\b", _P("SMCParams", c=0.0))),
    Case("smc-kappa", "`SMCParams(kappa=2)`", "InvalidParameter: 0 < kappa < 1",
         raises(IP, r"kappa", _P("SMCParams", kappa=2.0))),
    Case("sensor-noise-negative", "`SensorParams(noise_std=-1)`", "InvalidParameter: 0 <= noise_std",
         raises(IP, r"noise_std", _plant_model("SensorParams", noise_std=-1.0))),
    Case("sensor-delay-float", "`SensorParams(delay_steps=1.5)`", "InvalidParameter: an integer",
         raises(IP, r"delay_steps", _plant_model("SensorParams", delay_steps=1.5))),
    Case("friction-negative", "`FrictionParams(f_c=-1)`", "InvalidParameter naming f_c",
         raises(IP, r"f_c", _plant_model("FrictionParams", f_c=-1.0))),
    Case("disturbance-duration", "`Disturbance(duration=0, ...)`", "InvalidParameter: duration > 0",
         raises(IP, r"duration > 0", _disturbance(duration=0.0))),
    Case("disturbance-ramp", "`Disturbance(duration=1, ramp=2, ...)`", "InvalidParameter: 0 <= ramp <= duration/2",
         raises(IP, r"ramp", _disturbance(ramp=2.0))),
    # ------------------------------------------------------------- paper_repro API
    Case("tolerance-unknown-op", "a claims.csv tolerance `within:0.1`", "RegistryError: bad tolerance",
         lambda mp, tmp: raises(_registry_err(), r"bad tolerance", _tolerance("within:0.1"))(mp, tmp)),
    Case("tolerance-arity", "a claims.csv tolerance `range:1`", "RegistryError: bad tolerance",
         lambda mp, tmp: raises(_registry_err(), r"bad tolerance", _tolerance("range:1"))(mp, tmp)),
    Case("tolerance-text", "a claims.csv tolerance `rel:ten`", "RegistryError: bad tolerance",
         lambda mp, tmp: raises(_registry_err(), r"bad tolerance", _tolerance("rel:ten"))(mp, tmp)),
    Case("plan-module-name", "`plan(['grinding'])` (a module, not a figure)", "InvalidParameter listing figure ids",
         raises(IP, r"figure='grinding'.*one of", _plan(["grinding"]))),
    # ------------------------------------------------ this wave's new options: seeds, locked joints, inertia floor
    Case("cli-seeds-0", "`run --seeds 0`", "argparse error naming --seeds: an integer >= 1, exit 2",
         cli(["run", "--seeds", "0", *OUT], 2, r"invalid --seeds=0: allowed an integer >= 1", one_line=False)),
    Case("sweep-seeds-0", "`sweep --seeds 0`", "argparse error naming --seeds: an integer >= 1, exit 2",
         cli(["sweep", "--seeds", "0", "--out", "{tmp}/s"], 2, r"invalid --seeds=0: allowed an integer >= 1",
             one_line=False)),
    Case("cli-lock-syntax", "`run --robot URDF --tool-frame F --lock nonsense`",
         "InvalidParameter: JOINT=VALUE with a number, before any run, exit 2",
         cli(["run", "--robot", str(ROOT / "core/robots/ur5_grinder.urdf"), "--tool-frame", "tool_tip", "--lock",
              "nonsense", *OUT], 2, r"invalid lock='nonsense': allowed JOINT=VALUE")),
    Case("cli-lock-unknown-joint", "`run --robot URDF --tool-frame F --lock nosuchjoint=0`",
         "InvalidParameter listing the moving joints with a hint, exit 2",
         cli(["run", "--robot", str(ROOT / "core/robots/ur5_grinder.urdf"), "--tool-frame", "tool_tip", "--lock",
              "nosuchjoint=0", *OUT], 2, r"invalid lock='nosuchjoint': allowed a moving joint of ur5_grinder")),
    Case("cli-regularise-inertia-negative", "`run --robot URDF --tool-frame F --regularise-inertia -1`",
         "InvalidParameter: 0 < EPS < 1, before any run, exit 2",
         cli(["run", "--robot", str(ROOT / "core/robots/ur5_grinder.urdf"), "--tool-frame", "tool_tip",
              "--regularise-inertia", "-1", *OUT], 2, r"invalid regularise_inertia=-1.0: allowed 0 < EPS < 1")),
    # ------------------------------------------------ issue 20's sweep speed: the compiled process surface, groups
    Case("api-path-coordinate-point", "`PathCoordinate(polyline)([1.0, 2.0])` (not a 3-vector)",
         "InvalidParameter naming p: a 3-vector (the compiled arc length never sees it)",
         raises(IP, r"invalid p=.*allowed a 3-vector", lambda: _path_coordinate()([1.0, 2.0]))),
    Case("api-process-surface-shape", "`ProcessSurface(...).contact_wrench([0, 0], v, k_e, b_e)`",
         "InvalidParameter naming p_tool, v_tool: two 3-vectors (before the compiled kernel)",
         raises(IP, r"invalid p_tool, v_tool=.*allowed two 3-vectors", lambda: _process_surface().contact_wrench(
             [0.0, 0.0], [0.0, 0.0, 0.0], 1.0, 0.0))),
    Case("api-sweepjob-measured-by", "`SweepJob('reference', measured_by='recovery_window')` (a string)",
         "InvalidParameter naming measured_by: a tuple of space.toml axis names",
         raises(IP, r"invalid measured_by='recovery_window': allowed a tuple of space.toml axis names",
                lambda: _sweep_job(measured_by="recovery_window"))),
]
CASES += _surface_cases(Case, cli, raises)  # issue 26: sweep, cache, swap/lock, cluster, registration, ...
CASES += _fault_cases(Case, cli, raises)  # issue 26, second pass: --robot cache key, register checks, host locks


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input(case, monkeypatch, tmp_path):
    case.run(monkeypatch, tmp_path)


def test_case_ids_are_unique():
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids)) and len(ids) >= 80


def render() -> str:
    lines = ["# Bad inputs and what they give", "",
             "Generated from `CASES` in `tests/test_bad_inputs.py` (issue 26's surfaces: `tests/_bad_surfaces.py` "
             "and `tests/_bad_faults.py`, appended to it) "
             "(`PYTHONPATH=. python tests/test_bad_inputs.py` rewrites this file; "
             "`test_doc_table_is_generated_from_cases` fails when they drift apart). Each row is one "
             "parametrised case of `tests/test_bad_inputs.py::test_bad_input`, which feeds exactly that input and "
             "checks the typed error, its message and (for the CLI) the exit code and the absence of a traceback.",
             "", f"{len(CASES)} rows.", "", "| # | input | what happens | test |", "|---|---|---|---|"]
    for i, c in enumerate(CASES, 1):
        lines.append(f"| {i} | {c.input.replace('|', '¦')} | {c.happens.replace('|', '¦')} | "
                     f"`tests/test_bad_inputs.py::test_bad_input[{c.id}]` |")
    return "\n".join(lines) + "\n"


def test_doc_table_is_generated_from_cases():
    assert DOC.read_text() == render(), "docs/BAD_INPUTS.md is stale: `PYTHONPATH=. python tests/test_bad_inputs.py`"


if __name__ == "__main__":
    DOC.write_text(render())
    print(f"wrote {DOC} ({len(CASES)} rows)")
