"""The sweep's parquet tables (paper_repro/sweep/tables.py) read back exactly as their CSV would."""
import math

import pandas as pd

from paper_repro.sweep import tables


def _frame():
    return pd.DataFrame({"reading_id": ["a1", "b2", "c3"], "claim_id": ["x.y", "x,z", 'q"r'],
                         "measured": [0.1 + 0.2, math.nan, 1e-300], "moved": [True, False, True], "n": [1, 2, 3]})


def test_parquet_table_reads_as_its_csv(tmp_path):
    df = _frame()
    p = tables.write(df, tmp_path, "claims_by_reading")
    assert p.suffix == ".parquet" and not (tmp_path / "claims_by_reading.csv").exists()
    df.to_csv(tmp_path / "ref.csv", index=False)
    for kw in ({}, {"keep_default_na": False}, {"keep_default_na": False, "dtype": {"measured": str}}):
        pd.testing.assert_frame_equal(tables.read(tmp_path, "claims_by_reading", **kw),
                                      pd.read_csv(tmp_path / "ref.csv", **kw))
    assert tables.read(tmp_path, "claims_by_reading").measured[0] == 0.1 + 0.2  # repr text: not rounded
    rec = tables.read_records(tmp_path, "claims_by_reading")
    assert rec[1]["claim_id"] == "x,z" and rec[1]["measured"] == ""


def test_csv_tables_stay_csv_and_old_folders_read(tmp_path):
    assert tables.write(_frame(), tmp_path, "robust").suffix == ".csv"
    _frame().to_csv(tmp_path / "reach.csv", index=False)  # a folder written before the change
    assert tables.path_of(tmp_path, "reach").suffix == ".csv" and tables.exists(tmp_path, "reach.csv")
    before = tables.read(tmp_path, "reach")
    assert tables.convert(tmp_path) == ["reach"]
    assert not (tmp_path / "reach.csv").exists()
    pd.testing.assert_frame_equal(tables.read(tmp_path, "reach"), before)


def test_sweep_diff_reads_a_csv_baseline_against_a_parquet_sweep(tmp_path):
    from paper_repro import diff

    cbr = pd.DataFrame({"reading_id": ["r1"], "claim_id": ["abstract.force_error"], "backend": ["reference"],
                        "variant": ["primary"], "measured": [0.8], "verdict": ["reproduced"], "job": ["g"]})
    rob = pd.DataFrame({"claim_id": ["abstract.force_error"], "backend": ["reference"],
                        "robust_verdict": ["reproduced-literal"]})
    (tmp_path / "a" / "sweep").mkdir(parents=True)
    cbr.to_csv(tmp_path / "a" / "sweep" / "claims_by_reading.csv", index=False)  # the old format
    rob.to_csv(tmp_path / "a" / "sweep" / "robust.csv", index=False)
    (tmp_path / "b" / "sweep").mkdir(parents=True)
    tables.write(cbr, tmp_path / "b" / "sweep", "claims_by_reading")
    tables.write(rob, tmp_path / "b" / "sweep", "robust")
    assert diff.diff_sweeps(tmp_path / "a", tmp_path / "b") == []
    tables.write(cbr.assign(measured=0.9), tmp_path / "b" / "sweep", "claims_by_reading")
    ch = diff.diff_sweeps(tmp_path / "a", tmp_path / "b")
    assert [c.what for c in ch] == ["value"] and ch[0].key.startswith("claims_by_reading.csv:r1/")
