"""``python -m backends.bench [--json FILE] [--backend NAME ...] [--n N] [--repeat R] [--free-space]``.

Per installed backend, in ONE run, microseconds per step (medians; the machine's
load is not controlled, so read the numbers as indicative):

The logged hybrid loop (the loop every 6-DOF scenario runs: grinding task,
hybrid AVIC + DOB-NFTSMC, analytic contact, F/T sensor model with noise,
quantisation and a one-cycle delay, ur5_like friction, logging through
``core.runner.run_closed_loop``):

* ``engine``: the raw engine step, ``_engine_step`` + ``_engine_q_qd`` of the
  adapter (no contact, sensor, friction or checks);
* ``plant``: ``Plant.step`` with contact, friction and sensor (the engine included);
* ``controller``: the hybrid controller's step alone (``ctrl(t, q, qd, w, out)``);
* ``loop``: the full logged loop per step: the slope of ``run_closed_loop``'s wall time
  between runs of ``--T`` and ``2 --T`` seconds (median of ``--repeat`` pairs), so the
  per-run set-up (controller reset, DataFrame) is left out; it is reported as ``setup_ms``.
  Process CPU time (``time.process_time``), not wall time, so that other processes on a
  shared machine do not count; the per-call figures are medians of ``perf_counter_ns``;
* ``overhead`` = loop - engine - controller (target <= 5 us, moonshot 3 us).

The 1-DOF Fig. 10 loop (``run_force_1d``, AVIC, 0.2 ms, one stiffness event, sensor
noise, resolution and delay): µs per step as the same T/2T slope (target <= 2 us).

``--free-space`` adds the older free-space figure (plant step vs the compiled
DOB-NFTSMC joint controller with no contact, sensor or logging; ratio target <= 2).
The adapter cost (always printed; free motion, no contact, sensor or friction):

* ``raw``: the adapter's ``raw_step(tau)``: only the engine's own calls (MuJoCo
  ``qfrc_applied`` + ``mj_step``; PyBullet ``setJointMotorControlArray`` +
  ``stepSimulation``; DART ``setForces`` + ``World.step``; the reference plant one ABA
  + Euler update);
* ``adapter``: ``Plant.step(tau)`` + ``Plant.state()`` (checks, the compiled pre/post
  step, the state read and its copies);
* ``loop``: the closed loop with the compiled DOB-NFTSMC joint controller
  (``state()``, controller, ``step()``);
* ``adapter / raw`` (target <= 1.5) and ``loop / raw`` (target <= 2).

Each figure is the median of ``--n`` calls after a warm-up, the three interleaved in
rounds so that a change of machine load hits them alike.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import backends
from core._io import write_json

Q0 = np.array([0.0, -1.2, 1.4, -1.8, -1.5708, 0.0])
DT = 1e-3
TARGETS = {"overhead_us": 5.0, "overhead_moonshot_us": 3.0, "force1d_us": 2.0, "free_space_ratio": 2.0,
           "adapter_vs_raw": 1.5, "loop_vs_raw": 2.0}


def _reference(t: float):
    w = 2 * np.pi * 0.5
    a = np.array([0.2, 0.15, 0.15, 0.2, 0.2, 0.3])
    return Q0 + a * np.sin(w * t), a * w * np.cos(w * t), -a * w * w * np.sin(w * t)


def _median_per_call(fn, n: int, warm: int = 300) -> float:
    pc = time.perf_counter_ns
    for _ in range(warm):
        fn()
    ts = np.empty(n)
    for i in range(n):
        a = pc()
        fn()
        ts[i] = pc() - a
    return float(np.median(ts)) / 1e3


def grinding_setup(name: str):
    """(plant, controller, q0, disturbances) of the grinding AVIC scenario (uncalibrated force gains)."""
    from core.force.controllers import make_force_controller
    from core.hybrid import GrindingTask, HybridController
    from core.model import RobotModel
    from core.params import DOBParams, NFTSMCParams
    from core.plant_models import FrictionParams, SensorParams
    from core.runner import Disturbance

    task = GrindingTask.spoke(duration=30.0, t_approach=1.0, path_time=28.5, f_d=25.0)
    model = RobotModel()
    q0 = task.initial_configuration(model)
    ctrl = HybridController(model, task, make_force_controller("avic", DT), NFTSMCParams.paper_fig8(), DOBParams(),
                            dt=DT)
    plant = backends.make(name, dt=DT, contact=backends.Contact(task.surface, 3500.0, 0.0),
                          sensor=SensorParams(noise_std=0.05, resolution=0.05, delay_steps=1, seed=7),
                          friction=FrictionParams.ur5_like())
    w = np.zeros(6)
    w[:3] = -20.0 * task.normal
    return plant, ctrl, q0, [Disturbance(1.5, 0.5, wrench=w)]


def bench_hybrid(name: str, n: int, T: float, repeat: int) -> dict:
    from core.runner import run_closed_loop

    plant, ctrl, q0, dist = grinding_setup(name)
    try:
        # per-step cost of the loop = slope between runs of T and 2T (the per-run set-up cancels)
        s1, s2 = int(round(T / DT)), int(round(2 * T / DT))
        loops, fixed = [], []
        for _ in range(repeat):
            w = []
            for TT in (T, 2 * T):
                a = time.process_time()
                run_closed_loop(plant, ctrl, TT, q0, disturbances=dist)
                w.append(time.process_time() - a)
            slope = (w[1] - w[0]) / (s2 - s1)
            loops.append(slope * 1e6)
            fixed.append((w[0] - slope * s1) * 1e3)
        loop = float(np.median(loops))
        # one more closed-loop stretch, step by step: the controller call, Plant.step (contact, friction,
        # sensor, checks) and, through a timing wrapper, the adapter's raw engine step inside it
        pc = time.perf_counter_ns
        te, tc, tp = np.empty(n), np.empty(n), np.empty(n)
        eng = plant._engine_step
        slot = [0]

        def timed_engine(tot):
            a = pc()
            eng(tot)
            plant._engine_q_qd()
            te[slot[0]] = pc() - a
        plant._engine_step = timed_engine
        plant.reset(q0)
        st = plant.state()
        ctrl.reset(st.t, st.q, st.qd)
        out = np.zeros(plant.dof)
        warm = 300
        for i in range(n + warm):
            slot[0] = max(0, i - warm)
            st = plant.state()
            wr = plant.tool_wrench()
            a = pc()
            ctrl(st.t, st.q, st.qd, wr, out)
            b = pc()
            plant.step(out)
            c = pc()
            if i >= warm:
                tc[i - warm] = b - a
                tp[i - warm] = c - b
        del plant._engine_step
        engine, controller, plant_us = (float(np.median(x)) / 1e3 for x in (te, tc, tp))
    finally:
        plant.close()
    return {"engine_us": engine, "plant_us": plant_us, "controller_us": controller, "loop_us": loop,
            "loop_runs_us": loops, "setup_ms": float(np.median(fixed)), "overhead_us": loop - engine - controller,
            "T": T, "n": n}


def bench_force1d(T: float = 3.0, repeat: int = 3) -> dict:
    from backends.reference.force1d import EnvironmentEvent, ForcePlant1D, SensorModel, run_force_1d
    from core.force.controllers import make_force_controller
    from core.force.params import ContactParams

    dt = 2e-4
    plant = ForcePlant1D(contact=ContactParams(k_e=3500.0, b_e=0.0, x_e=0.055),
                         events=(EnvironmentEvent(1.5, 0.0, k_e=5500.0),),
                         sensor=SensorModel(noise_std=0.05, resolution=0.05, delay_steps=1, seed=3))
    s1, s2 = int(round(T / dt)), int(round(2 * T / dt))
    run_force_1d(make_force_controller("avic", dt), plant, 15.0, T, dt)  # compilation / cache loading
    runs, fixed = [], []
    for _ in range(repeat):  # per-step cost = slope between T and 2T (set-up and DataFrame cancel)
        w = []
        for TT in (T, 2 * T):
            a = time.process_time()
            run_force_1d(make_force_controller("avic", dt), plant, 15.0, TT, dt)
            w.append(time.process_time() - a)
        slope = (w[1] - w[0]) / (s2 - s1)
        runs.append(slope * 1e6)
        fixed.append((w[0] - slope * s1) * 1e3)
    return {"step_us": float(np.median(runs)), "runs_us": runs, "setup_ms": float(np.median(fixed)), "steps": s1}


def bench_free_space(name: str, n: int) -> dict:
    from core.model import RobotModel
    from core.params import DOBParams, NFTSMCParams
    from core.position.fast import CompiledJointController, TabulatedReference

    plant = backends.make(name, dt=DT)
    try:
        model = RobotModel()
        plant.reset(Q0)
        tau = model.gravity(Q0)

        def ps():
            plant.step(tau)
            plant.state()
        alone = _median_per_call(ps, n, 500)
        ref = TabulatedReference.from_function(_reference, (n + 600) * DT, DT)
        ctrl = CompiledJointController(model, NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5), DOBParams(Y=20.0),
                                       ref)
        plant.reset(Q0)
        st = plant.state()
        ctrl.reset(st.t, st.q, st.qd)
        out = np.zeros(6)
        w = np.zeros(6)

        def cl():
            st = plant.state()
            ctrl(st.t, st.q, st.qd, w, out)
            plant.step(out)
        loop = _median_per_call(cl, n, 500)
    finally:
        plant.close()
    return {"plant_step_us": alone, "closed_loop_step_us": loop, "ratio": loop / alone}


def bench_adapter(name: str, n: int, rounds: int = 5) -> dict:
    """Raw engine step, adapter step + state read and closed loop, in µs (medians), and their ratios."""
    from core.model import RobotModel
    from core.params import DOBParams, NFTSMCParams
    from core.position.fast import CompiledJointController, TabulatedReference

    plant = backends.make(name, dt=DT)
    try:
        model = RobotModel()
        tau = model.gravity(Q0)
        per = max(1, n // rounds)
        ref = TabulatedReference.from_function(_reference, (rounds * (per + 300) + 600) * DT, DT)
        ctrl = CompiledJointController(model, NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5), DOBParams(Y=20.0),
                                       ref)
        out = np.zeros(plant.dof)
        w = np.zeros(6)

        def raw():
            plant.raw_step(tau)

        def adapter():
            plant.step(tau)
            plant.state()

        def loop():
            st = plant.state()
            ctrl(st.t, st.q, st.qd, w, out)
            plant.step(out)

        acc: dict = {"raw": [], "adapter": [], "loop": []}
        for _ in range(rounds):  # interleaved, each from the same start, so load drifts hit all three
            for key, fn in (("raw", raw), ("adapter", adapter), ("loop", loop)):
                plant.reset(Q0)
                if key == "loop":
                    st = plant.state()
                    ctrl.reset(st.t, st.q, st.qd)
                acc[key].append(_median_per_call(fn, per, 300))
        r = {k: float(np.median(v)) for k, v in acc.items()}
    finally:
        plant.close()
    return {"raw_us": r["raw"], "adapter_us": r["adapter"], "loop_us": r["loop"],
            "adapter_vs_raw": r["adapter"] / r["raw"], "loop_vs_raw": r["loop"] / r["raw"], "n": per * rounds}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m backends.bench")
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--backend", action="append", help="backend name (repeatable; default: all installed)")
    ap.add_argument("--n", type=int, default=5000, help="calls per per-call median")
    ap.add_argument("--T", type=float, default=2.0, help="simulated seconds of the shorter logged-loop run")
    ap.add_argument("--repeat", type=int, default=3, help="logged-loop runs (median)")
    ap.add_argument("--free-space", action="store_true", help="also the free-space plant/controller ratio")
    ap.add_argument("--adapter-only", action="store_true",
                    help="only the adapter-cost table (raw engine step, adapter, closed loop)")
    args = ap.parse_args(argv)
    names = args.backend or backends.available()
    for nm in names:
        backends.spec(nm)  # UnknownBackend with a hint
    res: dict = {"targets": TARGETS, "hybrid": {}, "note": "medians on a shared, loaded machine unless stated"}
    res["adapter"] = {}
    print("adapter cost (free motion), us/step: raw engine step, Plant.step + state(), closed loop (DOB-NFTSMC)")
    print(f"{'backend':10s} {'raw':>8s} {'adapter':>8s} {'loop':>8s} {'adapter/raw':>12s} {'loop/raw':>9s}"
          f"  targets <= {TARGETS['adapter_vs_raw']:g} and <= {TARGETS['loop_vs_raw']:g}")
    for nm in names:
        r = bench_adapter(nm, args.n)
        res["adapter"][nm] = r
        ok = ["ok" if r[k] <= TARGETS[k] else "MISSED" for k in ("adapter_vs_raw", "loop_vs_raw")]
        print(f"{nm:10s} {r['raw_us']:8.2f} {r['adapter_us']:8.2f} {r['loop_us']:8.2f} "
              f"{r['adapter_vs_raw']:8.2f} {ok[0]:>3s} {r['loop_vs_raw']:5.2f} {ok[1]:>3s}")
    if not args.adapter_only:
        print("logged hybrid loop (grinding, AVIC + DOB-NFTSMC, analytic contact, F/T sensor, logging), us/step")
        print(f"{'backend':10s} {'engine':>8s} {'plant':>8s} {'ctrl':>8s} {'loop':>8s} {'overhead':>9s}"
              f" {'setup ms':>9s}  target overhead <= {TARGETS['overhead_us']:g}"
              f" (moonshot {TARGETS['overhead_moonshot_us']:g})")
        for nm in names:
            r = bench_hybrid(nm, args.n, args.T, args.repeat)
            res["hybrid"][nm] = r
            ok = "ok" if r["overhead_us"] <= TARGETS["overhead_us"] else "MISSED"
            print(f"{nm:10s} {r['engine_us']:8.2f} {r['plant_us']:8.2f} {r['controller_us']:8.2f} {r['loop_us']:8.2f} "
                  f"{r['overhead_us']:9.2f} {r['setup_ms']:9.1f}  {ok}")
        f1 = bench_force1d()
        res["force1d"] = f1
        print(f"1-DOF Fig. 10 loop (run_force_1d, AVIC, 0.2 ms): {f1['step_us']:.2f} us/step  "
              f"target <= {TARGETS['force1d_us']:g}  {'ok' if f1['step_us'] <= TARGETS['force1d_us'] else 'MISSED'}")
    if args.free_space:
        res["free_space"] = {}
        print(f"free space: {'backend':10s} {'plant us':>9s} {'loop us':>9s} {'ratio':>6s}  target <= 2")
        for nm in names:
            r = bench_free_space(nm, args.n)
            res["free_space"][nm] = r
            print(f"            {nm:10s} {r['plant_step_us']:9.2f} {r['closed_loop_step_us']:9.2f} {r['ratio']:6.2f}")
    if args.json:
        write_json(args.json, res)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
