"""One executor interface: serial, spawn process pool and dask give the same results."""
from __future__ import annotations

import os

import pytest

from core.errors import InvalidParameter
from paper_repro.executor import DaskExecutor, ProcessExecutor, SerialExecutor, make_executor
from paper_repro.pipeline import run_all


def _square_pid(x):  # top level: picklable for spawned workers
    if x < 0:
        raise ValueError(f"negative {x}")
    return x * x, os.getpid()


def test_serial_map_keeps_input_order_runs_lazily_and_reraises():
    with SerialExecutor() as ex:
        assert [v for v, _ in ex.map(_square_pid, [3, 1, 2])] == [9, 1, 4]
        with pytest.raises(ValueError, match="negative -1"):
            ex.map(_square_pid, [1, -1])
        f = ex.submit(_square_pid, -3)  # nothing runs (or raises) until the result is asked for
        with pytest.raises(ValueError, match="negative -3"):
            f.result()


def test_make_executor_validates():
    assert isinstance(make_executor("process", 1), SerialExecutor)
    with pytest.raises(InvalidParameter, match="executor"):
        make_executor("threads", 2)
    with pytest.raises(InvalidParameter, match="jobs"):
        make_executor("process", 0)
    with pytest.raises(InvalidParameter, match="address"):
        make_executor("process", 2, address="tcp://127.0.0.1:8786")


def _files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.suffix in (".csv", ".parquet")}


def test_serial_and_process_pool_give_identical_claims_and_traces(tmp_path):
    figs = ["fig3", "fig5_impedance_sweep"]
    run_all(tmp_path / "serial", figs, ["reference"], jobs=1, progress=False, executor="serial")
    with ProcessExecutor(2) as ex:
        assert ex._pool._mp_context.get_start_method() == "spawn"
        run_all(tmp_path / "pool", figs, ["reference"], progress=False, executor=ex)
        res = ex.map(_square_pid, list(range(6)))  # input order, whatever order they finish in
        assert [v for v, _ in res] == [i * i for i in range(6)]
        assert os.getpid() not in {p for _, p in res}  # really ran in other processes
        with pytest.raises(ValueError, match="negative -2"):
            ex.submit(_square_pid, -2).result()
    a, b = _files(tmp_path / "serial"), _files(tmp_path / "pool")
    assert "claims.csv" in a and any(k.startswith("traces/") for k in a)
    assert a == b  # claims.csv rows (values, verdicts, recipes) and every trace, byte for byte


def test_dask_local_cluster_gives_identical_claims(tmp_path):
    pytest.importorskip("dask.distributed")
    run_all(tmp_path / "serial", ["fig3"], ["reference"], progress=False, executor="serial")
    with DaskExecutor(jobs=1) as ex:
        assert [v for v, _ in ex.map(_square_pid, [2, 3])] == [4, 9]
        run_all(tmp_path / "dask", ["fig3"], ["reference"], progress=False, executor=ex)
    assert _files(tmp_path / "serial") == _files(tmp_path / "dask")
