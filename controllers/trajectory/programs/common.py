"""What the host programs of ch. 7 share (App. B): set limits, wrist codes, GCLOSE/GOPEN.

The wrist pot conversion of eqs 7.2b-1/7.2b-2 (as LEARN and SELFADJ compute it), LEARN's
±1 dead-band, the gripper drives GCLOSE and GOPEN, the sampling of the pots through
ADSWST, and the settle wait GO can use at goal points (decision 8 of
:mod:`controllers.trajectory.programs`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import thesis
from twin.interface_board import LATCH_GRIPPER
from twin.mjcf.code_ranges import model_codes

__all__ = [
    "MAX_SETS",
    "WARN_SETS",
    "GRIP_OFF",
    "GRIP_OPEN",
    "GRIP_CLOSE",
    "GRIPPER_POT_CHANNEL",
    "wrist_codes",
    "WristDeadBand",
    "gripper_close",
    "gripper_open_to",
    "settle",
]

MAX_SETS = 50
WARN_SETS = 45
GRIP_OFF, GRIP_OPEN, GRIP_CLOSE = 0, 1, 2


def wrist_codes(pitch_pot: int, roll_pot: int) -> tuple[int, int]:
    """Teach-arm wrist pot codes to step codes (7.2b-1/2 as in LEARN/SELFADJ), clamped at 0."""
    pitch, roll = thesis.EQ_7_2B_1_PITCH, thesis.EQ_7_2B_2_ROLL
    p = _nint((pitch_pot + pitch.offset_codes) / pitch.codes_per_step)
    r = _nint((roll_pot + roll.offset_codes) / roll.codes_per_step)
    return max(p, 0), max(r, 0)


def _nint(x: float) -> int:
    """Fortran NINT: nearest integer, halves away from zero."""
    return math.floor(x + 0.5) if x >= 0 else -math.floor(0.5 - x)


class WristDeadBand:
    """LEARN's ±1 dead-band: a wrist code changes only when it moves by 2 or more."""

    def __init__(self) -> None:
        self.held = [0, 0]  # DATA4, DATA5 start at 0

    def __call__(self, codes: Sequence[int]) -> list[int]:
        out = []
        for i, c in enumerate(codes):
            if abs(c - self.held[i]) < 2:
                out.append(self.held[i])
            else:
                self.held[i] = int(c)
                out.append(int(c))
        return out


#: The ADC channel of the gripper pot (App. B: GCLOSE and GOPEN read it).
GRIPPER_POT_CHANNEL = 5


def _door(host):
    """The compiled host loops of a twin's door (``Host.compiled_loops``), else None."""
    loops = getattr(host, "compiled_loops", None)
    return loops() if loops is not None else None


def gripper_close(host, timeout_s: float = 20.0) -> float:
    """GCLOSE: drive closing until the gripper pot reads <= 0; returns the time taken (s).

    The wait's ADIN polls run compiled on a twin's door (``Host.compiled_loops``,
    docs/decisions.md#compiled-host-loop), else as written here (the reference).
    """
    t0 = host.now
    host.digout(GRIP_CLOSE, LATCH_GRIPPER)
    door = _door(host)
    if door is not None:
        timed_out = door.close_poll(GRIPPER_POT_CHANNEL, t0, float(timeout_s))
    else:
        timed_out = _close_wait(host, t0, timeout_s)
    if timed_out:
        host.digout(GRIP_OFF, LATCH_GRIPPER)
        raise RuntimeError(f"the gripper did not close within {timeout_s} s")
    host.digout(GRIP_OFF, LATCH_GRIPPER)
    return host.now - t0


def _close_wait(host, t0: float, timeout_s: float) -> bool:
    """GCLOSE's wait in Python: poll until the pot reads <= 0; True if it timed out."""
    while host.adin(GRIPPER_POT_CHANNEL) > 0:
        if host.now - t0 > timeout_s:
            return True
    return False


def gripper_open_to(
    host, pot_code: int, timeout_s: float = 20.0, stall_s: float = 0.3
) -> tuple[float, int]:
    """GOPEN(IGPOT): drive opening until the gripper pot reads >= ``pot_code``.

    Decision 9: the listing drives until the pot reaches the recorded opening, however
    long; if the jaws are already at their stop (the string path, and so the opening a
    pot reading means, depends on the arm's configuration, §2.1c) that only pulls the
    string harder. Here the drive stops when the pot has not risen for ``stall_s``.
    Returns the time taken (s) and the last pot code. The wait runs compiled as
    :func:`gripper_close`'s does.
    """
    t0 = host.now
    host.digout(GRIP_OPEN, LATCH_GRIPPER)
    door = _door(host)
    if door is not None and type(pot_code) is int and -4096 < pot_code < 4096:
        timed_out, code = door.open_poll(
            GRIPPER_POT_CHANNEL, t0, pot_code, float(timeout_s), float(stall_s)
        )
    else:
        timed_out, code = _open_wait(host, t0, pot_code, timeout_s, stall_s)
    if timed_out:
        host.digout(GRIP_OFF, LATCH_GRIPPER)
        raise RuntimeError(f"the gripper did not open to pot code {pot_code} in {timeout_s} s")
    host.digout(GRIP_OFF, LATCH_GRIPPER)
    return host.now - t0, code


def _open_wait(host, t0: float, pot_code, timeout_s: float, stall_s: float) -> tuple[bool, int]:
    """GOPEN's wait in Python: poll until the pot reaches ``pot_code`` or stalls; whether
    it timed out and the last code."""
    best = host.adin(GRIPPER_POT_CHANNEL)
    t_rise = host.now
    code = best
    while code < pot_code:
        if host.now - t0 > timeout_s:
            return True, code
        code = host.adin(GRIPPER_POT_CHANNEL)
        if code > best:
            best, t_rise = code, host.now
        elif host.now - t_rise > stall_s:
            break
    return False, code


def settle(
    host,
    goal: Sequence[float],
    *,
    tol_deg: float = 0.8,
    still_s: float = 3.0,
    timeout_s: float = 10.0,
    poll_s: float = 0.01,
) -> tuple[float, list[int]]:
    """Wait until the arm pots are within ``tol_deg`` of ``goal`` codes or stop moving.

    Returns the time waited (s) and the last pot codes (decision 8).
    """
    t0 = host.now
    tol = [tol_deg * c for c in model_codes().codes_per_deg]
    last = [host.adin(6), host.adin(7), host.adin(8)]
    t_still = host.now
    while True:
        if all(abs(last[j] - goal[j]) <= tol[j] for j in range(3)):
            break
        if host.now - t0 >= timeout_s or host.now - t_still >= still_s:
            break
        host.wait(poll_s)
        now = [host.adin(6), host.adin(7), host.adin(8)]
        if any(abs(now[j] - last[j]) > 1 for j in range(3)):
            t_still = host.now
            last = now
    return host.now - t0, last


def _sample(host, channels: list[int]) -> list[int]:
    host.intron()
    data = host.adswst(channels + [999], 1, len(channels))
    host.introff()
    return [int(v) for v in data]


def _close_if_open(host) -> None:
    if host.adin(5) > 0:
        gripper_close(host)
