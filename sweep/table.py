"""A sweep's results as one Parquet table: a row per run, spec and version attached.

Columns: ``index``, ``key``, ``seed``, ``experiment``, ``version``, ``error`` (null for a
run that worked), ``wall_s``, then one column per parameter (settings and axes), then one
per figure (NaN where a run did not define it). The spec (as JSON) is in the schema's
metadata under ``tasrobot.sweep.spec``. Parquet (``pyarrow``, already installed with the
Rerun SDK) keeps the types and reads into pandas, polars or DuckDB directly.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from sweep.runs import ResultRow

__all__ = ["TABLE_FILE", "META_KEY", "write_table", "read_table", "table_columns"]

TABLE_FILE = "results.parquet"
META_KEY = b"tasrobot.sweep.spec"
_FIXED = ("index", "key", "seed", "experiment", "version", "error", "wall_s")


def table_columns(rows: list[ResultRow], spec) -> dict[str, list[Any]]:
    """The table's columns as lists (parameters, then the spec's figures)."""
    params = sorted({k for r in rows for k in r.params} | set(spec.settings) | set(spec.axes))
    cols: dict[str, list[Any]] = {name: [] for name in _FIXED}
    for name in (*params, *spec.figures):
        cols.setdefault(name, [])
    for r in rows:
        for name in _FIXED:
            cols[name].append(getattr(r, name))
        for name in params:
            cols[name].append(r.params.get(name))
        for name in spec.figures:
            cols[name].append(float(r.figures.get(name, math.nan)))
    return cols


def write_table(rows: list[ResultRow], spec, path: str | Path) -> Path:
    """Write ``rows`` (already sorted) as Parquet at ``path``, atomically."""
    path = Path(path)
    cols = table_columns(rows, spec)
    arrays = {}
    for name, values in cols.items():
        kinds = {type(v) for v in values if v is not None}
        if kinds == {int, float}:
            values = [None if v is None else float(v) for v in values]
        arrays[name] = pa.array(values) if values else pa.array([], pa.null())
    table = pa.table(arrays)
    meta = {META_KEY: json.dumps(spec.source, default=str).encode()}
    table = table.replace_schema_metadata(meta)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    pq.write_table(table, tmp)
    os.replace(tmp, path)
    return path


def read_table(path: str | Path) -> tuple[pa.Table, dict]:
    """A written table and the spec stored with it."""
    table = pq.read_table(path)
    meta = table.schema.metadata or {}
    return table, json.loads(meta.get(META_KEY, b"{}"))
