"""Result records: one ``to_dict`` for every dataclass or NamedTuple that crosses a module.

A record's JSON form is its fields by name (a field holding a record by that record's
own ``to_dict``, other nested dataclasses and containers copied as
:func:`dataclasses.asdict` copies them) plus the derived values it names in
``derived`` (properties such as a margin's ``stable``). ``tasrobot.output.json_ready``
then makes the one strict JSON document every ``--json`` prints (non-finite floats as
``null``, numpy values as Python ones), so no record cleans its own values.

A record whose JSON form differs from its fields declares how, as class attributes
the one conversion reads (never a special case per caller):

* ``json_omit``: fields left out (internal arrays, logs);
* ``json_rename``: field name -> JSON key (the thesis' ``T1`` for ``t1_s``);
* ``json_lists``: fields given as plain lists (tuples, numpy arrays);
* ``json_none_for_nan``: fields or derived values (or ``True`` for all) whose non-finite
  floats, also inside lists, are ``None`` already in ``to_dict()``;
* ``json_order``: the JSON keys to put first, in this order (a published key order that
  is not the field order); the others follow in field order.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, is_dataclass
from types import MappingProxyType
from typing import Any, ClassVar

__all__ = ["Record", "record_dict"]

_NO_RENAME: Mapping[str, str] = MappingProxyType({})


def _none_for_nan(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, list):
        return [_none_for_nan(v) for v in value]
    return value


def _as_list(value: Any) -> Any:
    return value.tolist() if hasattr(value, "tolist") else list(value)


def record_dict(
    record: Any,
    derived: tuple[str, ...] = (),
    *,
    omit: tuple[str, ...] = (),
    rename: Mapping[str, str] = _NO_RENAME,
    lists: tuple[str, ...] = (),
    none_for_nan: bool | tuple[str, ...] = (),
    order: tuple[str, ...] = (),
) -> dict[str, Any]:
    """The fields of a dataclass or NamedTuple ``record`` by name, then ``derived``.

    ``omit``, ``rename``, ``lists``, ``none_for_nan`` and ``order`` as the module doc
    describes.
    """
    if is_dataclass(record) and not isinstance(record, type):
        fields = asdict(record)
    elif hasattr(record, "_asdict"):
        fields = dict(record._asdict())
    else:
        raise TypeError(f"a record is a dataclass or NamedTuple, got {type(record).__name__}")
    out: dict[str, Any] = {}
    for name, value in fields.items():
        if name in omit:
            continue
        own = getattr(record, name)
        if hasattr(own, "to_dict") and not isinstance(own, type):
            value = own.to_dict()
        if name in lists:
            value = _as_list(value)
        if none_for_nan is True or (none_for_nan and name in none_for_nan):
            value = _none_for_nan(value)
        out[rename.get(name, name)] = value
    for name in derived:
        value = getattr(record, name)
        if none_for_nan is True or (none_for_nan and name in none_for_nan):
            value = _none_for_nan(value)
        out[name] = value
    if order:
        out = {**{key: out[key] for key in order}, **out}
    return out


class Record:
    """Mixin giving a dataclass or NamedTuple its JSON-ready ``to_dict`` (module doc)."""

    __slots__ = ()
    #: Properties added after the fields, in this order.
    derived: ClassVar[tuple[str, ...]] = ()
    #: Fields left out of the JSON form.
    json_omit: ClassVar[tuple[str, ...]] = ()
    #: Field name -> JSON key.
    json_rename: ClassVar[Mapping[str, str]] = _NO_RENAME
    #: Fields given as plain lists.
    json_lists: ClassVar[tuple[str, ...]] = ()
    #: Fields (``True``: all) whose non-finite floats become ``None``.
    json_none_for_nan: ClassVar[bool | tuple[str, ...]] = ()
    #: JSON keys first, in this order.
    json_order: ClassVar[tuple[str, ...]] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the fields by name, then the ``derived`` values."""
        cls = type(self)
        return record_dict(
            self,
            cls.derived,
            omit=cls.json_omit,
            rename=cls.json_rename,
            lists=cls.json_lists,
            none_for_nan=cls.json_none_for_nan,
            order=cls.json_order,
        )
