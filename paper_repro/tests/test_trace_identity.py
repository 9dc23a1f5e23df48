"""Traces are bit-identical to the committed run (issue 23: the refactors must not move a number).

A small fast subset of the literal run, recomputed now and written as the pipeline writes traces,
against the committed ``results/traces/*.parquet`` themselves (not against hashes recorded after a
change): the Fig. 10 cases on the 1-DOF plant (inverse convention, ideal steps: the primary reading)
and the Fig. 10 press on the reference plant.  Every column, at the trace's declared stride and in full
precision, must have the sha256 the committed trace records (``hfpc.sha256``: the signals are stored as
float32, so the stored values alone could not show a one-ulp change); the stored values must also equal
what the trace store makes of the recomputed frame, bit for bit.
``results/`` is regenerated only by the lead; when a change is MEANT to move
numbers, this test fails until it is."""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from paper_repro import trace_store
from paper_repro.measure import read_trace, trace_file
from paper_repro.scenarios import fig10
from paper_repro.scenarios.context import RunContext

RESULTS = Path(__file__).resolve().parents[2] / "results" / "traces"


def _sha(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


def _check(res, names, tmp_path):
    for name in names:
        ref_p = RESULTS / trace_file(name)
        if not ref_p.is_file():
            pytest.skip(f"the committed results/ hold no trace {ref_p.name}")
        md = trace_store.metadata(ref_p)
        assert "sha256" in md, f"{ref_p.name} was stored without full-precision hashes: regenerate results/"
        every = int(md.get("every", 1))
        full = trace_store.strided(res.traces[name], every)
        want = json.loads(md["sha256"])
        assert list(full.columns) == list(want), name
        got = trace_store.column_hashes(full)
        for c in want:
            assert got[c] == want[c], f"{name}: column {c} differs from results/ in full precision"
        stored, ref = trace_store.as_stored(res.traces[name], every), read_trace(ref_p)
        assert list(stored.columns) == list(ref.columns) and len(stored) == len(ref), name
        for c in ref.columns:
            a, b = stored[c].to_numpy(), ref[c].to_numpy()
            assert a.dtype == b.dtype and _sha(a) == _sha(b), f"{name}: stored column {c} differs from results/"


def test_fig10_1dof_traces_equal_the_committed_ones(tmp_path):
    res = fig10.run("force1d", "inverse", RunContext(reading=fig10.Fig10Reading(shapes=("step",))))
    names = [f"fig10{c}_inverse_step" for c in fig10.CASES] + ["fig10all_inverse_step", "fig10_sserr_inverse_step"]
    assert set(names) == set(res.traces)
    _check(res, names, tmp_path)


def test_fig10_press_on_the_reference_plant_equals_the_committed_traces(tmp_path):
    res = fig10.run("reference", "press", RunContext())
    names = [f"fig10{c}_reference" for c in fig10.CASES] + ["fig10all_reference", "fig10_sserr_reference"]
    assert set(names) == set(res.traces)
    _check(res, names, tmp_path)


def test_the_comparison_can_fail(tmp_path):
    res = fig10.run("force1d", "inverse", RunContext(reading=fig10.Fig10Reading(shapes=("step",))))
    name = "fig10a_inverse_step"
    df = res.traces[name].copy()
    df["f_aic"] = np.nextafter(df["f_aic"].to_numpy(), np.inf)  # one ulp
    res.traces[name] = df
    with pytest.raises(AssertionError, match="f_aic"):
        _check(res, [name], tmp_path)
