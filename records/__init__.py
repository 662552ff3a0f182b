"""Result records: one ``to_dict`` for every dataclass that crosses a module.

A record's JSON form is its fields by name (a field holding a record by that record's
own ``to_dict``, also inside lists, tuples and dicts; other nested dataclasses as
:func:`dataclasses.asdict` copies them; every other value copied) plus the derived
values it names in ``derived`` (properties such as a margin's ``stable``).
``tasrobot.output.json_ready`` then makes the one strict JSON document every ``--json``
prints (non-finite floats as ``null``, numpy values as Python ones), so no record cleans
its own values. Values keep their type: an ``int`` field stays an ``int``, a ``float``
a ``float`` (a record whose JSON needs another type converts the field when it is made).

A record whose JSON form differs from its fields declares how, as class attributes
the one conversion reads (never a special case per caller):

* ``json_omit``: fields left out (internal arrays, logs);
* ``json_rename``: field or derived name -> JSON key (the thesis' ``T1`` for ``t1_s``);
* ``json_lists``: fields given as plain lists (tuples, numpy arrays);
* ``json_from``: JSON keys, after the fields and ``derived``, whose values come from a
  dotted path of attributes (``"record.samples"``: the ``samples`` of the ``record``
  field; a method on the path is called without arguments; a ``None`` on the way gives
  ``None``). It gives a value computed elsewhere, a nested block (a record or a dict of
  records), or one field under a second key;
* ``json_omit_none``: keys left out when their value is ``None`` (an optional block);
* ``json_none_for_nan``: fields or derived values (or ``True`` for all) whose non-finite
  floats, also inside lists, are ``None`` already in ``to_dict()``;
* ``json_order``: the JSON keys to put first, in this order (a published key order that
  is not the field order); the others follow in field order.

Derived values and ``json_from`` values are converted as fields are, and numpy arrays
among them become lists. ``to_dict(omit=...)`` leaves further keys out for one caller's
summary (the step test without its time series).
"""

from __future__ import annotations

import copy
import inspect
import math
from collections.abc import Mapping
from dataclasses import asdict, fields, is_dataclass
from types import MappingProxyType
from typing import Any, ClassVar

__all__ = ["Record", "record_dict"]

_NO_RENAME: Mapping[str, str] = MappingProxyType({})
#: The keywords of `record_dict` a `Record` sets by a class attribute ``json_<keyword>``
#: (``sources`` by ``json_from``).
_SETTINGS = ("omit", "rename", "lists", "none_for_nan", "order", "omit_none")


def _none_for_nan(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, list):
        return [_none_for_nan(v) for v in value]
    return value


def _as_list(value: Any) -> Any:
    return value.tolist() if hasattr(value, "tolist") else list(value)


def _converted(value: Any) -> Any:
    """A field's JSON-ready copy: records by their ``to_dict``, containers element-wise."""
    if hasattr(value, "to_dict") and not isinstance(value, type):
        return value.to_dict()
    if is_dataclass(value) and not isinstance(value, type):
        return asdict(value)
    if isinstance(value, dict):
        return {k: _converted(v) for k, v in value.items()}
    if isinstance(value, tuple) and hasattr(value, "_fields"):
        return type(value)(*[_converted(v) for v in value])
    if isinstance(value, list | tuple):
        return type(value)(_converted(v) for v in value)
    return copy.deepcopy(value)


def _derived_value(value: Any) -> Any:
    """A derived value's JSON-ready form: as a field's, with numpy arrays as lists."""
    if type(value).__module__ == "numpy" and hasattr(value, "tolist") and value.ndim > 0:
        return value.tolist()
    if isinstance(value, dict):
        return {k: _derived_value(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_derived_value(v) for v in value]
    return _converted(value)


def _follow(record: Any, path: str) -> Any:
    """The value at the dotted attribute ``path`` of ``record`` (methods called)."""
    value = record
    for name in path.split("."):
        if value is None:
            return None
        value = getattr(value, name)
        if inspect.ismethod(value):
            value = value()
    return value


def _field_names(record: Any) -> tuple[str, ...]:
    if is_dataclass(record) and not isinstance(record, type):
        return tuple(f.name for f in fields(record))
    if hasattr(record, "_asdict"):
        return tuple(record._fields)
    raise TypeError(f"a record is a dataclass or NamedTuple, got {type(record).__name__}")


def record_dict(
    record: Any,
    derived: tuple[str, ...] = (),
    *,
    omit: tuple[str, ...] = (),
    rename: Mapping[str, str] = _NO_RENAME,
    lists: tuple[str, ...] = (),
    none_for_nan: bool | tuple[str, ...] = (),
    order: tuple[str, ...] = (),
    sources: Mapping[str, str] = _NO_RENAME,
    omit_none: tuple[str, ...] = (),
) -> dict[str, Any]:
    """The fields of a dataclass or NamedTuple ``record`` by name, then ``derived``, then
    the ``sources`` (``json_from``) keys.

    ``omit``, ``rename``, ``lists``, ``none_for_nan``, ``order`` and ``omit_none`` as the
    module doc describes.
    """

    def nan_free(name: str, value: Any) -> Any:
        if none_for_nan is True or (none_for_nan and name in none_for_nan):
            return _none_for_nan(value)
        return value

    out: dict[str, Any] = {}
    for name in _field_names(record):
        if name in omit:
            continue
        value = _converted(getattr(record, name))
        if name in lists:
            value = _as_list(value)
        out[rename.get(name, name)] = nan_free(name, value)
    for name in derived:
        out[rename.get(name, name)] = nan_free(name, _derived_value(getattr(record, name)))
    for key, path in sources.items():
        out[key] = nan_free(key, _derived_value(_follow(record, path)))
    for key in omit_none:
        if out.get(key, 0) is None:
            del out[key]
    if order:
        out = {**{key: out[key] for key in order if key in out}, **out}
    return out


class Record:
    """Mixin giving a dataclass its JSON-ready ``to_dict`` (module doc)."""

    __slots__ = ()
    #: Properties added after the fields, in this order.
    derived: ClassVar[tuple[str, ...]] = ()
    #: Fields left out of the JSON form.
    json_omit: ClassVar[tuple[str, ...]] = ()
    #: Field or derived name -> JSON key.
    json_rename: ClassVar[Mapping[str, str]] = _NO_RENAME
    #: Fields given as plain lists.
    json_lists: ClassVar[tuple[str, ...]] = ()
    #: JSON key -> dotted attribute path of its value, after the fields and ``derived``.
    json_from: ClassVar[Mapping[str, str]] = _NO_RENAME
    #: Keys left out when their value is ``None``.
    json_omit_none: ClassVar[tuple[str, ...]] = ()
    #: Fields (``True``: all) whose non-finite floats become ``None``.
    json_none_for_nan: ClassVar[bool | tuple[str, ...]] = ()
    #: JSON keys first, in this order.
    json_order: ClassVar[tuple[str, ...]] = ()

    def to_dict(self, *, omit: tuple[str, ...] = ()) -> dict[str, Any]:
        """JSON-ready form: the fields by name, then the ``derived`` and ``json_from``
        values; ``omit`` leaves these keys out too."""
        cls = type(self)
        settings = {name: getattr(cls, f"json_{name}") for name in _SETTINGS}
        out = record_dict(self, cls.derived, sources=cls.json_from, **settings)
        for key in omit:
            out.pop(key, None)
        return out
