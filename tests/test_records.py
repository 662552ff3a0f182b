"""Tests of records: one to_dict for the result records."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pytest

from records import Record, record_dict
from tasrobot.output import json_ready


@dataclass
class _Inner(Record):
    a: float
    b: tuple[int, int]


@dataclass(frozen=True)
class _Outer(Record):
    name: str
    inner: _Inner
    values: list = field(default_factory=list)

    @property
    def total(self) -> float:
        return self.inner.a + sum(self.values)

    derived = ("total",)


class _Pair(NamedTuple):
    x: float
    y: tuple[float, float]


def test_fields_in_order_nested_records_copied_then_derived() -> None:
    rec = _Outer("r", _Inner(1.5, (2, 3)), [1.0, np.float64(2.0)])
    d = rec.to_dict()
    assert list(d) == ["name", "inner", "values", "total"]
    assert d["inner"] == {"a": 1.5, "b": (2, 3)}
    assert d["total"] == 4.5
    d["values"].append(9.0)  # a copy: the record is not changed through its dict
    assert rec.values == [1.0, 2.0]


def test_namedtuples_and_the_one_json_form() -> None:
    d = record_dict(_Pair(math.nan, (1.0, math.inf)))
    assert d["y"] == (1.0, math.inf)
    text = json.dumps(json_ready(d), allow_nan=False)
    assert json.loads(text) == {"x": None, "y": [1.0, None]}


def test_a_non_record_is_refused() -> None:
    with pytest.raises(TypeError, match="dataclass or NamedTuple"):
        record_dict({"a": 1})
    with pytest.raises(TypeError):
        record_dict(_Inner)  # the class, not a record


def test_the_project_records_keep_their_keys() -> None:
    from controllers.compensation.analysis import Margins
    from controllers.compensation.plants import thesis_joint

    m = Margins(6.0, 40.0, 3.0, 1.0, "exact")
    assert m.to_dict()["stable"] is True and list(m.to_dict())[-1] == "stable"
    j = thesis_joint("elbow")
    assert j.to_dict()["kb_v_per_deg"] == j.kb_v_per_deg


@dataclass
class _Declared(Record):
    t1_s: float
    codes: tuple[int, int]
    series: np.ndarray
    errors: list
    log: list = field(default_factory=list)

    json_omit = ("log",)
    json_rename = {"t1_s": "T1"}
    json_lists = ("codes", "series")
    json_none_for_nan = ("errors",)


def test_a_record_declares_its_json_differences() -> None:
    """Omitted fields, renamed keys, plain lists and NaN as None, declared on the class."""
    rec = _Declared(0.5, (1, 2), np.array([1.0, 2.0]), [math.nan, 3.0], [("x", 1)])
    d = rec.to_dict()
    assert list(d) == ["T1", "codes", "series", "errors"]
    assert d["codes"] == [1, 2] and d["series"] == [1.0, 2.0]
    assert type(d["series"]) is list
    assert d["errors"] == [None, 3.0]


def test_every_non_finite_float_as_none_when_declared_for_all() -> None:
    d = record_dict(_Pair(math.nan, (1.0, 2.0)), none_for_nan=True)
    assert d == {"x": None, "y": (1.0, 2.0)}


def test_a_declared_key_order_comes_first() -> None:
    d = record_dict(_Pair(1.0, (2.0, 3.0)), order=("y",))
    assert list(d) == ["y", "x"]


def test_no_record_writes_its_own_to_dict() -> None:
    """One JSON conversion: no module but records/__init__.py defines a ``to_dict``."""
    import ast
    from pathlib import Path

    from conftest import repository_python_files

    root = Path(__file__).resolve().parents[1]
    skip = {".venv", ".git", "build", "dist", "tests"}
    found = []
    for path in repository_python_files(root, skip):
        rel = path.relative_to(root)
        if rel == Path("records/__init__.py"):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.name == "to_dict":
                found.append(f"{rel.as_posix()}:{node.lineno}")
    assert found == []


@dataclass
class _Part(Record):
    n: int
    bound: float
    series: np.ndarray


@dataclass
class _Whole(Record):
    part: _Part | None
    parts: dict
    x: float = 1.0
    note: str | None = None

    @property
    def grid(self) -> np.ndarray:
        return np.arange(3.0)

    def doubled(self) -> float:
        return 2 * self.x

    derived = ("grid",)
    json_from = {"n": "part.n", "twice": "doubled", "again": "part.bound", "optional": "note"}
    json_omit_none = ("optional",)
    json_omit = ("parts",)


def test_values_from_paths_aliases_optional_keys_and_types() -> None:
    """``json_from`` follows attribute paths (methods called, None along the way gives
    None), nested records convert by their own to_dict also inside containers, numpy
    arrays among derived values become lists, ints stay ints, ``json_omit_none`` drops an
    empty optional key and ``to_dict(omit=...)`` a key for one caller."""
    part = _Part(3, 0.5, np.array([1.0]))
    whole = _Whole(part, {"a": part})
    d = whole.to_dict()
    assert list(d) == ["part", "x", "note", "grid", "n", "twice", "again"]
    assert d["n"] == 3 and type(d["n"]) is int and d["twice"] == 2.0 and d["again"] == 0.5
    assert d["grid"] == [0.0, 1.0, 2.0] and type(d["grid"]) is list
    assert d["part"] == {"n": 3, "bound": 0.5, "series": part.series}
    assert whole.to_dict(omit=("grid",)).keys() == d.keys() - {"grid"}
    empty = _Whole(None, {}, note="kept").to_dict()
    assert empty["n"] is None and empty["again"] is None and empty["optional"] == "kept"
    nested = record_dict(_Whole(None, {"a": part}), omit=())
    assert nested["parts"] == {"a": part.to_dict()}
