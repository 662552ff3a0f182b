"""Result records: one ``to_dict`` for every dataclass or NamedTuple that crosses a module.

A record's JSON form is its fields by name (nested records and containers copied as
:func:`dataclasses.asdict` copies them) plus the derived values it names in
``derived`` (properties such as a margin's ``stable``). ``tasrobot.output.json_ready``
then makes the one strict JSON document every ``--json`` prints (non-finite floats as
``null``, numpy values as Python ones), so no record cleans its own values.
"""

from __future__ import annotations

from dataclasses import asdict, is_dataclass
from typing import Any, ClassVar

__all__ = ["Record", "record_dict"]


def record_dict(record: Any, derived: tuple[str, ...] = ()) -> dict[str, Any]:
    """The fields of a dataclass or NamedTuple ``record`` by name, then ``derived``."""
    if is_dataclass(record) and not isinstance(record, type):
        out = asdict(record)
    elif hasattr(record, "_asdict"):
        out = dict(record._asdict())
    else:
        raise TypeError(f"a record is a dataclass or NamedTuple, got {type(record).__name__}")
    for name in derived:
        out[name] = getattr(record, name)
    return out


class Record:
    """Mixin giving a dataclass or NamedTuple its JSON-ready ``to_dict`` (module doc)."""

    __slots__ = ()
    #: Properties added after the fields, in this order.
    derived: ClassVar[tuple[str, ...]] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the fields by name, then the ``derived`` values."""
        return record_dict(self, type(self).derived)
