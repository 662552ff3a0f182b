"""Amplifier gain selection for a steady-state error tolerance (thesis §5.3, §5.4, Table 5.5-1).

Steady-state errors in degrees at amplifier gain A, with Kb the feedback constant (V/deg):

    ε1 = |Vd| / (A Kb)     disturbance voltage                  (5.3-1)
    ε2 = D / (A Kb)        dead-space voltage                   (5.4-1)
    ε  = ε1 + ε2           total maximum error                  (§5.5, Table 5.5-1)

The worst disturbance of the two step directions of Table 5.3-1 is used, which reproduces
§5.3's minimum gains 13 and 10 and Table 5.5-1's 0.19° columns. Minimum gains are rounded
*up* to the next integer (a smaller gain would exceed the tolerance).

Where the thesis's printed numbers differ from the computation, :class:`GainReport` carries
both: Table 5.4-1's printed Kb for the body is not 20/270 (docs/thesis-errata.md#kb-body) and its
minimum gains 18 for shoulder and elbow should read 36 (docs/thesis-errata.md#min-gain-36).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controllers.compensation.plants import (
    JointData,
    thesis_table_5_4_1_min_gain,
    thesis_table_5_5_1,
)
from records import Record

__all__ = [
    "GainReport",
    "deadspace_error_deg",
    "disturbance_error_deg",
    "minimum_gain",
    "gain_report",
]


def _check_gain(gain: float) -> None:
    if not (gain > 0 and math.isfinite(gain)):
        raise ValueError(f"gain must be a finite number > 0, got {gain}")


def deadspace_error_deg(joint: JointData, gain: float) -> float:
    """ε2 = D/(A Kb), eq 5.4-1."""
    _check_gain(gain)
    return joint.deadspace_v / (gain * joint.kb_v_per_deg)


def disturbance_error_deg(joint: JointData, gain: float) -> float:
    """ε1 = max|Vd|/(A Kb), eq 5.3-1 (worst of the two step directions)."""
    _check_gain(gain)
    vd = max(abs(joint.vd_pos_v), abs(joint.vd_neg_v))
    return vd / (gain * joint.kb_v_per_deg)


def minimum_gain(
    joint: JointData,
    tolerance_deg: float = 1.0,
    *,
    deadspace: bool = True,
    disturbance: bool = True,
) -> float:
    """Smallest integer gain keeping the chosen error terms within ``tolerance_deg``.

    ``deadspace`` only: Table 5.4-1's column; ``disturbance`` only: §5.3's 13 / 10; both:
    the gain for the total error of Table 5.5-1.
    """
    if not (tolerance_deg > 0 and math.isfinite(tolerance_deg)):
        raise ValueError(f"tolerance_deg must be a finite number > 0, got {tolerance_deg}")
    if not (deadspace or disturbance):
        raise ValueError("at least one of deadspace, disturbance must be True")
    volts = 0.0
    if deadspace:
        volts += joint.deadspace_v
    if disturbance:
        volts += max(abs(joint.vd_pos_v), abs(joint.vd_neg_v))
    exact = volts / (joint.kb_v_per_deg * tolerance_deg)
    # round up, tolerant of floating-point noise just above an integer
    return float(math.ceil(exact - 1e-9))


@dataclass(frozen=True)
class Difference(Record):
    """A figure computed and as the thesis prints it."""

    computed: float
    thesis: float


@dataclass(frozen=True)
class GainReport(Record):
    """Gain selection for one joint; ``thesis_*`` fields are the thesis's printed values."""

    joint: str
    tolerance_deg: float
    kb_v_per_deg: float
    thesis_kb_v_per_deg: float
    min_gain_deadspace: float
    thesis_min_gain_deadspace: float
    min_gain_disturbance: float
    min_gain_total: float
    gain: float
    deadspace_error_deg: float
    disturbance_error_deg: float
    total_error_deg: float
    thesis_deadspace_error_deg: float
    thesis_disturbance_error_deg: float
    thesis_total_error_deg: float
    within_tolerance: bool

    def differences(self) -> dict[str, tuple[float, float]]:
        """Fields where computed and printed differ by more than printing precision."""
        pairs = {
            "kb_v_per_deg": (self.kb_v_per_deg, self.thesis_kb_v_per_deg, 5e-5),
            "min_gain_deadspace": (self.min_gain_deadspace, self.thesis_min_gain_deadspace, 0.5),
            "deadspace_error_deg": (
                self.deadspace_error_deg,
                self.thesis_deadspace_error_deg,
                5e-3,
            ),
            "disturbance_error_deg": (
                self.disturbance_error_deg,
                self.thesis_disturbance_error_deg,
                5e-3,
            ),
            "total_error_deg": (self.total_error_deg, self.thesis_total_error_deg, 1e-2),
        }
        return {k: (c, t) for k, (c, t, tol) in pairs.items() if abs(c - t) > tol}

    @property
    def differences_block(self) -> dict[str, Difference]:
        """:meth:`differences` as records (the JSON's ``differences``)."""
        return {k: Difference(c, t) for k, (c, t) in self.differences().items()}

    derived = ("differences_block",)
    json_rename = {"differences_block": "differences"}


def gain_report(
    joint: JointData, gain: float | None = None, tolerance_deg: float = 1.0
) -> GainReport:
    """Errors at ``gain`` (default the joint's, Table 5.5-1) and the minimum gains, beside the
    thesis's printed values (Tables 5.4-1, 5.5-1)."""
    a = joint.gain if gain is None else float(gain)
    _check_gain(a)
    e1 = disturbance_error_deg(joint, a)
    e2 = deadspace_error_deg(joint, a)
    t551 = thesis_table_5_5_1()[joint.name]
    return GainReport(
        joint=joint.name,
        tolerance_deg=tolerance_deg,
        kb_v_per_deg=joint.kb_v_per_deg,
        thesis_kb_v_per_deg=joint.kb_printed_v_per_deg,
        min_gain_deadspace=minimum_gain(joint, tolerance_deg, disturbance=False),
        thesis_min_gain_deadspace=thesis_table_5_4_1_min_gain()[joint.name],
        min_gain_disturbance=(
            minimum_gain(joint, tolerance_deg, deadspace=False)
            if max(abs(joint.vd_pos_v), abs(joint.vd_neg_v)) > 0
            else 0.0
        ),
        min_gain_total=minimum_gain(joint, tolerance_deg),
        gain=a,
        deadspace_error_deg=e2,
        disturbance_error_deg=e1,
        total_error_deg=e1 + e2,
        thesis_deadspace_error_deg=t551["deadspace_error_deg"],
        thesis_disturbance_error_deg=t551["disturbance_error_deg"],
        thesis_total_error_deg=t551["total_error_deg"],
        within_tolerance=(e1 + e2) <= tolerance_deg,
    )
