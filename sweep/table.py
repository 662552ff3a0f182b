"""A sweep's results as one Parquet table: a row per run, spec and version attached.

Columns: ``index``, ``key``, ``seed``, ``experiment``, ``version``, ``error`` (null for
a run that worked), ``wall_s``, ``warnings`` (a list of strings: every warning the run's
result gave) and ``flagged`` (true when it gave one), then one column per parameter
(settings and axes), then one per figure (NaN where a run did not define it). The spec
(as JSON) is in the schema's metadata under ``tasrobot.sweep.spec``. Parquet
(``pyarrow``, already installed with the Rerun SDK) keeps the types and reads into
pandas, polars or DuckDB directly.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, NamedTuple

import pyarrow as pa
import pyarrow.parquet as pq

from files import write_bytes
from sweep.runs import ResultRow
from sweep.spec import SweepSpec

__all__ = ["TABLE_FILE", "META_KEY", "StoredTable", "write_table", "read_table", "table_columns"]

TABLE_FILE = "results.parquet"
META_KEY = b"tasrobot.sweep.spec"
_FIXED = ("index", "key", "seed", "experiment", "version", "error", "wall_s", "warnings", "flagged")


class StoredTable(NamedTuple):
    """A written table and the spec stored with it (:func:`read_table`)."""

    table: pa.Table
    #: The spec as it was given (its TOML tables), from the schema's metadata.
    spec: dict[str, Any]


def table_columns(rows: list[ResultRow], spec: SweepSpec) -> dict[str, list[Any]]:
    """The table's columns as lists (parameters, then the spec's figures).

    Parameters
    ----------
    rows : list of ResultRow
        The runs, in table order.
    spec : SweepSpec
        The sweep (its settings, axes and figures name the columns).

    Returns
    -------
    dict of str to list
        Column name → one value per run (figures NaN where a run did not define them).
    """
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


def write_table(rows: list[ResultRow], spec: SweepSpec, path: str | Path) -> Path:
    """Write ``rows`` (already sorted) as Parquet at ``path``, atomically.

    Parameters
    ----------
    rows : list of ResultRow
        The runs, in table order.
    spec : SweepSpec
        The sweep; its source is stored in the schema's metadata.
    path : str or Path
        The Parquet file.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    cols = table_columns(rows, spec)
    arrays = {}
    for name, values in cols.items():
        kinds = {type(v) for v in values if v is not None}
        if kinds == {int, float}:
            values = [None if v is None else float(v) for v in values]
        if name == "warnings":
            arrays[name] = pa.array([list(v) for v in values], pa.list_(pa.string()))
            continue
        arrays[name] = pa.array(values) if values else pa.array([], pa.null())
    table = pa.table(arrays)
    meta = {META_KEY: json.dumps(spec.source, default=str).encode()}
    table = table.replace_schema_metadata(meta)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    # through the write policy: whole or not at all, never through a planted link
    write_bytes(path, sink.getvalue().to_pybytes(), overwrite=True, follow_links=False)
    return path


def read_table(path: str | Path) -> StoredTable:
    """A written table and the spec stored with it.

    Parameters
    ----------
    path : str or Path
        A file :func:`write_table` wrote.

    Returns
    -------
    StoredTable
        The table and the stored spec (empty when the metadata has none).
    """
    table = pq.read_table(path)
    meta = table.schema.metadata or {}
    return StoredTable(table, json.loads(meta.get(META_KEY, b"{}")))
