"""How a run stores its traces: at the rate its claims need, in float32, engine traces as deltas, with provenance.

Every claim is computed from the trace AS STORED (the pipeline measures the read-back frame, the sweep the
same frame through :func:`as_stored`), so every number in claims.csv is exactly recomputable from the file.

* **Rate.** A scenario declares the stride of each trace (``paper_repro.manifest.Trace.every``): the trace
  keeps every ``every``-th computed sample, the first included.  The strides were chosen as the coarsest of
  1, 2, 5, 10 at which no claim row measured on the trace changes by more than float32 storage alone changes
  it (measured on the full-rate float64 traces of the run committed at a212c6e; the unnamed cross-simulator
  numbers of cross_sim.csv were not part of that choice).
* **Precision.** ``t`` stays float64; every other float column is stored as float32 of its deviation from
  its median (the offset, float64 in the metadata), so about 7 significant digits of the deviation: a signal
  settling on a target keeps its small errors.  :func:`read` returns float64 columns (offset added back).
* **Encoding (lossless).**  Each float column is stored as the first difference of its bit patterns (float32
  signals as int32, ``t`` as int64; wrapping integer arithmetic, so decoding by a cumulative sum is exact),
  byte-stream-split and zstd level 12 (:data:`PARQUET_OPTIONS`); the metadata key ``hfpc.bitdiff`` names the
  columns so encoded and their float type.  A smooth signal's neighbouring samples share their high bytes, so
  the differences compress to about half of the plain float32 columns.  Files without the key (older results)
  hold the floats themselves; :func:`read` reads both.
* **Derivable traces.** After the run, a 6-DOF engine's trace whose reference-plant twin has the same columns
  and length is stored as the int32 difference of the float32 bit patterns (:func:`delta_pass`): decoding is
  exact (integer arithmetic), and under the normalised profile most differences are 0.
* **Provenance.** The parquet key-value metadata (keys ``hfpc.*``) holds the code version, the reading id,
  the seed, the plant and its engine profile, the job, the scenario options, the stride and the stored rate.
* **Full-precision fingerprint.** ``hfpc.sha256`` holds the sha256 of every column's bytes as computed (at the
  stride, before float32), :func:`column_hashes`: a rerun is checked bit for bit against it although the stored
  signals are float32 (paper_repro/tests/test_trace_identity.py).
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pandas as pd

from paper_repro.sweep.code_version import code_version as cv

__all__ = ["as_stored", "write", "read", "stored", "recode", "metadata", "delta_pass", "code_version", "provenance",
           "column_hashes", "strided", "PARQUET_OPTIONS"]

PREFIX = "hfpc."
#: pyarrow.parquet.write_table options of every stored trace.  Measured on the 108 committed traces (10.1 MB as
#: plain float32, zstd 9): bit differences byte-stream-split 6.48 MB at zstd 9, 6.34 MB at 12, 6.16 MB at 19, and
#: writing all of them took 1.0 s, 1.3 s, 11.4 s (2 cores, load 10): 12 is the knee.
PARQUET_OPTIONS = {"compression": "zstd", "compression_level": 12, "use_dictionary": False,
                   "use_byte_stream_split": True}
_BITS = {np.dtype(np.float32): np.int32, np.dtype(np.float64): np.int64}


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """The sweep's code version (hash of the sources the numbers depend on), computed once per process."""
    return cv()


def provenance(scenario: str, backend: str, part: str, ctx, reading: str = "literal") -> dict:
    """The provenance keys of a job's traces (see the module docstring); ``ctx`` is the job's RunContext."""
    plant, _, profile = backend.partition("@")
    seeds = getattr(ctx, "seeds", None)
    opts = {"reading": repr(getattr(ctx, "reading", None)), "plant_options": dict(getattr(ctx, "plant_options", {})),
            "force_controller": repr(getattr(ctx, "force_controller", None))}
    out = {"code_version": code_version(), "reading": reading,
           "seed": repr(seeds) if seeds is not None else "scenario default (fixed in the code of this code_version)",
           "plant": plant, "profile": profile or ("normalised" if plant not in ("model", "force1d") else "-"),
           "job": f"{scenario}/{backend}/{part}", "options": json.dumps(opts, sort_keys=True, default=repr)}
    robot = getattr(ctx, "robot", None)
    if robot is not None:
        out.update(robot=getattr(robot, "urdf", ""), tool_frame=getattr(robot, "tool_frame", ""),
                   dof=getattr(robot, "dof", ""))
    return out


def _err(x: np.ndarray, off: float, scale: np.ndarray) -> float:
    """Mean error of float32 storage of ``x - off`` over the finite samples, each relative to ``scale``."""
    with np.errstate(all="ignore"):
        back = (x - off).astype(np.float32).astype(np.float64) + off
        e = np.abs(back - x)
        r = np.where(scale > 0, e / np.where(scale > 0, scale, 1.0), np.where(e > 0, 1.0, 0.0))
    return float(r.mean()) if r.size else 0.0


def _offset(x: np.ndarray) -> float:
    """The column's offset: its median over the finite samples rounded to float32 (so 0 stays 0) when that
    halves the mean storage error, each sample's error taken relative to the larger of its magnitude and its
    deviation from the median; else 0.  A signal settling on a target keeps its small deviations from it (a
    1e-7 N steady-state error on 15 N survives float32); a signal decaying to 0 keeps offset 0 and its
    relative precision down to its smallest samples."""
    x = x[np.isfinite(x)]
    if not x.size:
        return 0.0
    med = float(np.float32(np.median(x)))
    if med == 0.0:
        return 0.0
    scale = np.maximum(np.abs(x), np.abs(x - med))
    return med if _err(x, med, scale) < 0.5 * _err(x, 0.0, scale) else 0.0


def _float32(df: pd.DataFrame) -> tuple[pd.DataFrame, dict]:
    """(frame with float32 ``x - offset`` signal columns, {column: offset})."""
    cols, offs = {}, {}
    for c in df.columns:
        x = df[c].to_numpy()
        if c != "t" and x.dtype.kind == "f":
            x = x.astype(np.float64)
            offs[c] = _offset(x)
            cols[c] = (x - offs[c]).astype(np.float32)
        else:
            cols[c] = x
    return pd.DataFrame(cols), offs


def _float64(df: pd.DataFrame, offs: dict) -> pd.DataFrame:
    return pd.DataFrame({c: (df[c].to_numpy().astype(np.float64) + offs.get(c, 0.0) if df[c].dtype == np.float32
                             else df[c].to_numpy()) for c in df.columns})


def strided(df: pd.DataFrame, every: int = 1) -> pd.DataFrame:
    """Every ``every``-th row of ``df``, the first included (what a trace of stride ``every`` keeps)."""
    return df.iloc[::every].reset_index(drop=True) if every > 1 else df.reset_index(drop=True)


def column_hashes(df: pd.DataFrame) -> dict:
    """{column: sha256 of its bytes} of ``df`` as computed (full precision)."""
    return {c: hashlib.sha256(np.ascontiguousarray(df[c].to_numpy()).tobytes()).hexdigest() for c in df.columns}


def as_stored(df: pd.DataFrame, every: int = 1) -> pd.DataFrame:
    """The frame :func:`read` returns for ``df`` written with stride ``every`` (what the claims are measured on)."""
    if df.columns[0] != "t":
        raise ValueError("trace: first column must be 't'")
    return _float64(*_float32(strided(df, every)))


def write(df: pd.DataFrame, path, meta: dict | None = None, every: int = 1) -> pd.DataFrame:
    """Write ``df`` at stride ``every`` (float32 signals) with ``meta`` as ``hfpc.*`` metadata; returns the
    frame as read back (= :func:`as_stored`)."""
    if df.columns[0] != "t":
        raise ValueError(f"trace {path}: first column must be 't'")
    d = strided(df, every)
    t = d["t"].to_numpy(dtype=np.float64)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    md = {**(meta or {}), "every": every, "stored_dt_s": repr(dt),
          "stored_rate_hz": repr(1.0 / dt) if dt > 0 else "", "signals_dtype": "float32", "t_dtype": "float64"}
    f32, offs = _float32(d)
    md["offsets"] = json.dumps({c: repr(v) for c, v in offs.items()})
    md["sha256"] = json.dumps(column_hashes(d))
    _write_table(f32, path, md)
    return read(path)


def _encode(df: pd.DataFrame) -> tuple[pd.DataFrame, dict]:
    """(frame with every float column as the wrapping first difference of its bit patterns, {column: dtype})."""
    cols, kinds = {}, {}
    for c in df.columns:
        x = df[c].to_numpy()
        if x.dtype in _BITS:
            v = np.ascontiguousarray(x).view(_BITS[x.dtype])
            d = v.copy()
            d[1:] = v[1:] - v[:-1]  # wraps modulo 2**32 / 2**64: undone exactly by the wrapping cumsum of _decode
            cols[c], kinds[c] = d, x.dtype.name
        else:
            cols[c] = x
    return pd.DataFrame(cols), kinds


def _decode(df: pd.DataFrame, md: dict) -> pd.DataFrame:
    """The stored columns (float32 signals, float64 ``t``, int32 engine deltas) of a raw parquet frame."""
    kinds = json.loads(md.get("bitdiff", "{}"))
    if not kinds:
        return df
    cols = {}
    for c in df.columns:
        if c in kinds:
            ft = np.dtype(kinds[c])
            cols[c] = np.cumsum(df[c].to_numpy(), dtype=_BITS[ft]).view(ft)
        else:
            cols[c] = df[c].to_numpy()
    return pd.DataFrame(cols)


def _write_table(frame: pd.DataFrame, path, md: dict) -> None:
    """``frame`` (stored columns) to parquet at ``path``, float columns bit-difference encoded, ``md`` as metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    enc, kinds = _encode(frame)
    md = {**{k: v for k, v in md.items() if k != "bitdiff"}, **({"bitdiff": json.dumps(kinds)} if kinds else {})}
    table = pa.Table.from_pandas(enc, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}),
                                           **{f"{PREFIX}{k}".encode(): str(v).encode() for k, v in md.items()}})
    pq.write_table(table, os.fspath(path), **PARQUET_OPTIONS)


def stored(path, columns=None) -> pd.DataFrame:
    """A parquet trace's stored columns (all, or ``columns``) as written by :func:`write` (float32 offsets,
    int32 engine deltas), before the offsets and the engine delta are undone."""
    return _decode(pd.read_parquet(path, columns=columns), metadata(path))


def metadata(path) -> dict:
    """The ``hfpc.*`` metadata of a stored parquet trace (keys without the prefix)."""
    import pyarrow.parquet as pq

    raw = pq.read_schema(os.fspath(path)).metadata or {}
    return {k.decode()[len(PREFIX):]: v.decode() for k, v in raw.items() if k.decode().startswith(PREFIX)}


def _base_path(path: Path, name: str) -> Path:
    """The trace a delta trace is relative to: same folder, else the folder a SHARED.json points to."""
    p = path.parent / name
    if p.is_file():
        return p
    shared = path.parent / "SHARED.json"
    if shared.is_file():
        with open(shared) as f:
            s = json.load(f)
        if name in s.get("names", []):
            q = path.parent.parent.parent / s.get("same_as", "traces") / name
            if q.is_file():
                return q
    raise FileNotFoundError(f"trace {path} is stored relative to {name}, which is not found")


def read(path) -> pd.DataFrame:
    """A stored trace as float64 columns (``.parquet``, delta-encoded or not, or ``.csv`` of older results)."""
    path = Path(path)
    if path.suffix != ".parquet":
        return pd.read_csv(path)
    df = stored(path)
    md = metadata(path)
    base = md.get("delta_of")
    if base:
        ref = stored(_base_path(path, base))
        cols = {}
        for c in df.columns:
            if df[c].dtype == np.int32:
                cols[c] = (ref[c].to_numpy().view(np.int32) + df[c].to_numpy()).view(np.float32)
            else:
                cols[c] = df[c].to_numpy()
        df = pd.DataFrame(cols)
    offs = {c: float(v) for c, v in json.loads(md.get("offsets", "{}")).items()}
    return _float64(df, offs)


ENGINES_OF_REFERENCE = "_reference"


def delta_pass(traces: Path, engines) -> list[str]:
    """Rewrite every ``<stem>_<engine>.parquet`` whose ``<stem>_reference.parquet`` has the same columns and length
    as int32 deltas of the float32 bit patterns (exact).  Returns the names rewritten."""
    done = []
    for eng in engines:
        for p in sorted(Path(traces).glob(f"*_{eng}.parquet")):
            ref = p.with_name(p.name[: -len(f"_{eng}.parquet")] + f"{ENGINES_OF_REFERENCE}.parquet")
            if not ref.is_file():
                continue
            a, b = stored(p), stored(ref)
            if list(a.columns) != list(b.columns) or len(a) != len(b) or metadata(ref).get("delta_of"):
                continue
            cols = {}
            for c in a.columns:
                if a[c].dtype == np.float32 and b[c].dtype == np.float32:
                    cols[c] = a[c].to_numpy().view(np.int32) - b[c].to_numpy().view(np.int32)
                else:
                    cols[c] = a[c].to_numpy()
            md = {**metadata(p), "delta_of": ref.name}
            before = read(p)
            tmp = p.with_name(p.name + ".delta")
            _write_table(pd.DataFrame(cols), tmp, md)
            os.replace(tmp, p)
            after = read(p)
            if not all(np.array_equal(before[c].to_numpy(), after[c].to_numpy(), equal_nan=True) for c in before):
                raise RuntimeError(f"delta encoding of {p} does not decode to the stored trace")
            done.append(p.name)
    return done


def recode(path) -> bool:
    """Rewrite one stored trace with the current encoding (:data:`PARQUET_OPTIONS`, bit differences), keeping its
    stored columns and metadata; checks that it decodes to the same frame.  True when the file changed format
    (older results; ``python -m paper_repro.trace_store FILE...``)."""
    path = Path(path)
    md = metadata(path)
    if md.get("bitdiff"):
        return False
    before, raw = read(path), stored(path)
    tmp = path.with_name(path.name + ".recode")
    _write_table(raw, tmp, md)
    os.replace(tmp, path)
    after = read(path)
    if not all(np.array_equal(before[c].to_numpy(), after[c].to_numpy(), equal_nan=True) for c in before):
        raise RuntimeError(f"re-encoding {path} does not decode to the stored trace")
    return True


if __name__ == "__main__":
    import sys

    for a in sys.argv[1:]:
        print(a, "re-encoded" if recode(a) else "already current")
