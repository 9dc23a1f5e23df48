"""``python -m backends.bench [--json FILE] [--backend NAME ...] [--n N]``.

Per installed backend, microseconds per step (median and 90th percentile of
``N`` steps after a warm-up, ``time.perf_counter_ns`` around each step):

* ``plant_step``: set torque + step + read state through the adapter
  (gravity-compensating torque, no contact);
* ``closed_loop_step``: the same plus the DOB-NFTSMC joint controller
  (``core.position.fast.CompiledJointController``: model terms, DOB and law in
  one compiled call) tracking a tabulated smooth reference at 1 kHz;
* ``ratio``: closed_loop_step / plant_step (target: <= 2).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np

import backends

Q0 = np.array([0.0, -1.2, 1.4, -1.8, -1.5708, 0.0])


def _reference(t: float):
    w = 2 * np.pi * 0.5
    a = np.array([0.2, 0.15, 0.15, 0.2, 0.2, 0.3])
    return Q0 + a * np.sin(w * t), a * w * np.cos(w * t), -a * w * w * np.sin(w * t)


def bench_backend(name: str, n: int) -> dict:
    from core.model import RobotModel
    from core.params import DOBParams, NFTSMCParams
    from core.position.fast import CompiledJointController, TabulatedReference

    plant = backends.make(name, dt=1e-3)
    try:
        model = RobotModel()
        plant.reset(Q0)
        tau = model.gravity(Q0)
        pc = time.perf_counter_ns
        ts = np.empty(n)
        for _ in range(500):
            plant.step(tau)
            plant.state()
        for i in range(n):
            a = pc()
            plant.step(tau)
            plant.state()
            ts[i] = pc() - a
        alone = ts / 1e3
        ref = TabulatedReference.from_function(_reference, (n + 600) * 1e-3, 1e-3)
        ctrl = CompiledJointController(model, NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5), DOBParams(Y=20.0),
                                       ref)
        plant.reset(Q0)
        st = plant.state()
        ctrl.reset(st.t, st.q, st.qd)
        out = np.zeros(6)
        w = np.zeros(6)
        ts = np.empty(n)
        for i in range(n + 500):
            a = pc()
            st = plant.state()
            ctrl(st.t, st.q, st.qd, w, out)
            plant.step(out)
            if i >= 500:
                ts[i - 500] = pc() - a
        loop = ts / 1e3
    finally:
        plant.close()
    res = {"plant_step": {"median_us": float(np.median(alone)), "p90_us": float(np.percentile(alone, 90))},
           "closed_loop_step": {"median_us": float(np.median(loop)), "p90_us": float(np.percentile(loop, 90))},
           "versions": backends.versions(name), "n": n}
    res["ratio"] = res["closed_loop_step"]["median_us"] / res["plant_step"]["median_us"]
    res["meets_target"] = bool(res["ratio"] <= 2.0)
    return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m backends.bench")
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--backend", action="append", help="backend name (repeatable; default: all installed)")
    ap.add_argument("--n", type=int, default=20000)
    args = ap.parse_args(argv)
    names = args.backend or backends.available()
    for nm in names:
        backends.spec(nm)  # UnknownBackend with a hint
    res = {}
    print(f"{'backend':10s} {'plant us':>9s} {'loop us':>9s} {'ratio':>6s}  target <= 2")
    for nm in names:
        r = bench_backend(nm, args.n)
        res[nm] = r
        print(f"{nm:10s} {r['plant_step']['median_us']:9.2f} {r['closed_loop_step']['median_us']:9.2f} "
              f"{r['ratio']:6.2f}  {'ok' if r['meets_target'] else 'MISSED'}")
    if args.json:
        d = os.path.dirname(os.path.abspath(args.json))
        os.makedirs(d, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=d, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            json.dump(res, f, indent=2, sort_keys=True)
        os.replace(tmp, args.json)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
