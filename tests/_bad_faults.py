"""Bad inputs of issue 26 closed in its second pass (rows of docs/BAD_INPUTS.md, appended to
``tests/test_bad_inputs.py``'s ``CASES`` after ``tests/_bad_surfaces.py``'s): the ``--robot`` sweep's cache key
on the user's robot files and options, register-time checks of every registered keyword (a None default too),
locks written on another host.  All fast: no simulation (a ``--robot`` sweep is stopped at its announce line)."""
from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from _bad_surfaces import _register  # the registration probe the surfaces' rows use

import backends
from core.errors import InvalidParameter, InvalidShape

ROOT = Path(__file__).resolve().parents[1]
IP = InvalidParameter
URDF = ROOT / "core" / "robots" / "ur5_grinder.urdf"
MESH = '<collision><geometry><mesh filename="meshes/base.stl"/></geometry></collision>'


# ------------------------------------------------------------------ the --robot sweep's cache key
def _user_robot(tmp: Path) -> Path:
    """A user's robot in ``tmp/arm``: the project URDF renamed, its first link given an existing mesh."""
    d = tmp / "arm"
    (d / "meshes").mkdir(parents=True)
    (d / "meshes" / "base.stl").write_bytes(b"solid base\nendsolid base\n")
    text = URDF.read_text()
    j = text.index(">", text.index("<link ")) + 1
    (d / "arm.urdf").write_text(text[:j] + MESH + text[j:])
    return d / "arm.urdf"


def _load(urdf, **k):
    from paper_repro.robot_task import load_robot

    return load_robot(str(urdf), "tool_tip", **k)


def _key_moves(edit):
    """``edit(mp, tmp, urdf)`` (a file edit or other options) changes the ``--robot`` cache key; the same
    inputs give the same key."""
    def run(mp, tmp):
        from paper_repro.sweep.cache import robot_key

        mp.setenv("HFPC_ROBOT_CACHE", str(tmp / "robot-cache"))
        urdf = _user_robot(tmp)
        before = robot_key(_load(urdf))
        assert robot_key(_load(urdf)) == before  # deterministic
        after = robot_key(edit(mp, tmp, urdf))
        assert after != before and after.startswith("arm-"), (before, after)
    return run


def _edit_mass(mp, tmp, urdf):
    text = urdf.read_text()
    new = re.sub(r'(<mass value=")([0-9.]+)(")', lambda m: f"{m[1]}{float(m[2]) * 1.1!r}{m[3]}", text, count=1)
    assert new != text
    urdf.write_text(new)
    return _load(urdf)


def _edit_mesh(mp, tmp, urdf):
    (urdf.parent / "meshes" / "base.stl").write_bytes(b"solid base\nfacet\nendsolid base\n")
    return _load(urdf)


def _profile(mp, tmp, urdf):
    """The same options through a robot profile whose content differs (a comment only)."""
    import argparse

    from paper_repro.robot_options import add_arguments, load_from_args

    prof = tmp / "arm.toml"
    prof.write_text("# my arm\n")
    ap = argparse.ArgumentParser()
    ap.add_argument("--robot")
    ap.add_argument("--tool-frame")
    ap.add_argument("--task-scale", type=float)
    add_arguments(ap)
    spec = load_from_args(ap.parse_args(["--robot", str(urdf), "--tool-frame", "tool_tip", "--robot-profile",
                                         str(prof)]))
    from paper_repro.sweep.cache import robot_key

    prof.write_text("# my arm, edited\n")
    again = load_from_args(ap.parse_args(["--robot", str(urdf), "--tool-frame", "tool_tip", "--robot-profile",
                                          str(prof)]))
    assert robot_key(again) != robot_key(spec)
    return spec


def _finish(engine, seen) -> None:
    for cache, t in seen:
        p = engine._cache_path(cache, t)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps({"rows": [{"claim_id": "x", "backend": "reference", "variant": "primary",
                                           "measured": 1.0}], "error": None, "seconds": 1.0, "pid": 1, "job": t.job,
                                 "reading": dict(t.reading.items)}))


class _Stop(Exception):
    pass


def announced(out, **kw) -> str:
    """The announce line of ``run_sweep(out, **kw)`` (exploratory, serial); the sweep is stopped there, before any
    run (the line counts the cached runs)."""
    from paper_repro.sweep.run import run_sweep

    lines = []

    def stop(line):
        lines.append(line)
        raise _Stop

    with pytest.raises(_Stop):
        run_sweep(out, exploratory=True, progress=False, executor="serial", announce=stop, **kw)
    return lines[0]


def _sweep_misses(mp, tmp):
    """``sweep --robot`` on a copy of a user's URDF: the same inputs hit the cache, an edit of the URDF's masses
    (or of a mesh) misses it (every run to compute).  The sweep is stopped at its announce line (no run)."""
    from paper_repro.sweep import engine

    mp.setenv("HFPC_ROBOT_CACHE", str(tmp / "robot-cache"))
    urdf = _user_robot(tmp)
    seen = []
    real = engine.cached
    mp.setattr(engine, "cached", lambda cache, t, quiet=False: seen.append((cache, t)) or real(cache, t, quiet))

    def sweep():
        seen.clear()
        line = announced(tmp / "s", design="random", n=1, plants=("reference",), with_literal_only=False,
                         robot=_load(urdf))
        return re.search(r"\((\d+) cached, (\d+) to compute\)", line).groups()

    n = sweep()[1]
    assert int(n) >= 1
    _finish(engine, seen)  # as if those runs had finished: valid entries in the folder the sweep reads
    assert sweep() == (n, "0")  # same inputs: all cached
    _edit_mass(mp, tmp, urdf)
    assert sweep() == ("0", n)  # the URDF edited in the copy: the cache misses
    _finish(engine, seen)  # the edited URDF's runs finished too; then a mesh it names is edited: a miss again
    assert sweep() == (n, "0")
    _edit_mesh(mp, tmp, urdf)
    assert sweep() == ("0", n)


def _sigint_workers(mp, tmp):
    """Ctrl-C during a sweep on the local dask cluster reaches the whole process group: the client stops with one
    line (``sweep-sigint``); its workers ignore SIGINT and log nothing below CRITICAL, so they print no
    traceback (a worker's heartbeat to the closing scheduler was a 31-line ``Failed to communicate`` log)."""
    import logging

    from paper_repro.executor import DaskExecutor

    ex = DaskExecutor(jobs=1, worker_timeout=120)
    try:
        c = ex.client
        assert set(c.run(signal.getsignal, signal.SIGINT).values()) == {signal.SIG_IGN}
        assert set(c.run(logging.getLogger("distributed").getEffectiveLevel).values()) == {logging.CRITICAL}
        assert set(c.run(logging.getLogger("distributed.worker").getEffectiveLevel).values()) == {logging.CRITICAL}
    finally:
        ex.close()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the client's Ctrl-C is its own


_SWEEPER = "import sys\nfrom paper_repro.cli import main\nsys.exit(main(sys.argv[1:]))\n"


def _sigterm_sweep(mp, tmp):
    """SIGTERM in the middle of a real ``sweep --force`` over an existing sweep: exit 130 and one line; the old set
    is left whole (every file as it was), no temporary folder or lock is left, the finished runs are cached."""
    from _bad_surfaces import _entries  # (it imports this module's ``announced`` lazily too: no cycle at import)

    old = tmp / "s" / "sweep"
    old.mkdir(parents=True)
    for name in ("readings.csv", "meta.json", "SWEEP.md"):
        (old / name).write_text(f"old {name}")
    args = ["sweep", "--serial", "--exploratory", "--quiet", "--fig10-only", "--backend", "force1d", "--design",
            "oat", "--axes", "xd_entry", "--force", "--out", str(tmp / "s")]
    p = subprocess.Popen([sys.executable, "-c", _SWEEPER, *args], env={**os.environ, "PYTHONPATH": str(ROOT)},
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while not _entries(old):
        assert p.poll() is None and time.monotonic() - t0 < 300, p.communicate()
        time.sleep(0.05)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    assert _entries(old)  # the finished runs stay cached
    assert p.returncode == 130 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert sorted(os.listdir(old)) == ["SWEEP.md", "cache", "meta.json", "readings.csv"]
    assert all((old / n).read_text() == f"old {n}" for n in ("readings.csv", "meta.json", "SWEEP.md"))
    assert os.listdir(tmp / "s") == ["sweep"]  # no .sweep.tmp-* folder, no .sweep.lock


def _readme_numbers_help(mp, tmp):
    """``python -m paper_repro.readme_numbers --help`` prints its usage (it used to ignore every argument and run
    the README check; ``--writ`` was a silent check)."""
    import io
    from contextlib import redirect_stderr, redirect_stdout

    from paper_repro.readme_numbers import main

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), pytest.raises(SystemExit) as ei:
        main(["--help"])
    assert ei.value.code == 0 and out.getvalue().startswith("usage: python -m paper_repro.readme_numbers")
    with redirect_stderr(err), pytest.raises(SystemExit) as ei:
        main(["--writ"])
    assert ei.value.code == 2 and "unrecognized arguments: --writ" in err.getvalue()


def _profiles_shrink(mp, tmp, cli):
    """``profiles`` over an OUT/profiles/ holding jobs this run does not recompute: refused before any job, naming
    them; nothing deleted."""
    engine = next((b for b in ("mujoco", "pybullet", "dart") if b in backends.available()), None)
    if engine is None:  # the core env has no engine; the engine envs run this case (tox.ini: -k profiles)
        pytest.skip("needs an installed engine with profiles (mujoco, pybullet or dart)")
    (tmp / "p" / "profiles").mkdir(parents=True)
    job = "fig8_9/nosuch@defaults/fig8_9"
    (tmp / "p" / "profiles" / "run.json").write_text(json.dumps({"job_seconds": {job: 1.0}}))
    cli(["profiles", "--out", "{tmp}/p", "--quiet", "--backend", engine, "--profile", "native"], 2,
        rf"holds results this run would not recompute \({re.escape(job)}\).*--force")(mp, tmp)
    assert json.loads((tmp / "p" / "profiles" / "run.json").read_text()) == {"job_seconds": {job: 1.0}}


# ------------------------------------------------------------------ registration
REF = "backends.reference.rigid6:ReferencePlant"


def _engine_register(engine, kw):
    def f():
        if engine not in backends.available():
            pytest.skip(f"{engine} not installed")
        s = backends.spec(engine)
        _register(s.entry_point, module=s.module, kwargs=kw)()
    return f


_BROKEN = "class P:\n    pass\n\n\nraise RuntimeError('this plant module is broken')\n"


def _broken_import_keeps_available(mp, tmp):
    """A registration with options whose module fails to import: refused at register, naming the entry; the
    other plants stay available and a later make works."""
    (tmp / "brokenplant.py").write_text(_BROKEN)
    mp.syspath_prepend(str(tmp))
    before = backends.available()
    with pytest.raises(IP, match=r"entry_point='brokenplant:P'.*RuntimeError: this plant module is broken"):
        backends.register("brk", "brokenplant:P", module="brokenplant", kwargs={"x": 1})
    assert "brk" not in backends.registered() and backends.available() == before


# ------------------------------------------------------------------ locks of another host
def _foreign_lock(mp, tmp, host="build-07"):
    from core._io import lock_path

    p = lock_path(tmp / "o")
    p.write_text(json.dumps({"pid": os.getpid(), "host": host, "command": "paper_repro sweep"}))
    return p


def _other_host_lock(mp, tmp):
    """A lock written on another host (a shared filesystem): refused with one line naming the host, pid and lock
    file and how to remove it; never broken (its pid cannot be checked here), even when that pid is dead here."""
    from core._io import OutputLocked, staged

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    from core._io import lock_path

    p = lock_path(tmp / "o")
    p.write_text(json.dumps({"pid": dead.pid, "host": "build-07", "command": "paper_repro sweep"}))
    with pytest.raises(OutputLocked) as ei:
        with staged(tmp / "o"):
            pass
    msg = str(ei.value)
    assert "\n" not in msg and f"pid {dead.pid} on host 'build-07'" in msg and str(p) in msg, msg
    assert f"rm {p}" in msg and socket.gethostname() in msg, msg
    assert json.loads(p.read_text())["host"] == "build-07" and not (tmp / "o").exists()  # left alone


def _other_host_lock_cli(mp, tmp, cli):
    p = _foreign_lock(mp, tmp / "x")
    cli(["run", "--figure", "fig3", "--out", str(tmp / "x" / "o"), "--quiet"], 2,
        rf"locked by pid {os.getpid()} on host 'build-07'.*remove the lock file: rm {re.escape(str(p))}")(mp, tmp)
    assert p.is_file()


def _same_host_lock_written(mp, tmp):
    """A lock this host writes names the host (so another host refuses it) and its pid; a same-host lock whose
    pid is gone is still taken over (``swap-stale-lock``)."""
    from core._io import lock_path, output_lock

    with output_lock(tmp / "o", "test") as p:
        held = json.loads(Path(p).read_text())
    assert held == {"pid": os.getpid(), "host": socket.gethostname(), "command": "test"}
    assert not lock_path(tmp / "o").exists()


def cases(Case, cli, raises) -> list:
    def prep2(fn):
        return lambda mp, tmp: fn(mp, tmp, cli)

    def prep(fn):
        def run(mp, tmp):
            (tmp / "x").mkdir()
            fn(mp, tmp, cli)
        return run

    return [
        # ------------------------------------------------------------ the --robot sweep's cache key
        Case("robot-sweep-urdf-edit", "`sweep --robot COPY.urdf`, then the copy's masses edited, then the same sweep",
             "the cache misses: every run to compute (it used to key on the derived description only, never the "
             "meshes or the profile); same inputs: all cached", _sweep_misses),
        Case("robot-key-urdf", "an edit of the user's URDF (`--robot`)", "a new `--robot` cache key",
             _key_moves(_edit_mass)),
        Case("robot-key-mesh", "an edit of a mesh the user's URDF names", "a new `--robot` cache key",
             _key_moves(_edit_mesh)),
        Case("robot-key-lock", "another `--lock J=V`", "a new `--robot` cache key",
             _key_moves(lambda mp, tmp, u: _load(u, lock={"wrist_3_joint": 0.1}))),
        Case("robot-key-task-scale", "another `--task-scale`", "a new `--robot` cache key",
             _key_moves(lambda mp, tmp, u: _load(u, task_scale=0.9))),
        Case("robot-key-tool-rpy", "a `--tool-rpy`", "a new `--robot` cache key",
             _key_moves(lambda mp, tmp, u: _load(u, tool_rpy=(0.0, 0.0, 0.5)))),
        Case("robot-key-regularise", "a `--regularise-inertia EPS`", "a new `--robot` cache key",
             _key_moves(lambda mp, tmp, u: _load(u, regularise_inertia=1e-3))),
        Case("robot-key-profile", "an edit of the `--robot-profile` file", "a new `--robot` cache key",
             _key_moves(_profile)),
        Case("sweep-out-empty", "`sweep --out ''`", "one line: a folder path (it used to sweep into ./sweep/ of the "
             "current directory), exit 2", cli(["sweep", "--serial", "--exploratory", "--quiet", "--out", ""], 2,
                                                r"invalid out='': allowed a folder path")),
        Case("readme-numbers-help", "`python -m paper_repro.readme_numbers --help` (and `--writ`)",
             "prints the usage, exit 0 (it used to run the check and ignore the option); `--writ` is an argparse "
             "error, exit 2", _readme_numbers_help),
        Case("sweep-sigterm-old-set", "SIGTERM in the middle of `sweep --force` over an existing sweep",
             "exit 130, one line; the old set is left whole (each file unchanged), no temporary folder or lock left",
             _sigterm_sweep),
        Case("sweep-sigint-workers", "Ctrl-C (SIGINT to the process group) during a sweep on the local dask cluster",
             "the workers ignore it and log nothing below CRITICAL (a worker's heartbeat traceback used to follow the "
             "client's line); the client stops with one line", _sigint_workers),
        Case("profiles-shrink", "`profiles --out DIR` where DIR/profiles/ holds jobs this run does not recompute",
             "refused before any job naming them (--force replaces), exit 2; nothing deleted", prep2(_profiles_shrink)),
        # ------------------------------------------------------------ registration: every keyword at register
        Case("register-kwargs-none-default", "`backends.register(..., kwargs={'friction': 3})` (default None)",
             "InvalidParameter from the plant's own check (it used to pass until make)",
             raises(IP, r"invalid friction=3: allowed None or a core\.plant_models\.FrictionParams",
                    _register(REF, kwargs={"friction": 3}))),
        Case("register-kwargs-sensor", "`backends.register(..., kwargs={'sensor': 'x'})`",
             "InvalidParameter: None or a SensorParams", raises(IP, r"invalid sensor='x'",
                                                                 _register(REF, kwargs={"sensor": "x"}))),
        Case("register-kwargs-tool-frame", "`backends.register(..., kwargs={'tool_frame': 3})`",
             "InvalidParameter: None or a frame name", raises(IP, r"invalid tool_frame=3",
                                                               _register(REF, kwargs={"tool_frame": 3}))),
        Case("register-kwargs-range", "`backends.register(..., kwargs={'substeps': 0})`",
             "InvalidParameter: an integer in [1, 1000] (make()'s range, not only the type)",
             raises(IP, r"invalid substeps=0: allowed an integer in \[1, 1000\]",
                    _register(REF, kwargs={"substeps": 0}))),
        Case("register-kwargs-qd-max-negative", "`backends.register(..., kwargs={'qd_max': -1})`",
             "InvalidParameter: qd_max > 0", raises(IP, r"invalid qd_max=-1: allowed qd_max > 0",
                                                    _register(REF, kwargs={"qd_max": -1}))),
        Case("register-kwargs-gravity", "`backends.register(..., kwargs={'gravity': (1, 2)})`",
             "InvalidShape: shape (3,)", raises(InvalidShape, r"invalid gravity=\(1, 2\)",
                                                _register(REF, kwargs={"gravity": (1, 2)}))),
        Case("register-kwargs-reference-native", "`backends.register('x', reference, kwargs={'profile': 'native'})`",
             "InvalidParameter: the reference plant has only the normalised profile",
             raises(IP, r"invalid profile='native': allowed 'normalised'",
                    _register(REF, kwargs={"profile": "native"}))),
        Case("register-kwargs-joint-limits", "`backends.register(<mujoco>, kwargs={'joint_limits': 5})`",
             "InvalidParameter: None, True or False", raises(IP, r"invalid joint_limits=5",
                                                              _engine_register("mujoco", {"joint_limits": 5}))),
        Case("register-kwargs-integrator", "`backends.register(<mujoco>, kwargs={'integrator': 'RK5'})`",
             "InvalidParameter listing MuJoCo's integrators",
             raises(IP, r"invalid integrator='RK5': allowed None or one of \['Euler'",
                    _engine_register("mujoco", {"integrator": "RK5"}))),
        Case("register-kwargs-native-friction", "`backends.register(<pybullet>, kwargs={'profile': 'native', "
             "'native_friction': False})`", "InvalidParameter: the profile's friction (make()'s check)",
             raises(IP, r"invalid native_friction=False: allowed None or True with profile='native'",
                    _engine_register("pybullet", {"profile": "native", "native_friction": False}))),
        Case("register-kwargs-workpiece-mass", "`backends.register(<dart>, kwargs={'workpiece_mass': -1})`",
             "InvalidParameter: None or 1e-4 <= workpiece_mass <= 100 kg",
             raises(IP, r"invalid workpiece_mass=-1", _engine_register("dart", {"workpiece_mass": -1}))),
        Case("register-broken-import-keeps-available", "a registration with options whose module raises on import",
             "InvalidParameter naming the entry and the error at register; `available()` of the others "
             "unchanged", _broken_import_keeps_available),
        # ------------------------------------------------------------ locks of another host
        Case("lock-other-host", "a lock file written by another host (a shared filesystem), its pid dead here",
             "OutputLocked, one line naming the host, pid and lock file and `rm LOCK`; never broken",
             _other_host_lock),
        Case("cli-run-locked-other-host", "`run --out DIR` whose lock was written by another host",
             "one line naming the host, pid and how to remove the lock, exit 2; the lock is left", prep(
                 _other_host_lock_cli)),
        Case("lock-names-host", "a lock this host writes", "holds its pid, host and command (another host "
             "refuses it); removed when the writer ends", _same_host_lock_written),
    ]
