"""A scripted exercise of the whole twin through the host's door (thesis §5.5, §3.2, §2.1c).

The first stage of ``tasrobot demo``: with the servo loops closed and the thesis's gains
and lag networks on the analog board, the host (only through :class:`twin.host.Host`)

1. sends a reference step to each DC joint in turn and brings it back (POSITN, §7.1c);
2. moves the wrist in pitch, then in roll, and back (WRIST; the digital board steps one
   rotation at a time, pitch first, §3.2);
3. opens the gripper to a pot target and closes it (GOPEN/GCLOSE of Appendix B);
4. opens it again, moves the elbow a little with the gripper open — the steel string's
   effective length changes with the arm's configuration, so the jaws move although the
   gripper motor does not (§2.1c) — brings the elbow back and closes the gripper.

The twin's trace records references, pot and armature voltages, register contents,
string tension and ``qpos`` for the 3D view.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

from controllers.trajectory.programs import gripper_close, gripper_open_to, settle
from records import Record
from thesis import DC_JOINTS
from twin.labmaster import CODES_PER_VOLT

__all__ = ["ExerciseResult", "StageEvent", "run_exercise"]


class StageEvent(NamedTuple):
    """The end of an exercise stage: host time (s) and the stage's label."""

    t_s: float
    label: str


@dataclass
class ExerciseResult(Record):
    """What the exercise did and what the twin reported.

    Attributes
    ----------
    events
        A :class:`StageEvent` for every stage, in order.
    jaw_opening_rad
        Jaw opening before and after the elbow move with the gripper open (rad).
    gripper_pot_codes
        Gripper pot code before and after that move (the motor did not turn).
    damaged
        Whether the twin reported string damage at any time.
    final_pot_codes
        Arm pot codes (body, shoulder, elbow) at the end.
    """

    events: list[StageEvent] = field(default_factory=list)
    jaw_opening_rad: tuple[float, float] = (0.0, 0.0)
    gripper_pot_codes: tuple[int, int] = (0, 0)
    damaged: bool = False
    final_pot_codes: tuple[int, int, int] = (0, 0, 0)


def run_exercise(
    twin,
    *,
    step_volts: tuple[float, float, float] = (3.0, 2.0, -2.0),
    wrist_steps: tuple[int, int] = (30, 25),
    gripper_open_code: int = 760,
    elbow_move_volts: float = 0.5,
    settle_s: float = 4.0,
    progress: Callable[[float], None] | None = None,
) -> ExerciseResult:
    """Run the exercise on ``twin`` through ``twin.host`` and return what happened.

    Parameters
    ----------
    twin
        A powered, aligned :class:`twin.system.Twin` at its home pose.
    step_volts
        Reference step (V) for body, shoulder and elbow, each |V| <= 9.99.
    wrist_steps
        Pitch and roll excursion (steps of 0.6°) from the ALIGN reference codes.
    gripper_open_code
        Gripper pot code (ADC channel 5) that GOPEN opens to, 1..2047.
    elbow_move_volts
        Elbow reference change (V) made with the gripper open; small, as the thesis's
        software allows only small moves with the gripper open.
    settle_s
        Longest wait for a joint to settle after each step (s).
    """
    _check_arguments(step_volts, gripper_open_code, elbow_move_volts)
    host = twin.host
    result = ExerciseResult()
    mark = _Marks(host, result.events, n_stages=9, progress=progress)
    host.stport()
    start = [host.adin(6), host.adin(7), host.adin(8)]
    host.positn(start)
    mark("servo loops closed at the present pose")
    _reference_steps(host, start, step_volts, settle_s, mark)
    _wrist_move(twin, wrist_steps, mark)
    _gripper_cycle(host, gripper_open_code, mark)
    before, after = _string_coupling(
        twin, start, gripper_open_code, elbow_move_volts, settle_s, mark
    )
    result.jaw_opening_rad = (before[0], after[0])
    result.gripper_pot_codes = (before[1], after[1])
    result.damaged = bool(twin.arm.damaged)
    result.final_pot_codes = (host.adin(6), host.adin(7), host.adin(8))
    return result


def _check_arguments(step_volts, gripper_open_code: int, elbow_move_volts: float) -> None:
    if not all(abs(v) <= 9.99 for v in step_volts):
        raise ValueError(f"step_volts must each be within ±9.99 V, got {step_volts}")
    if not 1 <= gripper_open_code <= 2047:
        raise ValueError(f"gripper_open_code must be in 1..2047, got {gripper_open_code}")
    if not abs(elbow_move_volts) <= 2.0:
        raise ValueError(f"elbow_move_volts must be within ±2 V, got {elbow_move_volts}")


class _Marks:
    """Each stage's end as an event (host time, label), and the fraction done."""

    def __init__(self, host, events: list, n_stages: int, progress):
        self.host, self.events, self.n_stages, self.progress = host, events, n_stages, progress

    def __call__(self, label: str) -> None:
        self.events.append(StageEvent(self.host.now, label))
        if self.progress is not None:
            self.progress(min(1.0, len(self.events) / self.n_stages))


def _reference_steps(host, start: list[int], step_volts, settle_s: float, mark) -> None:
    """A reference step on each DC joint in turn, and back (§5.5's servo loops)."""
    for j, name in enumerate(DC_JOINTS):
        goal = list(start)
        goal[j] = start[j] + round(step_volts[j] * CODES_PER_VOLT)
        host.positn(goal)
        mark(f"{name} step {step_volts[j]:+.1f} V")
        settle(host, goal, timeout_s=settle_s)
        host.positn(start)
        settle(host, start, timeout_s=settle_s)


def _wrist_move(twin, wrist_steps: tuple[int, int], mark) -> None:
    """Pitch and roll out from their present codes and back (WRIST, §7.2a)."""
    host = twin.host
    pitch0, roll0 = twin.wrist_codes_of(*twin.arm.joint_angles()[3:5])
    dp, dr = wrist_steps
    host.wrist([pitch0 + dp, roll0 + dr])
    mark(f"wrist to pitch {pitch0 + dp}, roll {roll0 + dr}")
    host.wait((abs(dp) + abs(dr) + 4) / twin.digital.frequency_hz)
    host.wrist([pitch0, roll0])
    host.wait((abs(dp) + abs(dr) + 4) / twin.digital.frequency_hz)
    mark("wrist back to its reference codes")


def _gripper_cycle(host, gripper_open_code: int, mark) -> None:
    gripper_open_to(host, gripper_open_code)
    mark("gripper open")
    host.wait(0.5)
    gripper_close(host)
    mark("gripper closed")


def _string_coupling(twin, start, gripper_open_code: int, elbow_v: float, settle_s, mark):
    """An elbow move with the gripper open (§2.1c): the steel string changes the jaw
    opening while the gripper motor stands still. Returns (opening rad, gripper pot code)
    before and after the move."""
    host = twin.host
    gripper_open_to(host, gripper_open_code)
    host.wait(0.5)
    before = (twin.arm.jaw_opening, host.adin(5))
    moved = list(start)
    moved[2] = start[2] + round(elbow_v * CODES_PER_VOLT)
    host.positn(moved)
    settle(host, moved, timeout_s=settle_s)
    after = (twin.arm.jaw_opening, host.adin(5))
    mark("elbow moved with the gripper open: the string changes the opening")
    host.positn(start)
    settle(host, start, timeout_s=settle_s)
    gripper_close(host)
    host.wait(0.5)
    return before, after
