"""``python -m core.bench [--json FILE] [--n N]``: per-step cost of the controller core.

Prints and (with ``--json``) writes the figures below, in microseconds per call
(median and 90th percentile over ``N`` timed calls after a warm-up, measured with
``time.perf_counter_ns`` around each call, Python dispatch included):

=========================  ==============================================================  ======
key                        what is timed                                                   target
=========================  ==============================================================  ======
``hybrid_avic_step``       one full hybrid AVIC + DOB-NFTSMC step, 6-DOF, model terms in   11
``force1d_avic_step``      one 1-DOF AVIC force-loop step with the online network          3
``hybrid_avic_staged``     the same step through the staged composition (any-law path)     -
``position_law_step``      DOB update + NFTSMC law (kernel), M and nle given               -
``model_terms_compiled``   M, nle, tool pose and Jacobian, packed kernel (5 arguments)     -
``model_terms_20_arrays``  the same kernel called with its 20 separate arrays               -
``model_terms_pinocchio``  ``pin.crba`` + ``pin.nonLinearEffects`` from Python (reference)  -
``numba_call_5_arrays``    an empty numba function of 5 array arguments (dispatch only)    -
``numba_call_20_arrays``   an empty numba function of 20 array arguments (dispatch only)   -
``torch_rnn_step``         the torch definition of the network: forward + backward + update -
=========================  ==============================================================  ======

Why the compiled model terms do not beat Pinocchio *in isolation*: a call from
Python into numba costs a fixed dispatch per argument (type-checking and
unboxing each array), which is what ``numba_call_*`` measures; the kernel's
arithmetic is a small part of ``model_terms_*``.  Pinocchio computes M and nle
(not the pose and Jacobian) through one C++ call on preallocated data.  The
compiled terms pay off *fused*: inside ``hybrid_avic_step`` they are a plain
function call with no dispatch, next to the force and joint laws.

The paper reports 2.8 ms per 1 kHz cycle on the authors' hardware; the
``paper_ratio`` entry gives 2800 / hybrid_avic_step.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time

import numpy as np
from numba import njit

from core._io import write_json

TARGETS = {"hybrid_avic_step": 11.0, "force1d_avic_step": 3.0}


def _time(fn, n: int, warm: int = 2000) -> dict:
    for _ in range(warm):
        fn()
    ts = np.empty(n)
    pc = time.perf_counter_ns
    for i in range(n):
        a = pc()
        fn()
        ts[i] = pc() - a
    ts /= 1e3
    return {"median_us": float(np.median(ts)), "p90_us": float(np.percentile(ts, 90)), "n": n}


@njit(cache=True)
def _empty5(a, b, c, d, e):
    return None


@njit(cache=True)
def _empty20(a, b, c, d, e, f, g, h, i, j, k, l, m, n, o, p, q, r, s, t):  # noqa: E741
    return None


def run(n: int = 20000) -> dict:
    import pinocchio as pin
    import torch

    from core._rbd import SerialChainKernel
    from core.force.controllers import make_force_controller
    from core.force.params import RNNParams
    from core.force.rnn_net import ImpedanceRNN, rnn_twin_step
    from core.hybrid import GrindingTask, HybridController
    from core.model import RobotModel
    from core.params import DOBParams, NFTSMCParams
    from core.position._kernels import controller_step, make_const, make_work

    out: dict = {}
    model = RobotModel()
    task = GrindingTask.spoke()
    q = task.initial_configuration(model)
    qd = np.full(6, 0.05)
    wrench = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    tau = np.zeros(6)
    nft = NFTSMCParams(gamma1=6, gamma2=1.3, K1=5, K2=5)
    dob = DOBParams(Y=20.0)
    ctrl = HybridController(model, task, make_force_controller("avic", 1e-3), nft, dob, dt=1e-3)
    ctrl.reset(0.0, q, qd)
    clock = [0.0]

    def hybrid():
        clock[0] += 1e-3
        ctrl(clock[0], q, qd, wrench, tau)

    out["hybrid_avic_step"] = _time(hybrid, n)
    ctrl2 = HybridController(model, task, make_force_controller("avic", 1e-3), nft, dob, dt=1e-3)
    ctrl2.fused = False
    ctrl2.reset(0.0, q, qd)
    clock2 = [0.0]

    def staged():
        clock2[0] += 1e-3
        ctrl2(clock2[0], q, qd, wrench, tau)

    out["hybrid_avic_staged"] = _time(staged, n)

    fc = make_force_controller("avic", 2e-4)
    fc.reset(0.055, 0.0)

    def force1d():
        fc.step(14.9, 0.0593, 0.0, 15.0)

    out["force1d_avic_step"] = _time(force1d, n)

    kern = SerialChainKernel(model.model, model.tool_id)
    out["model_terms_compiled"] = _time(lambda: kern.terms(q, qd), n)
    out["model_terms_20_arrays"] = _time(lambda: kern.terms_unpacked(q, qd), n)
    a5 = [np.zeros(3) for _ in range(5)]
    a20 = [np.zeros(3) for _ in range(20)]
    _empty5(*a5)
    _empty20(*a20)
    out["numba_call_5_arrays"] = _time(lambda: _empty5(*a5), n)
    out["numba_call_20_arrays"] = _time(lambda: _empty20(*a20), n)
    pm, pdata = model.model, model.model.createData()

    def pin_terms():
        pin.crba(pm, pdata, q)
        pin.nonLinearEffects(pm, pdata, q, qd)

    out["model_terms_pinocchio"] = _time(pin_terms, n)
    kern.terms(q, qd)
    W = make_work(6)
    C = make_const(np.ascontiguousarray(dob.Y), nft.packed())
    q_d = q + 0.01
    zero = np.zeros(6)
    M, nle = kern.M, kern.nle
    mode = nft.switching_code
    out["position_law_step"] = _time(lambda: controller_step(W, C, q, qd, q_d, zero, zero, M, nle, 1e-3, mode), n)

    rp = RNNParams()
    net = ImpedanceRNN(rp)
    vel = np.zeros(rp.n_theta)
    z = np.zeros(rp.n2)
    torch.set_num_threads(1)
    out["torch_rnn_step"] = _time(lambda: rnn_twin_step(net, vel, z, -0.1, -0.2, 1e-3, 0.0, 3500.0,
                                                                       dt=1e-3),
                                  max(n // 20, 500), warm=200)
    for k, tgt in TARGETS.items():
        out[k]["target_us"] = tgt
        out[k]["meets_target"] = bool(out[k]["median_us"] <= tgt)
    out["paper_ratio"] = 2800.0 / out["hybrid_avic_step"]["median_us"]
    out["machine"] = {"python": sys.version.split()[0], "platform": platform.platform(),
                      "cpu_count": os.cpu_count(), "numpy": np.__version__, "pinocchio": pin.__version__,
                      "torch": torch.__version__}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m core.bench", description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", metavar="FILE", help="write the figures to FILE (atomically)")
    ap.add_argument("--n", type=int, default=20000, help="timed calls per figure (default 20000)")
    args = ap.parse_args(argv)
    if args.n < 100:
        ap.error(f"--n must be >= 100, got {args.n}")
    res = run(args.n)
    print(f"{'figure':24s} {'median us':>10s} {'p90 us':>9s} {'target':>7s}")
    for k, v in res.items():
        if isinstance(v, dict) and "median_us" in v:
            tgt = v.get("target_us")
            flag = "" if tgt is None else (f"{tgt:7.1f} {'ok' if v['meets_target'] else 'MISSED'}")
            print(f"{k:24s} {v['median_us']:10.2f} {v['p90_us']:9.2f} {flag}")
    print(f"paper reports 2800 us per cycle: this is {res['paper_ratio']:.0f}x faster")
    d5, d20 = res["numba_call_5_arrays"]["median_us"], res["numba_call_20_arrays"]["median_us"]
    print(f"model terms: numba dispatch alone costs {d5:.2f} us (5 arrays) / {d20:.2f} us (20 arrays), so the "
          f"packed call ({res['model_terms_compiled']['median_us']:.2f} us) vs Pinocchio "
          f"({res['model_terms_pinocchio']['median_us']:.2f} us, M and nle only) is mostly call overhead; "
          "fused in the hybrid step the terms are a plain call (no dispatch).")
    ratio = res["hybrid_avic_staged"]["median_us"] / res["hybrid_avic_step"]["median_us"]
    print(f"staged (any-law) hybrid / fused: {ratio:.2f}x")
    if args.json:
        write_json(args.json, res)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
