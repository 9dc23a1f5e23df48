"""``python -m paper_repro.removal [--fluctuation]``: the removal outputs' overhead against the 30 s AVIC
grinding run, and the fluctuation metric under spindle vibration levels (both run the grinding scenario)."""
from __future__ import annotations

import sys
import time

import numpy as np

from core.model import RobotModel
from core.process import Spindle
from paper_repro.measure import METRICS
from paper_repro.removal import compute, profile_trace
from paper_repro.scenarios import grinding
from paper_repro.scenarios.context import RunContext
from paper_repro.scenarios.grinding_setup import GrindingReading

__all__ = ["main"]


def _bench() -> int:
    """Overhead of the removal outputs against the 30 s AVIC grinding run they come from (reference plant)."""
    t0 = time.perf_counter()
    df, _ = grinding._run("reference", "avic", grinding.T_LONG, RunContext())
    t_run = time.perf_counter() - t0
    task, model = grinding._task(), RobotModel()
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        profile_trace(compute(df, task, model))
        times.append(time.perf_counter() - t0)
    t_rm = float(np.median(times))
    print(f"30 s AVIC grinding run (reference plant, {len(df)} control steps): {t_run:.2f} s")
    print(f"removal outputs (FK of every step + depth map + nominal map + profile): {t_rm * 1e3:.0f} ms")
    print(f"overhead: {100 * t_rm / t_run:.1f} % of the run (target < 10 %)")
    return 0


def _fluctuation(levels=(0.0, 0.1, 0.16, 0.2, 0.36, 0.4, 0.7, 0.8), rpm: float = 10_000.0) -> int:
    """Half peak-to-peak of the measured f_n over the quiet window (the fluctuation claims' recipe) with the
    spindle vibration of ``core.process.Spindle`` (rpm, first harmonic, amplitude F_v), basic and AVIC, 4 s runs of
    the primary (straight) path, reference plant."""
    q0, q1 = grinding.QUIET
    f_v = Spindle(rpm=rpm).frequency
    print(f"spindle vibration at {rpm:g} rpm = {f_v:.1f} Hz; half peak-to-peak of measured f_n over [{q0}, {q1}] s "
          "(reference plant)")
    for kind in ("basic", "avic"):
        for fv in levels:
            dist = Spindle(rpm=rpm, force=fv).disturbance()
            ctx = RunContext(reading=GrindingReading(process=dist))
            df = grinding._run("reference", kind, grinding.T_SHORT, ctx)[0]
            v = METRICS["half_p2p"](df["t"].to_numpy(), df["f_n"].to_numpy(), q0, q1)
            print(f"  {kind:5s} F_v = {fv:4.2f} N: {v:.4f} N")
    return 0


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    return _fluctuation() if "--fluctuation" in argv else _bench()


if __name__ == "__main__":
    raise SystemExit(main())
