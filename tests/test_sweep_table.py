"""Tests of sweep.table: the Parquet file keeps every row, the spec, the types and errors."""

import dataclasses
import math

import pyarrow as pa
import pyarrow.parquet as pq

from sweep.runs import ResultRow
from sweep.spec import parse_spec
from sweep.table import read_table, write_table

SPEC = {
    "sweep": {"name": "tab", "experiment": "step", "figures": ["overshoot_pct"]},
    "axes": {"volts": [1.0, 2.0], "network": ["thesis", "none"]},
    "settings": {"joint": "elbow"},
}


def _rows(spec):
    out = []
    for r in spec.rows():
        error = "ValueError: boom" if r.index == 3 else None
        figures = {} if error else {"overshoot_pct": 10.0 + r.index}
        out.append(
            ResultRow(r.index, r.key, r.seed, "step", dict(r.params), figures, error, 0.1, "0.1.0")
        )
    return out


def test_table_round_trip_keeps_rows_spec_and_errors(tmp_path):
    spec = parse_spec(SPEC)
    path = write_table(_rows(spec), spec, tmp_path / "t.parquet")
    stored_table = read_table(path)
    table, stored = stored_table
    cols = table.to_pydict()
    assert stored == SPEC and table.num_rows == 4
    assert stored_table.spec is stored and stored_table.table is table
    assert cols["error"] == [None, None, None, "ValueError: boom"]
    assert cols["overshoot_pct"][:3] == [10.0, 11.0, 12.0] and math.isnan(cols["overshoot_pct"][3])
    assert cols["volts"] == [1.0, 1.0, 2.0, 2.0] and cols["network"][:2] == ["thesis", "none"]
    assert cols["seed"] == [r.seed for r in spec.rows()]
    assert pq.read_schema(path).field("seed").type == "int64"


def test_an_empty_sweep_still_writes_a_table(tmp_path):
    spec = parse_spec(SPEC)
    table, _ = read_table(write_table([], spec, tmp_path / "e.parquet"))
    assert table.num_rows == 0 and "overshoot_pct" in table.column_names


def test_warnings_are_a_list_column_with_a_flag(tmp_path):
    spec = parse_spec(SPEC)
    rows = _rows(spec)
    said = ["black-box k low from the clipped PRBS drive", "grey-box poles a complex pair"]
    rows[1] = dataclasses.replace(rows[1], warnings=said)
    path = write_table(rows, spec, tmp_path / "w.parquet")
    cols = read_table(path).table.to_pydict()
    assert cols["warnings"] == [[], said, [], []]
    assert cols["flagged"] == [False, True, False, False]
    kind = pq.read_schema(path).field("warnings").type
    assert pa.types.is_list(kind) and pa.types.is_string(kind.value_type)
