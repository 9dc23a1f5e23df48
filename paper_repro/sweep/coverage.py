"""Two-way coverage of the declared space: every pair of options that never ran together is listed.

The declared space has far too many combinations to run or to list one by one (27 axes).  What the
sweep guarantees instead (issue 20 item 3: nothing falls out silently): for every job and every pair
of axes that can both move it, every pair of their non-literal options either ran together in some
reading on that job, or is listed in ``not_run.csv`` (``reading_id`` empty, ``axis = a+b``,
``option = x+y``) with the reason: an ``[[incompatible]]`` entry, a declared-not-run option, or
*not in the design* (the one-at-a-time runs, the AVIC factorial and the optuna study did not draw it).
"""
from __future__ import annotations

import itertools

__all__ = ["uncovered_pairs", "NOT_IN_DESIGN"]

NOT_IN_DESIGN = "never run together: not in the design (one-at-a-time + AVIC factorial + optuna study)"


def uncovered_pairs(space, per_reading: dict) -> list[tuple[str, str, str, str, str]]:
    """[("", job, "a+b", "x+y", reason)] for every non-literal option pair of two axes of a job never run together."""
    ran = {}  # job -> {(axis, option, axis, option)}
    for tasks in per_reading.values():
        for job, t in tasks.items():
            dev = sorted(space.deviations(t.reading).items())
            ran.setdefault(job, set()).update((a, x, b, y) for (a, x), (b, y) in itertools.combinations(dev, 2))
    out = []
    for job in sorted(ran):
        axes = [a for a in space.axes if job in a.jobs]
        for a, b in itertools.combinations(sorted(axes, key=lambda a: a.name), 2):
            for x in a.options:
                for y in b.options:
                    if x == a.literal or y == b.literal or (a.name, x, b.name, y) in ran[job]:
                        continue
                    why = ""
                    for inc in space.incompatible:
                        opts = dict(inc.options)
                        if (set(opts) <= {a.name, b.name} and x in opts.get(a.name, (x,))
                                and y in opts.get(b.name, (y,))):
                            why = inc.reason
                    if not why and not a.runnable(x, job):
                        why = f"{a.name}={x}: {a.why_not(x, job)}"
                    if not why and not b.runnable(y, job):
                        why = f"{b.name}={y}: {b.why_not(y, job)}"
                    out.append(("", job, f"{a.name}+{b.name}", f"{x}+{y}", why or NOT_IN_DESIGN))
    return out
