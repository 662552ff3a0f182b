"""The MJCF's ``<custom><numeric>`` elements: the arm's named constants (§2.2, §3.3).

The model keeps the numbers the twin's boards and friction read beside the bodies they
belong to (pot spans, the wrist's step angle, each DC joint's tight spot, the drive
offsets); this is their one reader. What a value must be is the caller's to check.
"""

from __future__ import annotations

import mujoco

__all__ = ["numeric_values"]


def numeric_values(model: mujoco.MjModel, name: str) -> list[float] | None:
    """The values of ``<numeric name=...>`` in ``model``, or None if it has none."""
    nid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if nid < 0:
        return None
    adr, size = int(model.numeric_adr[nid]), int(model.numeric_size[nid])
    return [float(v) for v in model.numeric_data[adr : adr + size]]
