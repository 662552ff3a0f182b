"""The codes a data set may hold, from the compiled model (thesis §3.2, §7.2a, Table 5.4-1).

A recording or job holds, per data set, the three DC joint pot codes, the two wrist
stepper codes and the gripper pot code. Their ranges follow from the MJCF:

* body, shoulder, elbow: the pot spans ``pot_span_v`` (20 V) over the joint range, ±10 V
  about mid-range (Table 5.4-1), read by the 12-bit ADC, so the joint's range is the
  ADC's, codes -2048..2047 (a code outside it is a joint past its stop);
* pitch, roll: code ``c`` is ``c`` steps of ``wrist_step_rad`` above the lower stop
  (§7.2a), so ``0 .. floor(range / step)`` (242 and 450 for the shipped model);
* gripper: the gripper pot, 0 (closed) up to ``gripper_pot_span_v`` over the spool
  range, clipped by the ADC at 2047.

The readers (:mod:`controllers.trajectory.jobfile`) check every field against these.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

__all__ = ["CodeRanges", "code_ranges", "ModelCodes", "model_codes"]

ADC_MIN, ADC_MAX = -2048, 2047


class CodeRanges(NamedTuple):
    """Inclusive ``(low, high)`` code range of each data-set field."""

    body: tuple[int, int]
    shoulder: tuple[int, int]
    elbow: tuple[int, int]
    pitch: tuple[int, int]
    roll: tuple[int, int]
    gripper: tuple[int, int]

    def of(self, name: str) -> tuple[int, int]:
        """The range of field ``name`` (one of ``thesis.DATA_SET_FIELDS``)."""
        return getattr(self, name)

    def check(self, name: str, value: int) -> str | None:
        """``None`` if ``value`` is in range, else the problem in words."""
        lo, hi = self.of(name)
        if lo <= value <= hi:
            return None
        return f"{name} code {value} is outside the joint's range {lo}..{hi}"


@functools.lru_cache(maxsize=4)
def code_ranges(model_path: str | None = None) -> CodeRanges:
    """The code ranges of the arm in ``model_path`` (default: the project's scene)."""
    import mujoco

    from twin.mjcf.numerics import numeric_values
    from twin.mjcf.paths import scene_path

    m = mujoco.MjModel.from_xml_path(str(model_path or scene_path()))

    def numeric(name: str) -> float:
        return numeric_values(m, name)[0]

    def span(joint: str) -> float:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, joint)
        lo, hi = m.jnt_range[jid]
        return float(hi - lo)

    step = numeric("wrist_step_rad")
    wrist = {j: (0, int(math.floor(span(j) / step + 1e-9))) for j in ("pitch", "roll")}
    from twin.labmaster import CODES_PER_VOLT

    grip_hi = min(ADC_MAX, int(math.floor(numeric("gripper_pot_span_v") * CODES_PER_VOLT)))
    dc = (ADC_MIN, ADC_MAX)
    return CodeRanges(dc, dc, dc, wrist["pitch"], wrist["roll"], (0, grip_hi))


class ModelCodes(NamedTuple):
    """The codes the host programs of ch. 7 work in, from the compiled model (via ``Arm``).

    ``codes_per_deg``: pot (and DAC) codes per degree of body, shoulder, elbow (``pot_span_v``
    over the joint range, 204.8 codes per volt); ``reference_codes``: ALIGN's preset for
    pitch and roll, the wrist codes of the ``wrist_reference`` keyframe (§7.2a).
    """

    codes_per_deg: tuple[float, float, float]
    reference_codes: tuple[int, int]


@functools.lru_cache(maxsize=4)
def model_codes(model_path: str | None = None) -> ModelCodes:
    """The :class:`ModelCodes` of the arm in ``model_path`` (default: the project's scene)."""
    from twin.arm import Arm
    from twin.labmaster import CODES_PER_VOLT

    arm = Arm(model_path)
    per_deg = tuple(arm.pot_v_per_rad(i) * CODES_PER_VOLT * math.pi / 180.0 for i in range(3))
    return ModelCodes(per_deg, arm.wrist_reference_codes())
