"""Regression tests of the two Fig. 10 scenario bugs of issue 8 item 6, and of the reading mapping."""
from __future__ import annotations

import copy
import math

import numpy as np
import pandas as pd
import pytest

from paper_repro import calibration
from paper_repro.measure import evaluate
from paper_repro.registry import load_claims
from paper_repro.scenarios import fig10
from paper_repro.scenarios.common import Result
from paper_repro.scenarios.context import RunContext
from paper_repro.verdict import judge


def _case_d(f):
    t = np.arange(f.size) * 1e-3 + 1.0
    r = Result()
    tr = r.add_trace("d", pd.DataFrame({"t": t, "f_aic": f, "f_avic": f, "f_d": np.full_like(f, 30.0)}))
    fig10._measure_case(r, "force1d", "primary", "d", tr, t, "fig10_1d")
    (m,) = [m for m in r.measurements if m.claim_id == "fig10d.aic.min"]
    return evaluate(r.traces[tr], m), m


def test_fig10d_min_not_reached_is_reported_as_not_reached():
    # before the fix the minimum fell back to the pre-event 15 N
    f = np.concatenate([np.full(500, 15.0), np.linspace(15.0, 29.9, 1000), np.full(1500, 29.9)])
    v, m = _case_d(f)
    assert math.isnan(v) and "not reached" in m.label
    claim = {c.claim_id: c for c in load_claims()}["fig10d.aic.min"]
    assert judge(claim, v) == "deviates"


def test_fig10d_min_after_reaching_fd():
    f = np.concatenate([np.full(500, 15.0), np.linspace(15.0, 36.0, 100), np.linspace(36.0, 28.0, 200),
                        np.full(2200, 30.0)])
    v, _ = _case_d(f)
    assert v == pytest.approx(28.0)


def test_press_run_uses_its_ctx_not_a_module_global(monkeypatch):
    seen = []
    monkeypatch.setattr(fig10, "T", 0.004)  # four control steps are enough to build and step everything

    def fake(kind, dt, conv, cal, rnn_seed=0):  # rnn_seed: the declared seed set's network seed (paper_repro.seeds)
        seen.append((kind, dt, conv, cal["marker"]))
        return real(kind, dt, conv, {k: v for k, v in cal.items() if k != "marker"}, rnn_seed=rnn_seed)

    real = fig10.force_controller
    monkeypatch.setattr(fig10, "force_controller", fake)
    cal = copy.deepcopy(calibration.load())
    cal["marker"] = "ctx-a"
    fig10._press_run("reference", "a", "aic", RunContext(cal=cal))
    cal2 = dict(cal, marker="ctx-b")
    fig10._press_run("reference", "a", "avic", RunContext(cal=cal2))
    assert seen == [("aic", 1e-3, "inverse", "ctx-a"), ("avic", 1e-3, "inverse", "ctx-b")]
    assert not hasattr(fig10, "_CAL")


def test_press_run_takes_a_controller_factory_from_ctx(monkeypatch):
    monkeypatch.setattr(fig10, "T", 0.003)
    calls = []

    def make(kind, dt, conv, rnn_seed=0):  # the factory protocol: (kind, dt, conv, rnn_seed=) (paper_repro.seeds)
        calls.append((kind, dt, conv))
        return fig10.force_controller(kind, dt, conv, calibration.load(), rnn_seed=rnn_seed)

    fig10._press_run("reference", "b", "aic", RunContext(force_controller=make, reading=fig10.Fig10Reading(
        press_convention="direct", press_ramp=0.0)))
    assert calls == [("aic", 1e-3, "direct")]
