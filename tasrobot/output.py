"""What every ``tasrobot`` command prints with ``--json``: one strict JSON document.

JSON has no ``inf`` or ``nan``: they become ``null``. numpy scalars and arrays become
plain numbers and lists, tuples become lists, so a result's ``to_dict()`` can go
straight out.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any, TextIO

__all__ = ["json_ready", "print_json", "progress_enabled"]


def json_ready(obj: Any) -> Any:
    """``obj`` with non-finite floats as ``None`` and numpy values as Python ones."""
    if type(obj).__module__ == "numpy":  # numpy is only imported when numpy values come in
        import numpy as np

        if isinstance(obj, np.ndarray):
            return json_ready(obj.tolist())
        if isinstance(obj, np.generic):
            obj = obj.item()
    if isinstance(obj, dict):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_ready(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def print_json(obj: Any, stream: TextIO | None = None) -> None:
    """Print ``obj`` as one indented, strict JSON document on stdout."""
    text = json.dumps(json_ready(obj), indent=2, allow_nan=False)
    (stream or sys.stdout).write(text + "\n")


def progress_enabled(args) -> bool:
    """Show a progress bar unless ``--json`` output goes somewhere other than a person.

    The bar is on stderr, so it never mixes with the JSON on stdout; it is hidden with
    ``--json`` only when stderr is not a terminal (a script capturing both).
    """
    return not getattr(args, "json", False) or sys.stderr.isatty()
