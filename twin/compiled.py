"""The twin's compiled modules: the one check of a build against its source (thesis §3.1
and ch. 5 for the servo loop, §4.2 and §4.7 for the grey-box's joint plant, §7.2 for
the host loops).

`setup.py` builds each C source beside it into a module that carries the source's SHA-256;
`checked_module` imports one and refuses a missing build or one made from another source
(one line naming the rebuild, never a quiet fall-back to the slower reference), and
`environment_selects` reads the environment switch that picks a reference path instead
(`twin.servo_loop`, docs/decisions.md#compiled-servo; `twin.joint_plant`,
docs/decisions.md#greybox-compiled-plant; `twin.host_loop`,
docs/decisions.md#compiled-host-loop).
"""

from __future__ import annotations

import hashlib
import importlib
import os
from pathlib import Path
from types import ModuleType

__all__ = ["REBUILD", "checked_module", "environment_selects"]

#: How to rebuild the compiled modules.
REBUILD = "rebuild it with `make .venv/.installed` (or `pip install -e .`)"


def environment_selects(variable: str, value: str) -> bool:
    """Whether the environment variable ``variable`` is ``value`` (case and surrounding
    blanks ignored).

    Parameters
    ----------
    variable
        The variable's name.
    value
        The value that selects (lower case).

    Returns
    -------
    bool
        True when the variable holds ``value``.
    """
    return os.environ.get(variable, "").strip().lower() == value


def checked_module(name: str, source: Path, error: type[Exception]) -> ModuleType:
    """The built module ``name``, checked against the C ``source`` it is built from.

    Parameters
    ----------
    name
        The module (``twin._servo_loop``, ``twin._joint_plant``).
    source
        Its C source; a source that is not there (an installed copy) is not checked.
    error
        The exception raised, with one line naming the module and the rebuild.

    Returns
    -------
    module
        The module (its ``SOURCE_SHA256`` that of ``source``).

    Raises
    ------
    Exception
        ``error``: the module is not built, or was built from another source.
    """
    try:
        module = importlib.import_module(name)
    except ImportError as exc:
        raise error(f"{name} is not built ({exc}): {REBUILD}") from None
    if source.is_file() and hashlib.sha256(source.read_bytes()).hexdigest() != getattr(
        module, "SOURCE_SHA256", None
    ):
        raise error(
            f"{name} ({module.__file__}) was built from another {source} than the one "
            f"there: {REBUILD}"
        )
    return module
