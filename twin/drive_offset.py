"""A constant drive-side torque on each DC joint: the twin's one direction asymmetry (§5.2, §4.7).

Table 5.2-2 measures every joint faster going negative (k from the −ve step over k from
the +ve step: 1.022 / 1.023 / 1.043), and eqs 4.7-1..3 print leaky integrator poles
(0.99995 / 0.99986 / 0.99907) beside the "significant drifts" of Fig. 4.7-2. Both are
what a constant torque on the joint does: it adds to a saturated drive in one direction
and takes from it in the other (slope± = k·(±Q± + V_o)), and it integrates under the
PRBS into a drift (docs/thesis-errata.md#drive-offset). Physical sources of that size (a
few tenths of a volt at the armature) are the wiring harness's spring torque over a
ramp, a brush-position offset of the motor, or the residual gravity of a fixture a few
degrees off vertical; the twin lumps them into one constant per joint.

The MJCF's ``<custom><numeric name="drive_offset_v" data="body shoulder elbow"/>`` gives
it as the armature voltage whose stall torque equals it (the equivalent-voltage
convention of §5.3's V_d): joint torque ``V_o · N · K / R`` from each ``dcmotor``'s gear N,
motor constant K and resistance R, positive towards positive joint angles. Absent, the
offsets are 0 and the twin is exactly the symmetric one it was. :class:`twin.arm.Arm`
writes the torques into ``qfrc_applied`` at every reset; they are part of MuJoCo's
integration state, so snapshots carry them.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco

from twin.mjcf.numerics import numeric_values

__all__ = ["NUMERIC", "DriveOffset", "drive_offsets", "MAX_OFFSET_V"]

#: Name of the MJCF numeric holding the three offsets (V at the armature).
NUMERIC = "drive_offset_v"
#: Largest magnitude accepted, V: beyond a volt it is no offset but a fault (the
#: thesis's dead-space is 4.6-8 V, Table 5.4-1).
MAX_OFFSET_V = 2.0


class DriveOffset(NamedTuple):
    """One joint's constant torque: its dof address, the offset (V) and the torque (N·m)."""

    dof_adr: int
    offset_v: float
    torque_nm: float


def _values(model: mujoco.MjModel, count: int) -> list[float]:
    values = numeric_values(model, NUMERIC)
    if values is None:
        return [0.0] * count
    if len(values) != count:
        raise ValueError(f"<numeric name='{NUMERIC}'> needs {count} values (body shoulder elbow)")
    for v in values:
        if not (math.isfinite(v) and abs(v) <= MAX_OFFSET_V):
            raise ValueError(f"{NUMERIC} values must be within ±{MAX_OFFSET_V} V, got {values}")
    return values


def drive_offsets(
    model: mujoco.MjModel, actuator_ids: list[int], dof_adrs: list[int]
) -> tuple[DriveOffset, ...]:
    """The DC joints' constant torques from the model's ``drive_offset_v`` (zeros if absent).

    Parameters
    ----------
    model
        The compiled arm model.
    actuator_ids
        The joints' ``dcmotor`` actuators, body, shoulder, elbow.
    dof_adrs
        Their dofs, in the same order.

    Returns
    -------
    tuple of DriveOffset
        One per joint: its dof, the offset (V) and the torque it gives (N·m).
    """
    values = _values(model, len(actuator_ids))
    out = []
    for aid, adr, v in zip(actuator_ids, dof_adrs, values, strict=True):
        r_ohm, k_nm_per_a = model.actuator_gainprm[aid, 0], model.actuator_gainprm[aid, 1]
        per_volt = float(model.actuator_gear[aid, 0] * k_nm_per_a / r_ohm)
        out.append(DriveOffset(int(adr), v, v * per_volt))
    return tuple(out)
