"""SELFADJ (§7.1e, App. B): close the gripper, then bring the arm to a set of codes."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from controllers.trajectory.programs.common import _nint, _sample, gripper_close, wrist_codes
from controllers.trajectory.spline import SMOOTH_LIMITS, Limits, plan_section
from records import Record

__all__ = ["SelfAdjResult", "selfadj"]


@dataclass
class SelfAdjResult(Record):
    """What SELFADJ did."""

    start: list[int]
    target: list[int]
    closed_gripper: bool
    moved: bool
    duration_s: float
    n_commands: int


def selfadj(
    host,
    target: Sequence[int],
    *,
    limits: Limits = SMOOTH_LIMITS,
    timeout_s: float = 20.0,
    on_command: Callable[[float, list[int]], None] | None = None,
) -> SelfAdjResult:
    """SELFADJ(F2): bring the arm to ``target`` (body, shoulder, elbow, pitch, roll codes).

    The gripper is closed before any motion. ``on_command(t, codes)`` sees every POSITN.
    """
    f2 = [int(v) for v in target]
    if len(f2) != 5:
        raise ValueError(f"target must hold 5 codes (body..roll), got {len(f2)}")
    f1 = _sample(host, [6, 7, 8, 3, 4, 5])
    closed = False
    if f1[5] != 0:
        gripper_close(host, timeout_s)
        closed = True
    p1, r1 = wrist_codes(f1[3], f1[4])
    t_start = host.now
    if f1[:3] == f2[:3]:
        host.wrist(f2[3:5])
        return SelfAdjResult(f1[:3] + [p1, r1], f2, closed, False, 0.0, 0)
    plan = plan_section([f1[:3], f2[:3]], [[p1, r1], f2[3:5]], limits=limits, wrist_mode="A")
    coef = plan.real_time_coef()[0] * 1000.0 ** -np.arange(6.0)  # t in ms
    b1, b4, b5, b6 = coef[:, 0], coef[:, 3], coef[:, 4], coef[:, 5]
    tout = plan.duration_s * 1000.0
    host.wrist(f2[3:5])
    host.timst(0)
    n = 0
    while True:
        t = host.timrr(0)
        if t > tout:
            break
        t3 = t**3
        cmd = [_nint(b1[j] + b4[j] * t3 + b5[j] * t3 * t + b6[j] * t3 * t * t) for j in range(3)]
        host.positn(cmd)
        n += 1
        if on_command is not None:
            on_command(host.now, cmd)
    host.positn(f2[:3])
    if on_command is not None:
        on_command(host.now, f2[:3])
    return SelfAdjResult(f1[:3] + [p1, r1], f2, closed, True, host.now - t_start, n + 1)
