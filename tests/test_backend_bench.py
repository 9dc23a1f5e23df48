"""``python -m backends.bench`` prints the adapter-cost table (raw engine step, adapter, closed loop, ratios).

A smoke test of the output's structure only: the numbers are timings, never asserted (benchmarks print them)."""
from __future__ import annotations

import json

from backends import bench


def test_adapter_table_is_printed_and_written(tmp_path, capsys):
    js = tmp_path / "b.json"
    assert bench.main(["--adapter-only", "--backend", "reference", "--n", "200", "--json", str(js)]) == 0
    out = capsys.readouterr().out
    assert "adapter/raw" in out and "loop/raw" in out and "targets <= 1.5 and <= 2" in out
    r = json.loads(js.read_text())["adapter"]["reference"]
    assert set(r) == {"raw_us", "adapter_us", "loop_us", "adapter_vs_raw", "loop_vs_raw", "n"}
    assert r["adapter_vs_raw"] == r["adapter_us"] / r["raw_us"] and r["loop_vs_raw"] == r["loop_us"] / r["raw_us"]
    assert "README" not in out  # --adapter-only


def test_readme_loop_table(tmp_path, capsys):
    js = tmp_path / "b.json"
    assert bench.main(["--backend", "reference", "--n", "200", "--T", "0.2", "--repeat", "1", "--json", str(js)]) == 0
    out = capsys.readouterr().out
    assert "README 'Using the pieces' loop" in out and "ratio = loop / (engine + controller)" in out
    r = json.loads(js.read_text())["hybrid"]["reference"]
    base = r["engine_us"] + r["controller_us"]
    assert r["ratio"] == r["loop_us"] / base and r["ratio_steps"] == r["loop_steps_us"] / base
    assert r["ratio_first"] == r["first_run_us"] / base
