"""``python -m backends.accuracy --out DIR [--backend NAME ...] [--dt-ms 0.1,0.2,0.5,1,2] [--T 0.5]``.

A speed-accuracy study of every installed plant and engine profile, in the style of
Erez, Tassa & Todorov (ICRA 2015) and SimBenchmark.  Each engine and profile runs at
each timestep, and the error is measured against the reference plant (Pinocchio ABA)
at a fine step ``--fine-ms`` (default 0.05 ms):

Profiles are those of docs/BACKENDS.md; ``normalised+implicitfast`` and ``normalised+RK4`` are MuJoCo's
other integrators (``integrator=``) on the normalised model.

* ``free``: a passive swing under gravity from ``Q0`` (zero torque, no friction).
  The error is the max |q - q_fine| over the samples every 2 ms.  ``energy_drift``
  is max |E(t) - E(0)| / max KE(t), with E = KE + PE of the shared Pinocchio model
  (the motion is conservative; the largest kinetic energy is the energy scale).
* ``press``: the tool starts 2 mm above a horizontal plane (k_e = 3500 N/m,
  b_e = 20 N s/m) and is driven by a 20 N Cartesian force with Cartesian damping
  and gravity compensation.  The error is the max |f_n - f_n,fine| of the contact
  force over the samples every 2 ms.  ``penetration_max`` is the deepest penetration
  (m).  The normalised profile uses analytic contact; native and defaults use the
  engine's own contact.

``wall_us_per_sim_s`` is the wall time of the ``plant.step`` calls alone per simulated
second.  Machine load makes it noisy, so compare it within one run.  The results go
to ``DIR/accuracy.csv`` and ``DIR/accuracy.png``: error against dt and error against
wall time, for both cases.  A diverging run is a row with ``status = diverged``.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

import backends
from backends.base import Contact, PlantDivergence
from core.errors import InvalidParameter
from core.png import save_png

Q0 = np.array([0.0, -1.2, 1.4, -1.8, -1.5708, 0.0])
SAMPLE = 2e-3  # s: every dt of the study divides it
K_E, B_E, F_PRESS, GAP = 3500.0, 20.0, 20.0, 2e-3


def profiles(engine: str) -> tuple:
    """The study's rows of ``engine``, from its registration (``backends.register(profiles=, integrators=)``):
    normalised, "normalised+INTEGRATOR" for the engine's other integrators, then its other profiles."""
    s = backends.spec(engine)
    return ("normalised",) + tuple(f"normalised+{i}" for i in s.integrators) + tuple(
        p for p in s.profiles if p != "normalised")


def _options(engine: str, label: str) -> dict:
    prof, _, integ = label.partition("+")
    kw = {"profile": prof} if engine != "reference" else {}
    if integ:
        kw["integrator"] = integ
    return kw
COLUMNS = ["engine", "profile", "case", "dt", "status", "error", "error_unit", "wall_us_per_sim_s",
           "energy_drift", "penetration_max"]


def _plane(model):
    from core.force.contact import Plane

    p = model.fk(Q0)[0]
    return Plane(p + np.array([0.0, 0.0, -GAP]), np.array([0.0, 0.0, -1.0]))


def run_case(engine: str, profile: str, case: str, dt: float, T: float, substeps: int = 1) -> dict:
    """One run; returns the sampled signal (q rows or contact force), energies and wall time."""
    kw = _options(engine, profile)
    if substeps > 1:
        kw["substeps"] = substeps
    contact = None
    if case == "press":
        from core.model import RobotModel

        contact = Contact(_plane(RobotModel()), k_e=K_E, b_e=B_E, mode="analytic")
    plant = backends.make(engine, dt=dt, contact=contact, **kw)
    model = plant.model
    every = int(round(SAMPLE / dt))
    n = int(round(T / dt))
    down = np.array([0.0, 0.0, -1.0])
    sig, energy, kin, pen = [], [], [], 0.0
    wall = 0
    status = "ok"
    tau = np.zeros(plant.dof)
    try:
        plant.reset(Q0)
        for k in range(1, n + 1):
            st = plant.state()
            if case == "press":
                J = model.jacobian(st.q)[:3]
                tau = model.gravity(st.q) + J.T @ (F_PRESS * down - 300.0 * (J @ st.qd)) - st.qd
            a = time.perf_counter_ns()
            plant.step(tau)
            wall += time.perf_counter_ns() - a
            if k % every == 0:
                st = plant.state()
                if case == "free":
                    sig.append(st.q.copy())
                    kin.append(model.kinetic_energy(st.q, st.qd))
                    energy.append(kin[-1] + model.potential_energy(st.q))
                else:
                    sig.append(float(plant.contact_force_true() @ down))
                    pen = max(pen, float(contact.surface.signed_distance(model.fk(st.q)[0])))
    except PlantDivergence:
        status = "diverged"
    finally:
        e0 = model.kinetic_energy(Q0, np.zeros(plant.dof)) + model.potential_energy(Q0)
        plant.close()
    return {"signal": np.array(sig), "energy": np.array(energy), "ke_max": max(kin, default=0.0), "e0": e0,
            "penetration": pen,
            "wall_us_per_sim_s": wall / 1e3 / T, "status": status}


def study(engines, dts, T: float, fine: float) -> list[dict]:
    rows = []
    ref = {c: run_case("reference", "normalised", c, fine, T, substeps=1) for c in ("free", "press")}
    for eng in engines:
        for prof in profiles(eng):
            for case in ("free", "press"):
                run_case(eng, prof, case, dts[0], min(T, 0.05))  # warm-up (compiled kernels, caches): not timed
                for dt in dts:
                    r = run_case(eng, prof, case, dt, T)
                    row = {"engine": eng, "profile": prof, "case": case, "dt": dt, "status": r["status"],
                           "wall_us_per_sim_s": r["wall_us_per_sim_s"], "energy_drift": np.nan,
                           "penetration_max": np.nan, "error": np.nan}
                    m = len(r["signal"])
                    if r["status"] == "ok" and m == len(ref[case]["signal"]):
                        d = np.abs(r["signal"] - ref[case]["signal"][:m])
                        row["error"] = float(np.max(d))
                    if case == "free":
                        row["error_unit"] = "rad"
                        if r["status"] == "ok":
                            drift = float(np.max(np.abs(r["energy"] - r["e0"])))
                            row["energy_drift"] = drift / max(r["ke_max"], 1e-12)
                    else:
                        row["error_unit"] = "N"
                        row["penetration_max"] = r["penetration"]
                    rows.append(row)
                    print(f"{eng:9s} {prof:10s} {case:5s} dt={dt * 1e3:5.2f} ms  {row['status']:8s} "
                          f"error={row['error']:.3g} {row['error_unit']}  wall={row['wall_us_per_sim_s']:.0f} us/s",
                          flush=True)
    return rows


_COLOR = {"reference": "k", "mujoco": "C0", "pybullet": "C1", "dart": "C2"}
_MARK = {"normalised": "o", "native": "s", "defaults": "^", "normalised+implicitfast": "v", "normalised+RK4": "D"}
_LS = {"normalised": "-", "native": "--", "defaults": ":", "normalised+implicitfast": "-.", "normalised+RK4": "-"}


def write(rows: list[dict], out: str) -> tuple[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    df = pd.DataFrame(rows, columns=COLUMNS)
    csv = os.path.join(out, "accuracy.csv")
    from core._io import write_with  # the one atomic writer: --out may be a published results folder

    write_with(csv, lambda tmp: df.to_csv(tmp, index=False))
    fig, axes = plt.subplots(2, 2, figsize=(13, 8), constrained_layout=True)
    for i, case in enumerate(("free", "press")):
        sub = df[(df.case == case) & (df.status == "ok")]
        unit = "rad" if case == "free" else "N"
        for (eng, prof), g in sub.groupby(["engine", "profile"], sort=True):
            g = g.sort_values("dt")
            lab = f"{eng} / {prof}"
            st = dict(color=_COLOR.get(eng, "0.5"), marker=_MARK.get(prof, "x"), ls=_LS.get(prof, "-"), ms=4, lw=1)
            axes[i, 0].loglog(g.dt * 1e3, g.error.clip(lower=1e-16), label=lab, **st)
            axes[i, 1].loglog(g.wall_us_per_sim_s / 1e6, g.error.clip(lower=1e-16), label=lab, **st)
        axes[i, 0].set(xlabel="timestep (ms)", ylabel=f"max error vs fine reference ({unit})",
                       title=f"{case}: error vs timestep")
        axes[i, 1].set(xlabel="wall time per simulated second (s)", ylabel=f"max error ({unit})",
                       title=f"{case}: error vs wall time")
    axes[0, 1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False,
                      title="colour: engine; marker, line: profile", title_fontsize=7)
    png = os.path.join(out, "accuracy.png")
    save_png(fig, png, dpi=120)
    plt.close(fig)
    return csv, png


def report_section(csv_path) -> str:
    """A REPORT.md section from ``accuracy.csv``: per engine, profile and case, the error at each dt,
    the observed order (least-squares slope of log error on log dt) and the wall time at 1 ms."""
    import pandas as pd

    df = pd.read_csv(csv_path)
    dts = sorted(df.dt.unique())
    L = ["## Speed-accuracy study (`python -m backends.accuracy --out results`)", "",
         "Error against the reference plant at a fine step, per engine and profile (docs/BACKENDS.md defines every "
         "metric); [accuracy.png](accuracy.png) plots error against dt and against wall time per simulated second. "
         "Wall times "
         "are from a shared, loaded machine: compare them within one run. The fine reference is itself semi-implicit "
         "Euler, so its own error (about the 0.1 ms row) is the floor: MuJoCo's RK4 reaches it at every dt.", "",
         "| engine | profile | case | " + " | ".join(f"dt={d * 1e3:g} ms" for d in dts)
         + " | order | wall s per sim s (largest dt) | drift / penetration |", "|" + "---|" * (len(dts) + 6)]
    for (eng, prof, case), g in df.groupby(["engine", "profile", "case"], sort=False):
        g = g.set_index("dt")
        ok = g[(g.status == "ok") & (g.error > 0)]
        order = ""
        if len(ok) >= 2:
            order = f"{np.polyfit(np.log(ok.index.to_numpy()), np.log(ok.error.to_numpy()), 1)[0]:.2f}"
        cells = [(f"{g.error[d]:.2g}" if g.status[d] == "ok" else g.status[d]) if d in g.index else "" for d in dts]
        extra = g.energy_drift if case == "free" else g.penetration_max
        L.append(f"| {eng} | {prof} | {case} | " + " | ".join(cells) + f" | {order} | "
                 f"{g.wall_us_per_sim_s[dts[-1]] / 1e6:.3g} | {np.nanmax(extra.to_numpy()):.2g} |"
                 if dts[-1] in g.index else "")
    return "\n".join(L) + "\n"


def _floats(text: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise InvalidParameter("--dt-ms", text, "comma-separated numbers of milliseconds") from None
    if not vals or any(not (0.0 < v <= 10.0) for v in vals):
        raise InvalidParameter("--dt-ms", text, "values in (0, 10] ms")
    bad = [v for v in vals if abs(SAMPLE / (v * 1e-3) - round(SAMPLE / (v * 1e-3))) > 1e-9]
    if bad:
        raise InvalidParameter("--dt-ms", bad, f"timesteps that divide the {SAMPLE * 1e3:g} ms sampling interval")
    return vals


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m backends.accuracy", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="output directory (created; not results/)")
    ap.add_argument("--backend", action="append", help="backend name (repeatable; default: all installed)")
    ap.add_argument("--dt-ms", default="0.1,0.2,0.5,1,2", help="timesteps in ms (comma-separated)")
    ap.add_argument("--fine-ms", type=float, default=0.05, help="timestep of the reference run (ms)")
    ap.add_argument("--T", type=float, default=0.5, help="simulated time per run (s)")
    args = ap.parse_args(argv)
    try:
        dts = [v * 1e-3 for v in _floats(args.dt_ms)]
        (fine,) = [v * 1e-3 for v in _floats(str(args.fine_ms))]
        if fine >= min(dts):  # the reference must be finer than every step it checks
            raise InvalidParameter("--fine-ms", args.fine_ms,
                                   f"a step below the smallest --dt-ms ({min(dts) * 1e3:g} ms)")
        if not (SAMPLE <= args.T <= 10.0):
            raise InvalidParameter("--T", args.T, f"{SAMPLE} <= T <= 10 s")
        names = args.backend or backends.available()
        for nm in names:
            backends.spec(nm)
            if nm not in backends.available():
                raise InvalidParameter("--backend", nm, f"an installed backend {backends.available()}")
        out = os.path.abspath(args.out)
        if os.path.exists(out) and not os.path.isdir(out):
            raise InvalidParameter("--out", args.out, "a directory (an existing file is refused)")
        try:
            os.makedirs(out, exist_ok=True)
        except OSError as exc:  # e.g. FILE/sub: a file among the parents
            raise InvalidParameter("--out", args.out, "a folder that can be created",
                                   exc.strerror or str(exc)) from None
        if not os.access(out, os.W_OK):
            raise InvalidParameter("--out", args.out, "a writable directory")
    except (InvalidParameter, backends.UnknownBackend) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    rows = study(names, dts, args.T, fine)
    csv, png = write(rows, out)
    print(f"wrote {csv} and {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
