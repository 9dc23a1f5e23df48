"""``python -m paper_repro.robot_table``: which public robots run which scenarios on which plants (docs/ROBOT.md).

Runs the README's command, ``python -m paper_repro run --robot PATH --tool-frame NAME [options]
--figure fig8 fig10 fig15 --backend reference ENGINE --jobs 1 --out OUT/<robot>``, once per entry of
:data:`ROBOTS` (example-robot-data's UR5, UR10, Panda with its fingers locked, Z1 with its gripper locked,
Kinova Gen2), each in a fresh process, and writes the table of what ran (per plant: the jobs of Figs. 8-9,
the Fig. 10 press and grinding with their seconds from ``run.json``, the ``other-robot:`` verdict counts from
``claims.csv``, and the run's wall time) to ``OUT/robot_table.md`` and, with ``--write-docs``, between the
markers of docs/ROBOT.md.  Wall times are this machine's, under whatever load it had: indicative only.

The Z1 and the Kinova take their committed robot profiles (``--robot-profile paper_repro/data/robots/*.toml``,
:mod:`paper_repro.robot_options`): the Z1's locks its gripper and turns its tool frame (z along the tool, rolled
so that the joint-6 range admits every home); the Kinova's places Figs. 8-9 and the press/grinding at their own
task scales (its joint limits admit no one scale for both).  So every robot is one run, one command.

``--only LABEL ...`` runs those entries and keeps the other rows of ``OUT/robot_table.json``.
"""
from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

__all__ = ["ROBOTS", "main", "table"]

BEGIN, END = "<!-- robot-table:begin (python -m paper_repro.robot_table --write-docs) -->", "<!-- robot-table:end -->"
FIGURES = ("fig8", "fig10", "fig15")
#: (label, path inside example-robot-data's robots/, tool frame, extra options, figures)
ROBOTS = (
    ("UR5", "ur_description/urdf/ur5_robot.urdf", "tool0", (), FIGURES),
    ("UR10", "ur_description/urdf/ur10_robot.urdf", "tool0", (), FIGURES),
    ("Panda (fingers locked: the default)", "panda_description/urdf/panda.urdf", "panda_hand_tcp", (), FIGURES),
    ("Z1 (gripper locked)", "z1_description/urdf/z1.urdf", "gripperMover",
     ("--robot-profile", "paper_repro/data/robots/z1.toml"), FIGURES),
    ("Kinova Gen2 j2s6s200", "kinova_description/robots/kinova.urdf", "j2s6s200_end_effector",
     ("--robot-profile", "paper_repro/data/robots/kinova_j2s6s200.toml"), FIGURES),
)
#: the repository root: the runs start there, so a profile path in ROBOTS is the README's
ROOT = Path(__file__).resolve().parents[1]
SCEN = (("fig8_9", "Figs. 8-9"), ("fig10", "press"), ("grinding", "grinding"))


def _robots_dir() -> Path:
    from importlib import metadata

    try:
        d = Path(str(metadata.distribution("example-robot-data").locate_file(
            "cmeel.prefix/share/example-robot-data/robots")))
    except metadata.PackageNotFoundError:
        d = None
    if d is None or not d.is_dir():
        sys.exit("error: example-robot-data is not installed: pip install 'example-robot-data>=4'")
    return d


def _one(label, rel, tool, extra, figs, plants, out: Path) -> dict:
    folder = out / "".join(c if c.isalnum() else "_" for c in label).strip("_").lower()
    cmd = [sys.executable, "-m", "paper_repro", "run", "--robot", str(_robots_dir() / rel), "--tool-frame", tool,
           *extra, "--figure", *figs, "--backend", *plants, "--jobs", "1", "--out", str(folder.resolve()), "--quiet",
           "--force"]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    rec = {"label": label, "rc": r.returncode, "wall_s": wall, "plants": list(plants), "figures": list(figs),
           "command": "python -m paper_repro run --robot .../" + rel + f" --tool-frame {tool} "
                      + " ".join(extra) + f" --figure {' '.join(figs)} --backend {' '.join(plants)}",
           "stderr": r.stderr.strip().splitlines()[-1:] if r.returncode else []}
    if (folder / "run.json").is_file():
        run = json.loads((folder / "run.json").read_text())
        rec["job_seconds"] = run.get("job_seconds", {})
        rec["errors"] = [e if isinstance(e, str) else "/".join(e[0]) for e in run.get("errors", [])]
        rec["dof"] = run.get("robot", {}).get("dof")
        with open(folder / "claims.csv", newline="") as f:
            rec["verdicts"] = Counter(f"{x['backend']}|{x['verdict']}" for x in csv.DictReader(f))
    return rec


def table(records) -> str:
    L = ["| robot | options (`--tool-frame`, ...) | DOF | plant | " + " | ".join(s for _, s in SCEN)
         + " | other-robot: reproduced / deviates | wall time of the run |",
         "|---|---|---|---|" + "---|" * len(SCEN) + "---|---|"]
    decl = {x[0]: x for x in ROBOTS}
    for r in records:
        d = decl.get(r["label"])
        opts = "" if d is None else f"`{d[2]}` " + " ".join(f"`{x}`" if x.startswith("--") else x for x in d[3])
        js, errs = r.get("job_seconds", {}), r.get("errors", [])
        for pl in r["plants"]:
            cells = []
            for mod, _ in SCEN:
                done = [s for j, s in js.items() if j.startswith(f"{mod}/{pl}/") or j == f"{mod}/{pl}"]
                bad = [j for j in errs if j.startswith(f"{mod}/{pl}")]
                cells.append("error" if bad else f"yes ({sum(done):.0f} s)" if done else "–")
            v = r.get("verdicts", {})
            rep, dev = v.get(f"{pl}|other-robot:reproduced", 0), v.get(f"{pl}|other-robot:deviates", 0)
            status = f"{rep} / {dev}" if r["rc"] == 0 else f"run failed (exit {r['rc']}): {' '.join(r['stderr'])}"
            L.append(f"| {r['label']} | {opts} | {r.get('dof', '?')} | {pl} | " + " | ".join(cells) + f" | {status} | "
                     f"{r['wall_s']:.0f} s |")
    return "\n".join(L) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m paper_repro.robot_table", description=__doc__.split("\n\n")[0])
    ap.add_argument("--engine", default="mujoco", help="the engine run next to the reference plant (default mujoco)")
    ap.add_argument("--out", default="/tmp/robot-table", help="folder of the runs (default /tmp/robot-table)")
    ap.add_argument("--only", nargs="+", default=None, help="labels (prefixes) of ROBOTS to run")
    ap.add_argument("--write-docs", action="store_true", help="replace the table in docs/ROBOT.md")
    ap.add_argument("--table-only", action="store_true", help="run nothing: the table of OUT/robot_table.json")
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    old = out / "robot_table.json"
    keep = {r["label"]: r for r in json.loads(old.read_text())} if (a.only or a.table_only) and old.is_file() else {}
    recs = []
    for label, rel, tool, extra, figs in ROBOTS:
        if a.table_only or (a.only and not any(label.startswith(o) for o in a.only)):
            continue
        rec = _one(label, rel, tool, extra, figs, ("reference", a.engine), out)
        keep[label] = rec
        print(f"{label}: exit {rec['rc']}, {rec['wall_s']:.0f} s", flush=True)
        recs.append(rec)
    order = [r[0] for r in ROBOTS]
    every = sorted(keep.values(), key=lambda r: order.index(r["label"]) if r["label"] in order else len(order))
    text = table(every)
    (out / "robot_table.md").write_text(text)
    (out / "robot_table.json").write_text(json.dumps(every, indent=2, default=dict) + "\n")
    print(text)
    if a.write_docs:
        doc = ROOT / "docs" / "ROBOT.md"
        s = doc.read_text()
        if BEGIN not in s or END not in s:
            sys.exit(f"error: {doc} has no robot-table markers")
        head, rest = s.split(BEGIN, 1)
        doc.write_text(head + BEGIN + "\n\n" + text + "\n" + END + rest.split(END, 1)[1])
    return 0 if all(r["rc"] == 0 for r in every) else 1


if __name__ == "__main__":
    sys.exit(main())
