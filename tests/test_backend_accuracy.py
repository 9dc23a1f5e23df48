"""``python -m backends.accuracy``: the speed-accuracy study (small configuration)."""
from __future__ import annotations

import pandas as pd
import pytest

from backends import accuracy


def test_study_writes_csv_and_figure_and_converges(tmp_path):
    rc = accuracy.main(["--out", str(tmp_path / "acc"), "--backend", "reference", "--T", "0.06",
                        "--dt-ms", "1,2", "--fine-ms", "0.1"])
    assert rc == 0
    df = pd.read_csv(tmp_path / "acc" / "accuracy.csv")
    assert list(df.columns) == accuracy.COLUMNS
    assert (tmp_path / "acc" / "accuracy.png").stat().st_size > 10_000
    free = df[df.case == "free"].set_index("dt")
    assert (free.status == "ok").all()
    # semi-implicit Euler is first order: halving dt halves the error against the fine run (up to the fine
    # run's own error, dt_fine / dt = 0.1 of it) and the energy drift
    assert 0.3 < free.error[1e-3] / free.error[2e-3] < 0.6
    assert 0.4 < free.energy_drift[1e-3] / free.energy_drift[2e-3] < 0.6
    press = df[df.case == "press"]
    assert (press.penetration_max > 0).all() and press.error.notna().all()


@pytest.mark.parametrize("args", [["--dt-ms", "0.3"], ["--dt-ms", "x"], ["--backend", "mujuco"], ["--T", "0"]])
def test_bad_arguments_exit_2_before_running(tmp_path, capsys, args):
    assert accuracy.main(["--out", str(tmp_path / "o"), *args]) == 2
    assert capsys.readouterr().err.startswith("error:")
    assert not (tmp_path / "o").exists()


def test_out_must_not_be_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("keep")
    assert accuracy.main(["--out", str(f), "--backend", "reference"]) == 2
    assert f.read_text() == "keep"


def test_study_rows_come_from_the_backend_registry():
    """A newly registered plant gets its rows from its registration (no table keyed by plant name)."""
    import backends

    backends.register("acc_toy", "backends.reference.rigid6:ReferencePlant", profiles=("normalised", "native"),
                      integrators=("RK4",))
    try:
        assert accuracy.profiles("acc_toy") == ("normalised", "normalised+RK4", "native")
    finally:
        backends.unregister("acc_toy")
    assert accuracy.profiles("reference") == ("normalised",)
    assert accuracy.profiles("mujoco") == ("normalised", "normalised+implicitfast", "normalised+RK4", "native",
                                           "defaults")
