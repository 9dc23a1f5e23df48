"""How the sweep stores its tables: the big machine-read ones as zstd parquet, the small ones people read as CSV.

:data:`PARQUET` names the tables stored as ``<name>.parquet`` instead of ``<name>.csv``: the per-reading
claim ledger (``claims_by_reading``), the declared-not-run list (``not_run``) and the measured axis reach
(``reach``), 3.6 MB of CSV in the committed sweep, 0.13 MB as parquet.  The parquet file holds every
column as the exact text the CSV would hold (``DataFrame.to_csv`` then read back as strings), dictionary-
encoded, so nothing is rounded: :func:`read` rebuilds that CSV text and parses it with the caller's
``pandas.read_csv`` options, and returns what reading the CSV would have returned.  Every other table
stays CSV.  :func:`read` and :func:`exists` accept either form (sweep folders written before this change
hold CSV), so ``paper_repro diff --sweep`` and ``sweep --check`` compare old and new folders alike.

``python -m paper_repro.sweep.tables DIR`` rewrites a sweep folder's CSV copies of these tables as parquet
(exactly: it checks the round trip).
"""
from __future__ import annotations

import io
import os
import sys
from pathlib import Path

import pandas as pd

__all__ = ["PARQUET", "path_of", "write", "read", "read_records", "exists", "convert"]

#: tables stored as parquet (machine-read, large); the rest are CSV
PARQUET = ("claims_by_reading", "not_run", "reach")
_OPTIONS = {"compression": "zstd", "compression_level": 19, "use_dictionary": True}


def _stem(name: str) -> str:
    return name[:-4] if name.endswith(".csv") else name[:-8] if name.endswith(".parquet") else name


def path_of(folder, name: str) -> Path:
    """Where table ``name`` (``claims_by_reading`` or ``claims_by_reading.csv``) is stored in ``folder``:
    the file present, else the form :func:`write` writes."""
    stem = _stem(name)
    pq_, csv_ = Path(folder) / f"{stem}.parquet", Path(folder) / f"{stem}.csv"
    if pq_.is_file() or not csv_.is_file() and stem in PARQUET:
        return pq_
    return csv_


def exists(folder, name: str) -> bool:
    return path_of(folder, name).is_file()


def _text_frame(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` as the strings its CSV holds (the CSV written and read back as text)."""
    return pd.read_csv(io.StringIO(df.to_csv(index=False)), dtype=str, keep_default_na=False)


def write(df: pd.DataFrame, folder, name: str) -> Path:
    """Write table ``name`` into ``folder`` in its form (atomically); removes the other form's stale copy."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    stem = _stem(name)
    d = Path(folder)
    if stem in PARQUET:
        p = d / f"{stem}.parquet"
        tmp = p.with_name(f".{p.name}.tmp{os.getpid()}")
        pq.write_table(pa.Table.from_pandas(_text_frame(df), preserve_index=False), os.fspath(tmp), **_OPTIONS)
        os.replace(tmp, p)
        (d / f"{stem}.csv").unlink(missing_ok=True)
    else:
        p = d / f"{stem}.csv"
        tmp = p.with_name(f".{p.name}.tmp{os.getpid()}")
        df.to_csv(tmp, index=False)
        os.replace(tmp, p)
    return p


def _csv_text(p: Path) -> str:
    if p.suffix == ".parquet":
        return pd.read_parquet(p).to_csv(index=False)
    return p.read_text()


def read(folder, name: str, **read_csv) -> pd.DataFrame:
    """Table ``name`` of ``folder`` as ``pandas.read_csv(<its CSV>, **read_csv)`` returns it, either form."""
    p = path_of(folder, name)
    if p.suffix != ".parquet":
        return pd.read_csv(p, **read_csv)
    return pd.read_csv(io.StringIO(_csv_text(p)), **read_csv)


def read_records(folder, name: str) -> list[dict]:
    """Table ``name`` as ``csv.DictReader`` rows (every value the CSV text), either form."""
    import csv

    p = path_of(folder, name)
    return list(csv.DictReader(io.StringIO(_csv_text(p))))


def convert(folder) -> list[str]:
    """Rewrite the CSV copies of the :data:`PARQUET` tables in ``folder`` as parquet; checks that the parquet
    reads back to the same CSV rows.  Returns the tables converted."""
    d = Path(folder)
    done = []
    for stem in PARQUET:
        c = d / f"{stem}.csv"
        if not c.is_file():
            continue
        before = pd.read_csv(c, dtype=str, keep_default_na=False)
        p = d / f"{stem}.parquet"
        tmp = p.with_name(f".{p.name}.tmp{os.getpid()}")
        import pyarrow as pa
        import pyarrow.parquet as pq

        pq.write_table(pa.Table.from_pandas(before, preserve_index=False), os.fspath(tmp), **_OPTIONS)
        if not pd.read_parquet(tmp).equals(before):
            tmp.unlink()
            raise RuntimeError(f"{c}: the parquet copy does not read back to the CSV's rows")
        os.replace(tmp, p)
        c.unlink()
        done.append(stem)
    return done


if __name__ == "__main__":
    for a in sys.argv[1:]:
        print(a, ", ".join(convert(a)) or "nothing to convert")
