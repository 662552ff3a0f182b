"""Where the project's MJCF lives (the ``models/`` folder at the top of the tree).

The models are data, not code, so they stay in ``models/`` as the layout of README.md has it;
the package is installed in editable mode by ``make``, and ``TASROBOT_MODELS`` may point
elsewhere (for instance at a copy of the folder beside a wheel install).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

__all__ = ["models_dir", "scene_path", "arm_path", "model_files"]


def models_dir() -> Path:
    """Return the folder holding ``tasrobot0.xml`` and ``scene.xml``."""
    env = os.environ.get("TASROBOT_MODELS")
    if env:
        path = Path(env)
    else:
        path = Path(__file__).resolve().parents[2] / "models"
    if not (path / "tasrobot0.xml").is_file():
        raise FileNotFoundError(
            f"no tasrobot0.xml in {path}; set TASROBOT_MODELS to the models/ folder"
        )
    return path


def scene_path() -> Path:
    """The scene (floor, light, camera) that includes the arm."""
    return models_dir() / "scene.xml"


def arm_path() -> Path:
    """The arm alone."""
    return models_dir() / "tasrobot0.xml"


def model_files(path: str | os.PathLike, _seen: set[Path] | None = None) -> list[Path]:
    """An MJCF file and every file its ``<include file=...>`` elements read, recursively.

    A writer refuses to write onto any of them (:func:`files.claim`'s ``reads``). An
    include is looked up beside the file that includes it (the project's scenes include
    from their own folder). A file that cannot be parsed lists only itself (the model's
    own reader names its error).

    Parameters
    ----------
    path : str or PathLike
        The MJCF file (a scene or an arm).

    Returns
    -------
    list of Path
        The file first, then the included files.
    """
    main = Path(path)
    seen = _seen if _seen is not None else set()
    out = [main]
    seen.add(main.absolute())
    if not main.is_file():  # a FIFO or a device is never read (it could block or be endless)
        return out
    try:
        root = ET.parse(main).getroot()
    except (OSError, ET.ParseError):
        return out
    for inc in root.iter("include"):
        name = inc.get("file")
        if not name:
            continue
        child = main.parent / name
        if child.absolute() not in seen and child.exists():  # a FIFO is listed, never read
            out += model_files(child, seen)
    return out
