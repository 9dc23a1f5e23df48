"""Engine profiles in the reproduction (issue 9 items 3 and 5): --profile, ENGINE@PROFILE plants, the profile
table and the cross-simulator table's profile/dt/band/engine_sensitive columns."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import backends
from backends._profiles import UnknownProfile
from paper_repro import cli, profiles, report
from paper_repro.measure import Measurement, trace_file, write_trace


def test_parse_profiles_and_unknown_profile_hint():
    assert profiles.parse_profiles("native,defaults") == ["native", "defaults"]
    assert profiles.parse_profiles(["normalised", "native,normalised"]) == ["normalised", "native"]
    with pytest.raises(UnknownProfile, match="did you mean 'native'"):
        profiles.parse_profiles("nativ")
    with pytest.raises(UnknownProfile):
        profiles.parse_profiles(",")


def test_run_with_an_unknown_profile_exits_2_with_the_hint(tmp_path, capsys):
    assert cli.main(["run", "--figure", "fig8", "--profile", "defualts", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'defaults'" in err and not (tmp_path / "o").exists()


def test_expand_names_and_the_reference_plant_note():
    assert profiles.expand(None, None) == (None, [])
    assert profiles.expand(["mujoco"], ["normalised"]) == (["mujoco"], [])
    names, notes = profiles.expand(["reference", "mujoco"], ["normalised", "native"])
    assert names == ["reference", "mujoco", "mujoco@native"]
    assert len(notes) == 1 and "reference plant has one profile" in notes[0]


def test_make_understands_engine_at_profile():
    if "mujoco" not in backends.available():
        pytest.skip("mujoco not installed")
    with backends.make("mujoco@defaults") as p:
        assert p.profile == "defaults"
    with pytest.raises(UnknownProfile):
        backends.make("mujoco@default")
    from core.errors import InvalidParameter

    with pytest.raises(InvalidParameter, match="profile"):
        backends.make("mujoco@native", profile="defaults")


def test_plan_runs_profiled_plants():
    from paper_repro.pipeline import plan

    if "dart" not in backends.available():
        pytest.skip("dart not installed")
    jobs = plan(["fig8"], ["reference", "dart@native"])
    assert {j[1] for j in jobs} == {"reference", "dart@native"}


def _row(cid, backend, measured, verdict, variant="primary"):
    return {"claim_id": cid, "backend": backend, "measured": repr(measured), "verdict": verdict, "variant": variant,
            "paper_value": "17.82", "unit": "N", "role": "validate"}


def test_profile_table_band_sensitivity_and_reference_delta():
    rows = [_row("fig10b.aic.max", "reference", 17.0, "reproduced"),
            _row("fig10b.aic.max", "mujoco", 17.0, "reproduced"),
            _row("fig10b.aic.max", "mujoco@native", 21.0, "deviates"),
            _row("fig10b.aic.max", "force1d", 30.0, "deviates"),  # not a 6-DOF plant: not in the band
            _row("fig15.aic.peak", "reference", 30.0, "reproduced"), _row("fig15.aic.peak", "dart", 30.5, "reproduced")]
    t = {(r["claim_id"], r["variant"]): r for r in profiles.profile_table(rows)}
    a = t[("fig10b.aic.max", "primary")]
    assert (float(a["min"]), float(a["max"]), a["n_runs"]) == (17.0, 21.0, 3)
    assert a["engine_sensitive"] is True and a["verdicts"] == "deviates:1;reproduced:2"
    assert float(a["native_min"]) == 21.0 and a["defaults_min"] == ""
    assert float(a["normalised_max_abs_delta_vs_reference"]) == 0.0
    b = t[("fig15.aic.peak", "primary")]
    assert b["engine_sensitive"] is False and float(b["normalised_max_abs_delta_vs_reference"]) == 0.5
    md = profiles.section(list(t.values()), 12.0, ["a note"])
    assert "**1 of 2**" in md and "a note" in md


def test_cross_sim_profile_dt_columns_and_one_delta_column(tmp_path):
    (tmp_path / "traces").mkdir()
    write_trace(pd.DataFrame({"t": np.arange(5) * 1e-3, "x": np.zeros(5)}), tmp_path / "traces" / trace_file("tr"))

    def res(backend, value):
        m = Measurement("fig10b.aic.max", backend, "tr", ("x",), "peak", scenario="fig10_6dof", controller="aic")
        return {"rows": [{"m": m, "value": value}]}

    cs = report.cross_sim([res("reference", 17.0), res("mujoco", 17.0 + 1e-12), res("mujoco@native", 21.0),
                           res("pybullet@native", 17.5)], tmp_path)
    by = {r["profile"]: r for r in cs}
    norm, nat = by["normalised"], by["native"]
    assert norm["dt"] == "0.001" and nat["dt"] == "0.001"
    assert "mujoco" not in norm and float(norm["max_abs_delta_vs_reference"]) == pytest.approx(1e-12)
    assert norm["engine_sensitive"] is False
    assert float(nat["mujoco"]) == 21.0 and float(nat["pybullet"]) == 17.5 and "reference" not in nat
    assert nat["engine_sensitive"] is True and (float(nat["min"]), float(nat["max"])) == (17.5, 21.0)


def test_profiles_command_rejects_an_unknown_profile_before_running(tmp_path, capsys):
    assert cli.main(["profiles", "--out", str(tmp_path / "o"), "--profile", "nativ"]) == 2
    assert "did you mean 'native'" in capsys.readouterr().err and not (tmp_path / "o").exists()
