"""Tasrobot Twin: the MuJoCo arm, its controller unit, the Lab Master and the host's door.

``Twin`` (the whole twin, :mod:`twin.system`), ``Host`` (the host I/O routines,
:mod:`twin.host`) and ``Arm`` (the physical twin, :mod:`twin.arm`) are imported lazily so
that ``import twin`` stays cheap and a board module can be used on its own.
"""

from __future__ import annotations

__all__ = ["Twin", "Host", "Arm"]

_WHERE = {"Twin": "twin.system", "Host": "twin.host", "Arm": "twin.arm"}


def __getattr__(name: str):
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'twin' has no attribute {name!r}")
