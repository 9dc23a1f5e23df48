"""``python -m backends.bench [--json FILE] [--backend NAME ...] [--n N] [--repeat R] [--free-space]``.

Per installed backend, in ONE run, microseconds per step (medians; the machine's
load is not controlled, so read the numbers as indicative):

The logged hybrid loop exactly as README.md's "Using the pieces" example builds it
(:func:`readme_setup`: spoke task, hybrid AVIC + DOB-NFTSMC, analytic contact, F/T sensor
with noise, quantisation and a one-cycle delay, a wrench disturbance, ``run_closed_loop``):

* ``engine``: the raw engine step, ``_engine_step`` + ``_engine_q_qd`` of the
  adapter (no contact, sensor, friction or checks);
* ``plant``: ``Plant.step`` with contact and sensor (the engine included);
* ``controller``: the hybrid controller's step alone (``ctrl(t, q, qd, w, out)``);
* ``loop``: ``run_closed_loop`` as the example calls it (the whole run is one compiled call,
  ``core.compiled_loop``, the engine through one callback per step): the slope of its CPU
  time (``time.process_time``: other processes on a shared machine do not count) between
  runs of ``--T`` and ``2 --T`` seconds (median of ``--repeat`` pairs), so the per-run set-up
  (reset, DataFrame) is left out (``setup_ms``); ``loop_wall_us`` is the same slope in wall time;
* ``per-step``: the same with ``compiled=False`` (the per-step loop: controller, signals and
  ``Plant.step`` called from Python each step, the compiled loop's twin);
* ``1st run``: the example as a user times it: ONE 10 s ``run_closed_loop`` call, wall time,
  the first of this backend in the process (engine first-touch; for the first backend also
  the numba kernels' load from the on-disk cache, or their compilation). This is why timing
  the example gave 2.3-3.0 where the slope gave 1.3-1.8 (issue 25): one-off first-call costs
  spread over the run, and wall time on a loaded machine, not a per-step cost;
* ``overhead`` = loop - engine - controller and ``ratio`` = loop / (engine + controller)
  (targets <= 1.2, <= 1.1 for the reference plant).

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
TARGETS = {"ratio": 1.2, "ratio_reference": 1.1, "overhead_us": 5.0, "overhead_moonshot_us": 3.0, "force1d_us": 2.0,
           "free_space_ratio": 2.0,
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


def readme_setup(name: str):
    """(plant, controller, q0, disturbances, T) built exactly as README.md's "Using the pieces" example."""
    from core.force.controllers import make_force_controller
    from core.hybrid import GrindingTask, HybridController
    from core.model import RobotModel
    from core.params import DOBParams, NFTSMCParams
    from core.plant_models import SensorParams
    from core.runner import Disturbance

    model = RobotModel()
    task = GrindingTask.spoke(f_d=25.0)
    ctrl = HybridController(model, task, make_force_controller("avic", 1e-3),
                            NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5), DOBParams(Y=20.0))
    plant = backends.make(name, dt=1e-3, contact=backends.Contact(task.surface, k_e=3500.0),
                          sensor=SensorParams(noise_std=0.02, resolution=0.05, delay_steps=1))
    return plant, ctrl, task.initial_configuration(model), [Disturbance(7.0, 2.0, wrench=[0, 0, 10.0, 0, 0, 0])], 10.0


def _slope(run, T: float, repeat: int) -> tuple[list, list, list]:
    """Per-step CPU and wall µs of ``run(T)`` as the slope between runs of T and 2T (set-up cancels)."""
    s1, s2 = int(round(T / DT)), int(round(2 * T / DT))
    cpu, wall, fixed = [], [], []
    for _ in range(repeat):
        c, w = [], []
        for TT in (T, 2 * T):
            a, b = time.process_time(), time.perf_counter()
            run(TT)
            c.append(time.process_time() - a)
            w.append(time.perf_counter() - b)
        sc, sw = (c[1] - c[0]) / (s2 - s1), (w[1] - w[0]) / (s2 - s1)
        cpu.append(sc * 1e6)
        wall.append(sw * 1e6)
        fixed.append((c[0] - sc * s1) * 1e3)
    return cpu, wall, fixed


def bench_hybrid(name: str, n: int, T: float, repeat: int) -> dict:
    """The README example's loop: first run as a user times it, then per-step figures (see the module doc)."""
    from core.runner import run_closed_loop

    plant, ctrl, q0, dist, T_readme = readme_setup(name)
    try:
        a = time.perf_counter()  # the example as written: one run_closed_loop call of 10 s, wall time
        run_closed_loop(plant, ctrl, T_readme, q0, disturbances=dist)
        first = (time.perf_counter() - a) / (T_readme / DT) * 1e6
        whole = _slope(lambda TT: run_closed_loop(plant, ctrl, TT, q0, disturbances=dist), T, repeat)
        steps = _slope(lambda TT: run_closed_loop(plant, ctrl, TT, q0, disturbances=dist, compiled=False), T,
                       repeat)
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
    loop, loop_steps = float(np.median(whole[0])), float(np.median(steps[0]))
    base = engine + controller
    return {"engine_us": engine, "plant_us": plant_us, "controller_us": controller, "loop_us": loop,
            "loop_wall_us": float(np.median(whole[1])), "loop_runs_us": whole[0],
            "setup_ms": float(np.median(whole[2])),
            "overhead_us": loop - base, "ratio": loop / base,
            "loop_steps_us": loop_steps, "loop_steps_wall_us": float(np.median(steps[1])),
            "ratio_steps": loop_steps / base, "first_run_us": first, "ratio_first": first / base, "T": T, "n": n}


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
        print("README 'Using the pieces' loop (AVIC + DOB-NFTSMC, analytic contact, F/T sensor, logging), us/step;"
              " ratio = loop / (engine + controller)")
        print(f"{'backend':10s} {'engine':>7s} {'plant':>7s} {'ctrl':>7s} {'loop':>7s} {'overhd':>7s} {'ratio':>6s}"
              f" {'per-step':>9s} {'ratio':>6s} {'1st run':>8s} {'ratio':>6s}  target ratio <= {TARGETS['ratio']:g}"
              f" (reference {TARGETS['ratio_reference']:g})")
        for nm in names:
            r = bench_hybrid(nm, args.n, args.T, args.repeat)
            res["hybrid"][nm] = r
            tgt = TARGETS["ratio_reference" if nm == "reference" else "ratio"]
            ok = "ok" if r["ratio"] <= tgt else "MISSED"
            print(f"{nm:10s} {r['engine_us']:7.2f} {r['plant_us']:7.2f} {r['controller_us']:7.2f} {r['loop_us']:7.2f} "
                  f"{r['overhead_us']:7.2f} {r['ratio']:6.2f} {r['loop_steps_us']:9.2f} {r['ratio_steps']:6.2f} "
                  f"{r['first_run_us']:8.2f} {r['ratio_first']:6.2f}  {ok}")
        print("loop: run_closed_loop as the example calls it (one compiled call for the whole run), CPU time, "
              "T/2T slope; per-step: the same with compiled=False; 1st run: the example's single 10 s run, wall time, "
              "first in this process for the backend")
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
