"""ALIGN (§7.2a, App. B): the wrist's reference pose and the counters' preset."""

from __future__ import annotations

from dataclasses import dataclass

from controllers.trajectory.programs.console import Console
from records import Record
from twin.interface_board import LATCH_PITCH, LATCH_ROLL
from twin.mjcf.code_ranges import model_codes

__all__ = ["AlignResult", "align"]


@dataclass
class AlignResult(Record):
    """What ALIGN did."""

    waited_for_power: bool
    codes: tuple[int, int]
    time_s: float

    json_lists = ("codes",)


def align(host, console: Console, *, timeout_s: float = 600.0, poll_s: float = 0.01) -> AlignResult:
    """ALIGN (§7.2a): set the wrist reference and preset the counters to 100 and 150."""
    host.init()
    host.introff()
    host.stport()
    console.say("PLEASE FOLLOW THE INSTRUCTIONS EXACTLY.")
    console.pause("BRING THE GRIPPERS TO THEIR REFERENCE POSITIONS.")
    console.pause("SWITCH THE ALIGN SWITCH TO ON POSITION.")
    console.pause("SWITCH ON THE POWER SUPPLY OF THE ARMS.")
    waited = False
    t0 = host.now
    if host.distat(7) == 0:
        console.say("NO POWER IS DETECTED. PLEASE CHECK POWER SUPPLY.")
        waited = True
        while host.distat(7) == 0:
            if host.now - t0 > timeout_s:
                raise TimeoutError(f"ALIGN: no power detected within {timeout_s} s")
            host.wait(poll_s)
    pitch, roll = model_codes().reference_codes
    host.digout(pitch, LATCH_PITCH)
    host.digout(roll, LATCH_ROLL)
    console.pause("SWITCH THE ALIGN SWITCH BACK TO OPERATE POSITION.")
    console.say("ALIGNMENT PROCESS FINISHED.")
    return AlignResult(waited, (pitch, roll), host.now)
