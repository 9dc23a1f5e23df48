"""Bad inputs on the surfaces of issue 26 (sweep, run --reading, profiles, registration, accuracy, removal,
the dask cluster path, the cache, the folder swap and its lock).  Rows of docs/BAD_INPUTS.md: the cases are
appended to ``tests/test_bad_inputs.py``'s ``CASES`` (``cases(Case, cli, raises)``), so each row names the
test that feeds exactly that input.  All fast: tiny designs, refusals before any run, loopback-only dask
with bounded timeouts."""
from __future__ import annotations

import io
import json
import os
import re
import signal
import subprocess
import sys
import time
from contextlib import redirect_stderr
from pathlib import Path

import pytest
from _bad_cluster import (  # the cache and cluster set-ups
    _bad_entry,
    _input_edit,
    _no_worker_scheduler,
    _only_other_code,
    _other_code_worker,
    _unreachable_scheduler,
    _urdf_edit_misses,
    _version_bump,
    _workers_gone,
)

import backends
from core.errors import InvalidParameter

ROOT = Path(__file__).resolve().parents[1]
IP = InvalidParameter
SWEEP = ["sweep", "--serial", "--exploratory", "--quiet", "--fig10-only", "--backend", "force1d"]
DASK = ["sweep", "--exploratory", "--quiet", "--fig10-only", "--backend", "force1d", "--design", "oat", "--axes",
        "xd_entry"]


def _env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


# ------------------------------------------------------------------ sweep set-ups
def _all_axes_factorial(mp, tmp, cli):
    from paper_repro.sweep.space import load_space

    axes = ",".join(load_space().names)
    cli([*SWEEP, "--design", "factorial", "--axes", axes, "--out", "{tmp}/s"], 2,
        r"invalid design='factorial of \d+ readings'.*at most 2000 readings per sweep \(--force")(mp, tmp)
    assert not (tmp / "s").exists()


def _old_sweep(mp, tmp):
    (tmp / "s" / "sweep").mkdir(parents=True)
    (tmp / "s" / "sweep" / "readings.csv").write_text("reading_id,design\nabc123abc123,oat\n")


def _shrink_kept(mp, tmp, cli):
    _old_sweep(mp, tmp)
    cli([*SWEEP, "--design", "oat", "--axes", "xd_entry", "--out", "{tmp}/s"], 2,
        r"holds 1 readings; this design would drop 1 of them \(abc123abc123\).*--force")(mp, tmp)
    assert (tmp / "s" / "sweep" / "readings.csv").read_text().startswith("reading_id,design\nabc123")


def _live_lock(mp, tmp, target):
    """A lock file of ``target`` held by a live other process (the pytest runner's parent)."""
    from core._io import lock_path

    p = lock_path(target)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps({"pid": os.getppid(), "command": "paper_repro sweep"}))


def _locked_sweep(mp, tmp, cli):
    _live_lock(mp, tmp, tmp / "s" / "sweep")
    cli([*SWEEP, "--design", "oat", "--axes", "xd_entry", "--out", "{tmp}/s"], 2,
        rf"being written by another process \(pid {os.getppid()}, paper_repro sweep")(mp, tmp)


def _locked_run(mp, tmp, cli):
    _live_lock(mp, tmp, tmp / "r")
    cli(["run", "--figure", "fig3", "--out", "{tmp}/r", "--quiet"], 2,
        rf"being written by another process \(pid {os.getppid()}")(mp, tmp)


def _stale_lock_taken_over(mp, tmp):
    from core._io import lock_path, staged

    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    lock_path(tmp / "o").write_text(json.dumps({"pid": p.pid, "command": "killed writer"}))
    with staged(tmp / "o") as st:
        (st.path / "a.txt").write_text("new")
        st.commit()
    assert (tmp / "o" / "a.txt").read_text() == "new" and not lock_path(tmp / "o").exists()


def _swap_refuses_foreign(mp, tmp):
    from core._io import WouldLose, staged

    (tmp / "o").mkdir()
    (tmp / "o" / "mine.txt").write_text("user's")
    with pytest.raises(WouldLose, match=r"would delete mine\.txt.*new set is kept in") as ei:
        with staged(tmp / "o") as st:
            (st.path / "a.txt").write_text("new")
            st.commit()
    assert (tmp / "o" / "mine.txt").read_text() == "user's" and not (tmp / "o" / "a.txt").exists()
    kept = re.search(r"kept in '([^']+)'", str(ei.value)).group(1)
    assert (Path(kept) / "a.txt").is_file()
    with staged(tmp / "o", force=True) as st:  # --force: replaced, published 0777 & ~umask
        (st.path / "a.txt").write_text("new")
        st.commit()
    um = os.umask(0)
    os.umask(um)
    assert sorted(os.listdir(tmp / "o")) == ["a.txt"] and (tmp / "o").stat().st_mode & 0o777 == 0o777 & ~um


_WRITER = """
import sys, time
from pathlib import Path
from core._io import staged
from paper_repro._cli_checks import sigterm_as_interrupt
sigterm_as_interrupt()
out = Path(sys.argv[1])
try:
    with staged(out, what="test writer") as st:
        for i in range(50):
            (st.path / f"f{i}.csv").write_text("new")
            if i == 3:
                (out.parent / "started").write_text("")
            time.sleep(0.1)
        st.commit()
except KeyboardInterrupt:
    sys.exit(130)
"""


def _sigterm_mid_write(mp, tmp):
    out = tmp / "sweep"
    out.mkdir()
    for name in ("readings.csv", "meta.json", "SWEEP.md"):
        (out / name).write_text("old")
    p = subprocess.Popen([sys.executable, "-c", _WRITER, str(out)], env=_env(), stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while not (tmp / "started").exists():
        assert p.poll() is None and time.monotonic() - t0 < 60, p.stderr.read() if p.poll() is not None else ""
        time.sleep(0.02)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert sorted(os.listdir(out)) == ["SWEEP.md", "meta.json", "readings.csv"]
    assert all((out / n).read_text() == "old" for n in os.listdir(out))
    assert sorted(os.listdir(tmp)) == ["started", "sweep"]  # no temporary folder, no lock left


_SWEEPER = """
import sys
from paper_repro.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _entries(sweep: Path) -> list[Path]:
    """The finished cache entries under ``sweep/cache/`` (not an atomic write's hidden ``.NAME.*.tmp.json``: a
    signal sent when only that exists interrupts the first write, and no entry is left)."""
    return [p for p in sweep.glob("cache/*/*/*.json") if not p.name.startswith(".")]


def _sigint_sweep(mp, tmp):
    args = [*SWEEP, "--design", "oat", "--axes", "xd_entry", "--out", str(tmp / "s")]
    p = subprocess.Popen([sys.executable, "-c", _SWEEPER, *args], env=_env(), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while not _entries(tmp / "s" / "sweep"):
        assert p.poll() is None and time.monotonic() - t0 < 300, p.communicate()
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "the same command resumes" in err
    from paper_repro.sweep.cache import entry_problem

    entries = _entries(tmp / "s" / "sweep")
    assert entries
    for e in entries:  # each a valid entry of the job its folder names
        obj = json.loads(e.read_text())
        assert e.parent.name == str(obj.get("job")).replace("/", "_"), (e, obj)
        assert entry_problem(obj, obj["job"], obj["reading"]) is None, (e, obj, entry_problem(obj, obj["job"],
                                                                                             obj["reading"]))
    assert not (tmp / "s" / "sweep" / "readings.csv").exists()  # outputs are only swapped in whole
    from _bad_faults import announced  # the same sweep again, stopped at its announce line: it resumes

    assert f"({len(entries)} cached, " in announced(tmp / "s", design="oat", axes=["xd_entry"], plants=("force1d",),
                                                   with_literal_only=False)


def _removal_help(mp, tmp):
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "paper_repro.removal", "--help"], cwd=ROOT, env=_env(),
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.startswith("usage: python -m paper_repro.removal"), r
    assert "overhead" not in r.stdout and time.monotonic() - t0 < 60  # no benchmark ran


def _run_reading_shrink(mp, tmp, cli):
    (tmp / "r").mkdir()
    (tmp / "r" / "reading.json").write_text("{}")
    (tmp / "r" / "run.json").write_text(json.dumps({"job_seconds": {"grinding/reference/grinding": 1.0,
                                                                    "fig3/model/fig3": 0.2}}))
    cli(["run", "--reading", "literal", "--figure", "fig3", "--out", "{tmp}/r", "--quiet"], 2,
        r"holds results this run would not recompute \(grinding/reference/grinding\).*--force")(mp, tmp)
    assert (tmp / "r" / "run.json").is_file()


def _run_keeps_other_sets(mp, tmp, cli):
    """A run whose folder holds other commands' outputs (OUT/sweep/, OUT/profiles.csv): they are carried into
    the new folder, never deleted (they used to be)."""
    (tmp / "r" / "sweep").mkdir(parents=True)
    (tmp / "r" / "sweep" / "meta.json").write_text("{}")
    (tmp / "r" / "profiles.csv").write_text("claim_id\n")
    (tmp / "r" / "run.json").write_text(json.dumps({"job_seconds": {"fig3/model/fig3": 0.2}}))
    cli(["run", "--figure", "fig3", "--out", "{tmp}/r", "--quiet"], 0, r"wrote .*r/", one_line=False)(mp, tmp)
    assert (tmp / "r" / "sweep" / "meta.json").read_text() == "{}"
    assert (tmp / "r" / "profiles.csv").read_text() == "claim_id\n" and (tmp / "r" / "REPORT.md").is_file()


def _truncated_meta(mp, tmp):
    (tmp / "w" / "sweep").mkdir(parents=True)
    (tmp / "w" / "sweep" / "meta.json").write_text('{"best": "ab')
    (tmp / "w" / "sweep" / "readings.csv").write_text("reading_id\nab\n")


def _profiles_foreign(mp, tmp, cli):
    import backends

    engine = next((b for b in ("mujoco", "pybullet", "dart") if b in backends.available()), None)
    if engine is None:  # the core env has no engine; the engine envs run this case (tox.ini: -k profiles)
        pytest.skip("needs an installed engine with profiles (mujoco, pybullet or dart)")
    (tmp / "p" / "profiles").mkdir(parents=True)
    (tmp / "p" / "profiles" / "notes.txt").write_text("mine")
    cli(["profiles", "--out", "{tmp}/p", "--quiet", "--backend", engine, "--profile", "native"], 2,
        r"is a non-empty directory that is not a results folder")(mp, tmp)
    assert (tmp / "p" / "profiles" / "notes.txt").read_text() == "mine"


def _accuracy(args, match):
    def run(mp, tmp):
        from backends.accuracy import main

        if "{tmp}/f/sub" in args:
            (tmp / "f").write_text("x")
        err = io.StringIO()
        with redirect_stderr(err):
            code = main([a.format(tmp=tmp) for a in args])
        assert code == 2 and re.search(match, err.getvalue()) and len(err.getvalue().strip().splitlines()) == 1, \
            err.getvalue()
    return run


def _bench_readings_0(mp, tmp):
    from paper_repro.sweep.bench import main

    err = io.StringIO()
    with redirect_stderr(err), pytest.raises(SystemExit) as ei:
        main(["--readings", "0"])
    assert ei.value.code == 2 and "invalid --readings='0': allowed an integer >= 1" in err.getvalue()


# ------------------------------------------------------------------ registration, meshes, removal
def _register(*a, **k):
    def f():
        try:
            backends.register("bad_plant", *a, **k)
        finally:
            if "bad_plant" in backends.registered():
                backends.unregister("bad_plant")
    return f


def _broken_registration_keeps_available(mp, tmp):
    before = backends.available()
    backends.register("ghost2", "ghost_pkg.sub:GhostPlant", module="ghost_pkg.sub", dist="ghost")
    try:
        assert backends.available() == before  # a module under a missing package is "not installed"
    finally:
        backends.unregister("ghost2")


def _urdf_with_mesh(tmp: Path) -> str:
    text = (ROOT / "core" / "robots" / "ur5_grinder.urdf").read_text()
    i = text.index("<link ")
    j = text.index(">", i) + 1
    mesh = '<collision><geometry><mesh filename="meshes/missing_base.stl"/></geometry></collision>'
    p = tmp / "arm.urdf"
    p.write_text(text[:j] + mesh + text[j:])
    return str(p)


def _missing_mesh(engine):
    def run(mp, tmp):
        if engine not in backends.available():
            pytest.skip(f"{engine} not installed")
        with pytest.raises(IP, match=r"meshes exist.*mesh 'meshes/missing_base\.stl' not found \(looked at "):
            backends.make(engine, robot=_urdf_with_mesh(tmp))
    return run


def _removal_text():
    from core.process import PrestonParams, RemovalGrid, removal_map

    removal_map(RemovalGrid(0.0, 0.1), PrestonParams(), ["a"] * 3, 0.0, 1.0, 1.0, 1e-3)


def _scheduler_api(addr):
    def f():
        from paper_repro.executor import DaskExecutor

        DaskExecutor(address=addr)
    return f


def cases(Case, cli, raises) -> list:
    def with_cli(fn):
        return lambda mp, tmp: fn(mp, tmp, cli)

    S = [*SWEEP, "--design", "oat", "--axes", "xd_entry"]
    return [
        # ------------------------------------------------------------ sweep: options
        Case("sweep-out-file", "`sweep --out FILE`", "one line naming the file, before any run (it used to compute "
             "everything first), exit 2",
             cli([*S, "--out", "{tmp}/f"], 2, r"invalid out=.*f': allowed a folder",
                 setup=lambda mp, tmp: (tmp / "f").write_text("keep"))),
        Case("sweep-out-under-file", "`sweep --out FILE/sub`", "one line naming the file, exit 2",
             cli([*S, "--out", "{tmp}/f/sub"], 2, r"allowed a folder \('.*f' is a file\)",
                 setup=lambda mp, tmp: (tmp / "f").write_text("keep"))),
        Case("sweep-seed-negative", "`sweep --design random --seed -1`", "InvalidParameter: an integer >= 0, exit 2",
             cli([*SWEEP, "--design", "random", "--seed", "-1", "--out", "{tmp}/s"], 2, r"invalid seed=-1")),
        Case("sweep-n-huge", "`sweep --design random --n 1000000000`",
             "refused before the design is built: at most 2000 readings unless --force, exit 2",
             cli([*SWEEP, "--design", "random", "--n", "1000000000", "--out", "{tmp}/s"], 2,
                 r"invalid n='random of 1000000000 readings'.*at most 2000 readings per sweep \(--force")),
        Case("sweep-factorial-all-axes", "`sweep --design factorial --axes <all 27 axes>`",
             "refused before enumeration (the size is computed), exit 2", with_cli(_all_axes_factorial)),
        Case("sweep-axes-empty", "`sweep --design oat --axes ''`", "refused (it used to mean every axis), exit 2",
             cli([*SWEEP, "--design", "oat", "--axes", "", "--out", "{tmp}/s"], 2, r"invalid axes=''")),
        Case("sweep-n-0", "`sweep --design random --n 0`", "InvalidParameter: an integer >= 1, exit 2",
             cli([*SWEEP, "--design", "random", "--n", "0", "--out", "{tmp}/s"], 2, r"invalid n=0")),
        Case("sweep-default-axes", "`sweep --design default --axes avic_eta`",
             "refused: --axes does not apply to the default design, exit 2",
             cli([*SWEEP, "--axes", "avic_eta", "--out", "{tmp}/s"], 2, r"no --axes with --design default")),
        Case("sweep-backend-empty", "`sweep --backend ''`", "refused (it used to run model-only), exit 2",
             cli(["sweep", "--serial", "--backend", "", "--out", "{tmp}/s"], 2,
                 r"invalid backend='': allowed one or more of force1d, reference")),
        Case("sweep-scheduler-malformed", "`sweep --scheduler nonsense`",
             "InvalidParameter naming the address form, before any run, exit 2",
             cli([*DASK, "--scheduler", "nonsense", "--out", "{tmp}/s"], 2,
                 r"invalid scheduler='nonsense': allowed a dask scheduler address")),
        Case("sweep-jobs-0", "`sweep --jobs 0`", "InvalidParameter: an integer >= 1, before any run, exit 2",
             cli(["sweep", "--exploratory", "--quiet", "--jobs", "0", "--out", "{tmp}/s"], 2, r"invalid jobs=0")),
        Case("sweep-worker-timeout-negative", "`sweep --worker-timeout -1`",
             "InvalidParameter: 0 < worker_timeout, before any run, exit 2",
             cli([*DASK, "--worker-timeout", "-1", "--out", "{tmp}/s"], 2, r"invalid worker_timeout=-1")),
        Case("sweep-scheduler-unreachable", "`sweep --scheduler tcp://127.0.0.1:PORT` with nothing listening",
             "one line within the declared connect timeout (was 60 s and a 63-line traceback), exit 2",
             with_cli(_unreachable_scheduler)),
        Case("sweep-no-workers", "a scheduler on 127.0.0.1 with no worker",
             "ClusterError: no worker joined within --worker-timeout (was a hang at 0/6); nothing written",
             _no_worker_scheduler),
        Case("sweep-workers-gone", "the only dask worker dies in the middle of the jobs",
             "ClusterError: every worker left with k of n jobs not done, within the worker timeout (was a hang)",
             _workers_gone),
        Case("sweep-worker-other-code", "a dask worker started on another checkout (another code version)",
             "refused by name (its code version differs from the client's); the jobs run on the other worker",
             _other_code_worker),
        Case("sweep-workers-all-other-code", "every dask worker runs another code version",
             "ClusterError naming each worker and its version, before any job", _only_other_code),
        Case("sweep-shrink", "`sweep --out DIR` where DIR/sweep holds readings the new design lacks",
             "refused before any run, naming how many readings would be dropped; --force replaces it",
             with_cli(_shrink_kept)),
        Case("sweep-locked", "a second `sweep` on the same --out while one runs",
             "refused up front naming the writer's pid (was: both exit 0, last writer wins)", with_cli(_locked_sweep)),
        Case("sweep-sigint", "SIGINT during a sweep",
             "exit 130, one line, no traceback; the finished runs are valid cache entries and the same command "
             "resumes; no partial outputs", _sigint_sweep),
        Case("sweep-bench-readings-0", "`python -m paper_repro.sweep.bench --readings 0`",
             "argparse error: an integer >= 1 (was a ZeroDivisionError), exit 2", _bench_readings_0),
        # ------------------------------------------------------------ the cache
        Case("cache-entry-empty-rows", "a cache entry `{\"rows\": [], \"error\": null}`",
             "named on stderr, deleted and recomputed (it used to change the best reading)",
             _bad_entry('{"rows": [], "error": null}')),
        Case("cache-entry-truncated", "a truncated cache entry", "named on stderr, deleted and recomputed (was a "
             "traceback not naming the file)", _bad_entry('{"rows": [{"claim_id": "fig10a.aic.max", "bac')),
        Case("cache-entry-nan", "a cache entry whose measured value is a string",
             "named, deleted and recomputed", _bad_entry(json.dumps(
                 {"rows": [{"claim_id": "x", "backend": "force1d", "variant": "primary", "measured": "1"}],
                  "error": None, "seconds": 1.0, "pid": 1, "job": "fig10/force1d", "reading": {}}))),
        Case("cache-key-urdf-sweep", "the URDF's masses edited in a copy of the project, then the same sweep",
             "the cache misses: every run is recomputed (was \"3 runs (3 cached)\")", _urdf_edit_misses),
        Case("cache-key-urdf", "an edit of `core/robots/ur5_grinder.urdf`", "a new cache key",
             _input_edit("core/robots/ur5_grinder.urdf", lambda t: t.replace("<robot", "<!-- e --><robot", 1))),
        Case("cache-key-removal", "an edit of `paper_repro/removal.py` (was missing from the key)", "a new cache key",
             _input_edit("paper_repro/removal.py", lambda t: t + "\n# edit\n")),
        Case("cache-key-claims", "an edit of `paper_repro/claims.csv`", "a new cache key",
             _input_edit("paper_repro/claims.csv", lambda t: t + "\n")),
        Case("cache-key-space", "an edit of `paper_repro/space.toml`", "a new cache key",
             _input_edit("paper_repro/space.toml", lambda t: t + "\n# edit\n")),
        Case("cache-key-calibration", "an edit of `paper_repro/data/calibration.json`", "a new cache key",
             _input_edit("paper_repro/data/calibration.json", lambda t: t + " ")),
        Case("cache-key-versions", "another installed numba version", "a new cache key", _version_bump),
        # ------------------------------------------------------------ the folder swap and its lock
        Case("swap-sigterm-mid-write", "SIGTERM while a command writes its output set",
             "the old set is left whole (was a mix of a 3-reading readings.csv and a 9-reading meta.json); no "
             "temporary folder or lock left", _sigterm_mid_write),
        Case("swap-foreign-entry", "a folder swap over a folder holding a file the command did not write",
             "WouldLose naming the file; the new set is kept and named; --force replaces, 0755", _swap_refuses_foreign),
        Case("swap-stale-lock", "a lock file left by a killed writer", "taken over (its pid is gone)",
             _stale_lock_taken_over),
        Case("cli-run-locked", "`run --out DIR` while another process writes DIR",
             "one line naming the writer's pid, exit 2", with_cli(_locked_run)),
        Case("cli-run-keeps-other-sets", "`run --out DIR` where DIR holds DIR/sweep/ and DIR/profiles.csv",
             "both are carried into the new folder unchanged (they used to be deleted); --force drops them",
             with_cli(_run_keeps_other_sets)),
        # ------------------------------------------------------------ run --reading
        Case("cli-reading-shrink", "`run --reading literal --figure fig3` into a --reading folder of every job",
             "refused before any job, naming the jobs it would lose (31 traces used to become 2); --force",
             with_cli(_run_reading_shrink)),
        Case("cli-reading-meta-truncated", "`run --reading best` with a truncated SWEEP/sweep/meta.json",
             "one line naming the file (was a JSONDecodeError traceback), exit 2",
             cli(["run", "--reading", "best", "--sweep", "{tmp}/w", "--out", "{tmp}/r", "--quiet"], 2,
                 r"meta\.json' is unreadable", setup=_truncated_meta)),
        Case("cli-reading-empty", "`run --reading ''`", "one line: give literal, best or a reading id (it used to "
             "start a full literal run), exit 2",
             cli(["run", "--reading", "", "--out", "{tmp}/r", "--quiet"], 2, r"--reading '': give 'literal'")),
        Case("cli-reading-profile-typo", "`run --reading literal --profile nativ`",
             "UnknownProfile with a hint (--profile is honoured under a reading), exit 2",
             cli(["run", "--reading", "literal", "--profile", "nativ", "--out", "{tmp}/r", "--quiet"], 2,
                 r"invalid profile='nativ'.*did you mean 'native'")),
        Case("cli-reading-task-scale", "`run --reading literal --task-scale -5`",
             "refused: --task-scale does not combine with --reading, exit 2",
             cli(["run", "--reading", "literal", "--task-scale", "-5", "--out", "{tmp}/r", "--quiet"], 2,
                 r"--task-scale do not combine with it")),
        Case("cli-backend-empty", "`run --backend ''`", "UnknownBackend: unknown backend '', exit 2",
             cli(["run", "--backend", "", "--out", "{tmp}/r", "--quiet"], 2, r"unknown backend ''")),
        # ------------------------------------------------------------ profiles, accuracy, removal
        Case("profiles-out-under-file", "`profiles --out FILE/sub`", "one line naming the file, exit 2",
             cli(["profiles", "--out", "{tmp}/f/sub", "--quiet"], 2, r"lies under .*f', which is a file",
                 setup=lambda mp, tmp: (tmp / "f").write_text("x"))),
        Case("profiles-foreign", "`profiles --out DIR` where DIR/profiles/ holds someone else's files",
             "refused before any job, never deleted (it used to be deleted), exit 2", with_cli(_profiles_foreign)),
        Case("accuracy-fine-coarser", "`backends.accuracy --fine-ms 2 --dt-ms 0.1`",
             "InvalidParameter: the reference step must be below the smallest checked step, exit 2",
             _accuracy(["--out", "{tmp}/a", "--fine-ms", "2", "--dt-ms", "0.1"], r"invalid --fine-ms=2.0.*below")),
        Case("accuracy-out-under-file", "`backends.accuracy --out FILE/sub`", "one line naming --out, exit 2",
             _accuracy(["--out", "{tmp}/f/sub"], r"invalid --out=.*a folder that can be created")),
        Case("removal-help", "`python -m paper_repro.removal --help`",
             "prints the usage and exits 0 (it used to run the 30 s benchmark)", _removal_help),
        Case("removal-map-text", "`removal_map(grid, params, s=['a'] * n, ...)`",
             "InvalidParameter naming s (was a numpy ValueError)", raises(IP, r"invalid s=\['a'", _removal_text)),
        # ------------------------------------------------------------ registration and meshes
        Case("register-not-plant", "`backends.register('x', int)`",
             "InvalidParameter: a subclass of Plant (it used to fail only at make)",
             raises(IP, r"entry_point=<class 'int'>.*subclass of backends\.base\.Plant", _register(int))),
        Case("register-bad-entry", "`backends.register('x', 'a.:B')`", "InvalidParameter: 'package.module:Class'",
             raises(IP, r"entry_point='a\.:B'", _register("a.:B"))),
        Case("register-missing-module", "`backends.register('x', 'nope_mod.sub:B')` (no simulator module)",
             "InvalidParameter: the module is not found",
             raises(IP, r"module 'nope_mod\.sub' not found", _register("nope_mod.sub:B"))),
        Case("register-missing-class", "`backends.register('x', 'backends.reference.rigid6:Nope')`",
             "InvalidParameter: no such class in the module",
             raises(IP, r"no class 'Nope'", _register("backends.reference.rigid6:Nope"))),
        Case("register-kwargs-dt", "`backends.register(..., kwargs={'dt': 5})`",
             "InvalidParameter: dt, robot and contact are make()'s own arguments",
             raises(IP, r"kwargs=\{'dt': 5\}.*\(dt given\)",
                    _register("backends.reference.rigid6:ReferencePlant", kwargs={"dt": 5}))),
        Case("register-kwargs-unknown", "`backends.register(..., kwargs={'frction': 1})`",
             "InvalidParameter listing the plant's keyword names",
             raises(IP, r"keyword names of 'bad_plant'.*friction.*unknown frction",
                    _register("backends.reference.rigid6:ReferencePlant", kwargs={"frction": 1}))),
        Case("register-kwargs-bad-value", "`backends.register(..., kwargs={'qd_max': 'x'})`",
             "InvalidParameter: the type of the plant's own default (a finite real number)",
             raises(IP, r"kwargs\['qd_max'\]='x': allowed a finite real number",
                    _register("backends.reference.rigid6:ReferencePlant", kwargs={"qd_max": "x"}))),
        Case("register-kwargs-bad-profile", "`backends.register(..., kwargs={'profile': 'nativ'})`",
             "UnknownProfile with a hint", raises(IP, r"profile='nativ'.*did you mean 'native'",
                                                  _register("backends.reference.rigid6:ReferencePlant",
                                                            kwargs={"profile": "nativ"}))),
        Case("register-broken-keeps-available", "a registration whose module's package is missing",
             "`available()` still lists the others (it used to raise for every later call)",
             _broken_registration_keeps_available),
        Case("mesh-missing-pybullet", "a URDF naming a missing mesh, on PyBullet",
             "InvalidParameter naming the link and the mesh (was a pybullet.error)", _missing_mesh("pybullet")),
        Case("mesh-missing-dart", "a URDF naming a missing mesh, on DART",
             "InvalidParameter naming the link and the mesh", _missing_mesh("dart")),
    ]
