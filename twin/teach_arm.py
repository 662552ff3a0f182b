"""The teach arm: five pots and the GRIP/MEM micro-switches (thesis §2.4, App. B LEARN/SELFADJ).

Ports
-----
Inputs (set from outside, e.g. by a scripted operator): the teach arm's pose, five joint
angles in the manipulator's joint coordinates (rad: body, shoulder, elbow, pitch, roll),
and the two switch states. Outputs: five pot voltages (Lab Master ADC channels 0-4) and
the switch levels (8255 port A bits 0 and 1, 1 = pressed: LEARN opens the gripper while
GRIP reads 1).

Calibration
-----------
Body, shoulder and elbow pots have the manipulator's scale, 20 V over the joint range
and ±10 V about mid-range (Table 5.4-1), so a teach-arm code sent unchanged by ARMOUT
(LEARN) commands the manipulator to the same angle. The wrist pots follow the listings'
conversions to step codes of eqs 7.2b-1/7.2b-2 as LEARN and SELFADJ compute them
(``thesis.EQ_7_2B_1_PITCH``, ``thesis.EQ_7_2B_2_ROLL``): a pot reads
``(k·steps - offset)/204.8`` V where ``steps`` counts wrist steps from the wrist's code-0
angle, which the twin passes in (the ALIGN reference pose less 100 pitch or 150 roll steps).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import thesis
from twin.labmaster import CODES_PER_VOLT

__all__ = [
    "PITCH_CODES_PER_STEP",
    "PITCH_OFFSET_CODES",
    "ROLL_CODES_PER_STEP",
    "ROLL_OFFSET_CODES",
    "TeachArm",
]

PITCH_CODES_PER_STEP = thesis.EQ_7_2B_1_PITCH.codes_per_step
PITCH_OFFSET_CODES = thesis.EQ_7_2B_1_PITCH.offset_codes
ROLL_CODES_PER_STEP = thesis.EQ_7_2B_2_ROLL.codes_per_step
ROLL_OFFSET_CODES = thesis.EQ_7_2B_2_ROLL.offset_codes


class TeachArm:
    """The operator's teach arm.

    Parameters
    ----------
    joint_ranges_rad
        ``(low, high)`` of body, shoulder and elbow (rad), the manipulator's ranges.
    wrist_code0_rad
        Pitch and roll angles (rad) at wrist code 0.
    step_rad
        The wrist's angle per step code, rad (the manipulator's, from its model).
    pot_span_v
        Voltage each DC pot spans over its range, V (the manipulator's pots: §2.4).
    reference_codes
        The ALIGN reference pose's wrist codes (pitch, roll).
    pose_rad
        Initial pose (5 angles, rad); defaults to mid-range DC joints and the wrist at
        ``reference_codes``.
    """

    def __init__(
        self,
        joint_ranges_rad: Sequence[tuple[float, float]],
        wrist_code0_rad: tuple[float, float],
        *,
        step_rad: float,
        pot_span_v: float,
        reference_codes: tuple[int, int],
        pose_rad: Sequence[float] | None = None,
    ):
        if not (step_rad > 0 and pot_span_v > 0):
            raise ValueError(f"step_rad and pot_span_v must be > 0, got {step_rad}, {pot_span_v}")
        self.step_rad = float(step_rad)
        if len(joint_ranges_rad) != 3:
            raise ValueError("joint_ranges_rad must give 3 (low, high) pairs")
        self._mid = []
        self._v_per_rad = []
        for lo, hi in joint_ranges_rad:
            if not hi > lo:
                raise ValueError(f"joint range must have high > low, got ({lo}, {hi})")
            self._mid.append(0.5 * (lo + hi))
            self._v_per_rad.append(pot_span_v / (hi - lo))
        self.ranges_rad = [tuple(map(float, r)) for r in joint_ranges_rad]
        self.wrist_code0_rad = (float(wrist_code0_rad[0]), float(wrist_code0_rad[1]))
        self.grip = False
        self.mem = False
        if pose_rad is None:
            pose_rad = [
                *self._mid,
                self.wrist_code0_rad[0] + reference_codes[0] * self.step_rad,
                self.wrist_code0_rad[1] + reference_codes[1] * self.step_rad,
            ]
        self.set_pose(pose_rad)

    def set_pose(self, pose_rad: Sequence[float]) -> None:
        """Move the teach arm.

        Parameters
        ----------
        pose_rad
            Five angles (rad): body, shoulder, elbow, pitch, roll.
        """
        pose = [float(x) for x in pose_rad]
        if len(pose) != 5 or not all(math.isfinite(x) for x in pose):
            raise ValueError(f"pose_rad must be 5 finite angles (rad), got {pose_rad!r}")
        for i, (lo, hi) in enumerate(self.ranges_rad):
            if not lo - 1e-9 <= pose[i] <= hi + 1e-9:
                raise ValueError(
                    f"pose_rad[{i}] must be within the joint range {lo:.4f}..{hi:.4f} rad, "
                    f"got {pose[i]:.4f}"
                )
        self.pose_rad = pose

    def set_switches(self, grip: bool | None = None, mem: bool | None = None) -> None:
        """Press (True) or release (False) GRIP and/or MEM.

        Parameters
        ----------
        grip, mem
            The switches' new states; None leaves a switch as it is.
        """
        if grip is not None:
            self.grip = bool(grip)
        if mem is not None:
            self.mem = bool(mem)

    def pot_voltage(self, i: int) -> float:
        """A pot's voltage.

        Parameters
        ----------
        i
            Pot 0 body .. 4 roll.

        Returns
        -------
        float
            Volts.
        """
        if 0 <= i <= 2:
            return (self.pose_rad[i] - self._mid[i]) * self._v_per_rad[i]
        if i == 3:
            steps = (self.pose_rad[3] - self.wrist_code0_rad[0]) / self.step_rad
            return (PITCH_CODES_PER_STEP * steps - PITCH_OFFSET_CODES) / CODES_PER_VOLT
        if i == 4:
            steps = (self.pose_rad[4] - self.wrist_code0_rad[1]) / self.step_rad
            return (ROLL_CODES_PER_STEP * steps - ROLL_OFFSET_CODES) / CODES_PER_VOLT
        raise ValueError(f"pot index must be 0..4 (body, shoulder, elbow, pitch, roll), got {i}")

    def switch_bits(self) -> int:
        """The switches' levels on port A.

        Returns
        -------
        int
            Bit 0 GRIP, bit 1 MEM (1 = pressed).
        """
        return (1 if self.grip else 0) | (2 if self.mem else 0)
