"""Traces on disk: float columns as wrapping bit-pattern differences, decoded exactly (paper_repro/trace_store.py)."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from paper_repro import trace_store


def _frame(n=400):
    t = np.arange(n) * 1e-3
    x = np.sin(40 * t) * 15.0
    x[7], x[8], x[9] = np.nan, np.inf, -np.inf  # specials and sign flips wrap the int32 differences
    x[10], x[11] = np.finfo(np.float32).max, -np.finfo(np.float32).max
    return pd.DataFrame({"t": t, "x": x, "k": np.arange(n, dtype=np.int64)})


def test_bit_differences_decode_exactly_and_are_what_is_on_disk(tmp_path):
    p = tmp_path / "a.parquet"
    back = trace_store.write(_frame(), p)
    md = trace_store.metadata(p)
    assert json.loads(md["bitdiff"]) == {"t": "float64", "x": "float32"}
    raw = pd.read_parquet(p)
    assert raw["x"].dtype == np.int32 and raw["t"].dtype == np.int64 and raw["k"].dtype == np.int64
    st = trace_store.stored(p)
    assert st["x"].dtype == np.float32 and st["t"].dtype == np.float64
    assert np.array_equal(np.cumsum(raw["x"].to_numpy(), dtype=np.int32), st["x"].to_numpy().view(np.int32))
    pd.testing.assert_frame_equal(back, trace_store.as_stored(_frame()))
    assert back["x"].isna().sum() == 1 and int(np.isinf(back["x"].to_numpy()).sum()) == 2
    assert back["x"].to_numpy()[10] == np.finfo(np.float32).max


def test_old_plain_float_files_read_the_same_and_recode_exactly(tmp_path):
    p = tmp_path / "old.parquet"
    new = trace_store.write(_frame(), tmp_path / "new.parquet")
    st = trace_store.stored(tmp_path / "new.parquet")
    md = {k: v for k, v in trace_store.metadata(tmp_path / "new.parquet").items() if k != "bitdiff"}
    table = pa.Table.from_pandas(st, preserve_index=False)  # the format before the bit differences
    table = table.replace_schema_metadata({f"hfpc.{k}".encode(): v.encode() for k, v in md.items()})
    pq.write_table(table, p, compression="zstd")
    pd.testing.assert_frame_equal(trace_store.read(p), new)
    assert trace_store.recode(p) and not trace_store.recode(p)
    pd.testing.assert_frame_equal(trace_store.read(p), new)
    assert "bitdiff" in trace_store.metadata(p)
