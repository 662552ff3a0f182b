"""The twin's compiled modules, loaded and checked against their C sources (thesis §3.1 and
§7.1: the servo board's stretch, the door's host loops).

`twin._servo_loop` and `twin._host_loop` are built at install by ``setup.py``, each
carrying the SHA-256 of the source it was built from. :func:`load_checked` imports one
and refuses a missing build or one made from another source than the one beside it, with
one clear line naming the rebuild (not a silent fall-back to the slower Python);
:func:`reference_selected` reads the environment variable that selects a module's Python
reference instead.
"""

from __future__ import annotations

import hashlib
import importlib
import os
from pathlib import Path
from types import ModuleType

__all__ = ["REBUILD", "load_checked", "reference_selected"]

#: The command that rebuilds the compiled modules.
REBUILD = "rebuild it with `make .venv/.installed` (or `pip install -e .`)"


def reference_selected(variable: str) -> bool:
    """Whether the environment variable ``variable`` selects the Python reference.

    Parameters
    ----------
    variable
        The variable's name (``TASROBOT_SERVO``, ``TASROBOT_GO``).

    Returns
    -------
    bool
        True when it is ``python`` (any case, blanks around ignored).
    """
    return os.environ.get(variable, "").strip().lower() == "python"


def load_checked(name: str, source: Path, error: type[Exception]) -> ModuleType:
    """The built module ``name``, checked against ``source``.

    Parameters
    ----------
    name
        The module (``twin._servo_loop``).
    source
        The C file it is built from; a build whose ``SOURCE_SHA256`` differs from the
        file's is refused (a missing file is not checked).
    error
        The exception raised, with one line naming :data:`REBUILD`.

    Returns
    -------
    module
        The module.
    """
    try:
        module = importlib.import_module(name)
    except ImportError as failure:
        raise error(f"{name} is not built ({failure}): {REBUILD}") from None
    if source.is_file():
        digest = hashlib.sha256(source.read_bytes()).hexdigest()
        if digest != module.SOURCE_SHA256:
            raise error(
                f"{name} ({module.__file__}) was built from another {source} than the one "
                f"there: {REBUILD}"
            )
    return module
