"""paper_repro.removal on short real grinding runs (reference plant)."""
from __future__ import annotations

import numpy as np
import pytest

from core.errors import InvalidParameter
from core.model import RobotModel
from core.process import PrestonParams, ProcessDisturbance, removed_volume
from paper_repro import removal, removal_report
from paper_repro.scenarios import grinding
from paper_repro.scenarios.context import RunContext
from paper_repro.scenarios.grinding_setup import GrindingReading

T = 1.5  # s: first contact and 0.5 s of path


@pytest.fixture(scope="module")
def run():
    return grinding._run("reference", "basic", T, RunContext())[0]


def test_path_frame_is_the_task_path():
    task = grinding._task()
    ts = np.linspace(0.0, 30.0, 601)
    p, s, tan, n = removal.path_frame(task, ts)
    ref = np.array([task.path(t)[0] for t in ts])
    np.testing.assert_allclose(p, ref, rtol=0, atol=1e-12)
    assert np.all(np.diff(s) >= 0)
    np.testing.assert_allclose(np.linalg.norm(tan, axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(np.sum(tan * n, axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(n, np.broadcast_to(task.normal, n.shape), atol=1e-12)  # planar face


def test_tool_positions_equal_the_model_fk(run):
    model = RobotModel()
    q = run[[f"q{j}" for j in range(1, 7)]].to_numpy()[::50]
    ref = np.array([model.fk(x)[0] for x in q])
    np.testing.assert_allclose(removal.tool_positions(model, q), ref, rtol=0, atol=1e-15)
    with pytest.raises(InvalidParameter, match="q"):
        removal.tool_positions(model, q[:, :5])


def test_removal_of_a_real_run_conserves_volume(run):
    task, model = grinding._task(), RobotModel()
    res = removal.compute(run, task, model)
    p = removal.PARAMS
    f = np.maximum(res["f_true"], 0.0)
    p_tool = removal.tool_positions(model, run[[f"q{j}" for j in range(1, 7)]].to_numpy())
    vel = np.gradient(p_tool, run["t"].to_numpy(), axis=0)
    n = task.normal
    feed = np.linalg.norm(vel - np.outer(vel @ n, n), axis=1)
    expect = float(np.sum(p.k_p * f * (2 * np.pi * p.spindle_rpm / 60 * p.wheel_radius + feed) * 1e-3))
    assert expect > 0
    # the grid spans every patch: volume = sum k_p F v dt to rounding (tests/test_process.py: 1e-9)
    assert removed_volume(res["grid"], res["depth"]) == pytest.approx(expect, rel=1e-9)
    tr = removal.profile_trace(res)
    assert list(tr.columns[:5]) == ["t", "s", "depth_um", "nominal_um", "ratio"]
    assert tr["ratio"].notna().any() and np.all(np.diff(tr["t"]) >= 0)
    assert np.max(np.abs(res["w"])) < 5e-3  # the tool stays on the path laterally (mm)


def test_k_p_cancels_in_the_ratio(run):
    task, model = grinding._task(), RobotModel()
    a = removal.profile_trace(removal.compute(run, task, model))
    b = removal.profile_trace(removal.compute(run, task, model, PrestonParams(k_p=9e-10)))
    np.testing.assert_allclose(b["ratio"], a["ratio"], rtol=1e-9)
    np.testing.assert_allclose(b["depth_um"], 3 * a["depth_um"], rtol=1e-9)


def test_process_surface_option(run):
    task = grinding._task()
    assert removal.process_surface(task, None, 1e-3) == (task.surface, None)
    assert removal.process_surface(task, ProcessDisturbance(), 1e-3) == (task.surface, None)
    with pytest.raises(InvalidParameter, match="process"):
        removal.process_surface(task, {"spindle_force": 1.0}, 1e-3)
    vib = grinding._run("reference", "basic", T, RunContext(reading=GrindingReading(process=ProcessDisturbance(
        spindle_frequency=167.0, spindle_force=2.0))))[0]
    quiet = run["t"] > 1.0
    # the 2 N spindle force reaches the true contact force (same run otherwise)
    d = (vib["fz_true"] - run["fz_true"])[quiet]
    assert np.ptp(d) > 2.0


def test_roughness_hook_from_the_environment(monkeypatch):
    monkeypatch.setenv(removal_report.HOOK_ENV, "numpy:ptp")
    assert removal_report.roughness_hook() is np.ptp
    monkeypatch.setenv(removal_report.HOOK_ENV, "no_such_module_x:f")
    with pytest.raises(InvalidParameter, match=removal_report.HOOK_ENV):
        removal_report.roughness_hook()
    monkeypatch.delenv(removal_report.HOOK_ENV)
    assert removal_report.roughness_hook() is None


def toy_ra(s, depth):
    """Toy roughness model for the hook test: Ra = mean |depth - mean depth| of the profile."""
    return float(np.mean(np.abs(depth - depth.mean())))


def test_roughness_hook_reaches_the_removal_table(tmp_path, monkeypatch):
    (tmp_path / "traces").mkdir()
    s = np.arange(400) * 1e-4
    depth_um = 100.0 + np.sin(2 * np.pi * s / 1e-3)
    tr = {"t": 3.0 + s, "s": s, "depth_um": depth_um, "nominal_um": np.full(s.size, 100.0),
          "ratio": depth_um / 100.0}
    import pandas as pd

    pd.DataFrame(tr).to_csv(tmp_path / "traces" / "removal_avic_reference.csv", index=False)
    monkeypatch.delenv(removal_report.HOOK_ENV, raising=False)
    rows = removal_report.summary(tmp_path)
    assert len(rows) == 1 and "Ra (user roughness model) [um]" not in rows[0]
    assert not any("USER" in line for line in removal_report.report_lines(rows))
    monkeypatch.setenv(removal_report.HOOK_ENV, "paper_repro.tests.test_removal:toy_ra")
    rows = removal_report.summary(tmp_path)
    ra = rows[0]["Ra (user roughness model) [um]"]
    assert ra == pytest.approx(2 / 10 / np.tan(np.pi / 10), rel=1e-9)  # 1 um x sampled mean |sin|, N = 10
    text = "\n".join(removal_report.report_lines(rows))
    assert "USER's model" in text and "experiment.roughness <= 0.4: no" in text
    assert rows[0]["over-grinding length [mm]"] == pytest.approx(0.0)  # +-1 % stays inside the 4 % band


def test_removal_table_finds_engine_profile_plants(tmp_path):
    """An engine-profile run names its plants ``engine@profile`` (python -m paper_repro profiles): the removal
    table reads its plants from the stored trace names, so such a run has its removal outputs too (it found
    none when it listed only the registered backends, and the manifest check failed the profiles run)."""
    import pandas as pd

    (tmp_path / "traces").mkdir()
    s = np.arange(50) * 1e-4
    tr = pd.DataFrame({"t": 3.0 + s, "s": s, "depth_um": np.full(s.size, 100.0), "nominal_um": np.full(s.size, 100.0),
                       "ratio": np.ones(s.size)})
    for name in ("removal_avic_mujoco@native", "removal_basic_reference", "removal_aic_nosuchplant"):
        tr.to_csv(tmp_path / "traces" / f"{name}.csv", index=False)
    found = [(b, c) for b, c, _ in removal_report._runs(tmp_path)]
    assert found == [("reference", "basic"), ("mujoco@native", "avic"), ("nosuchplant", "aic")]
