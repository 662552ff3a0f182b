"""Where the project's MJCF lives (the ``models/`` folder at the top of the tree).

The models are data, not code, so they stay in ``models/`` as the layout of README.md has it;
the package is installed in editable mode by ``make``, and ``TASROBOT_MODELS`` may point
elsewhere (for instance at a copy of the folder beside a wheel install).
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["models_dir", "scene_path", "arm_path"]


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
