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
