"""The Lab Master's acting clocks served in the compiled stretch: its Python side (thesis
§2.2a, §3.3, App. D; the board of §3.1).

While a sweep runs, the Lab Master's timer (`twin.events.LabMasterTimer`) is due every few
physics steps, and each of its events, served one by one in Python, would cut the analog
board's compiled stretch (`twin.servo_loop`) short. Where the timer's work is a
conversion the C can make exactly - an A/D sweep of the arm's pots (the DC joints' and
the gripper motor's) or of unconnected channels, a D/A sweep's writes - the compiled
loop's ``sweep`` serves the board's and the timer's events together up to the first
step at which another source is due (a lab process, the wrist clock, the trace): the
same conversions, codes, writes and steps in the same order as the scheduler's passes,
bit for bit (docs/decisions.md#compiled-sweeps). A channel whose source is a Python
callable (the teach arm's pots, a source set with `twin.labmaster.LabMaster.set_source`)
keeps the whole timer in Python, as does an unpowered board, a board on the Python loop,
and ``TASROBOT_SWEEP=python`` in the environment (the reference, for every plan made
afterwards).
"""

from __future__ import annotations

from array import array
from collections.abc import Callable
from typing import NamedTuple

from twin import compiled, servo_loop
from twin.labmaster import CODES_PER_VOLT

__all__ = [
    "GRIPPER_POT",
    "REFERENCE_ENV",
    "UNCONNECTED",
    "CompiledSweeps",
    "SweepPlan",
]

#: Environment variable: ``python`` selects the Python reference (every timer event
#: through `twin.labmaster.LabMaster.timer_event`), read when a plan is made.
REFERENCE_ENV = "TASROBOT_SWEEP"
#: The source kinds the C converts: 0, 1, 2 the DC joints' pots, then these two.
GRIPPER_POT = 3
UNCONNECTED = 4


class SweepPlan(NamedTuple):
    """What the compiled ``sweep`` needs of a sweep besides its live state (the tuple it
    reads, in this order)."""

    #: The scheduler's time of step 0 and timestep (s).
    t0: float
    dt: float
    #: The Lab Master's clock: its origin (s), its period (s).
    origin_s: float
    period_s: float
    #: The ADC's and DACs' scale (codes per volt).
    codes_per_volt: float
    #: The gripper pot: ``qpos`` address, the spool's low end (rad), the gain (V/rad).
    spool_adr: int
    spool_lo: float
    spool_gain: float
    #: Each listed A/D channel's source kind (0-2 DC pots, `GRIPPER_POT`, `UNCONNECTED`).
    kinds: bytes
    #: The D/A sweep's codes (int64), or None.
    codes: array | None


class CompiledSweeps:
    """The timer's compiled service for one twin (`twin.system.Twin.advance` calls
    :meth:`serve`).

    Parameters
    ----------
    labmaster
        The `twin.labmaster.LabMaster`.
    board
        The `twin.events.ServoBoard` (its ``loop`` the compiled loop, or None).
    timer
        The `twin.events.LabMasterTimer` of ``labmaster``.
    clock
        The scheduler's `twin.events.StepClock`.
    sources
        The ADC channels the C can convert: channel -> (the source wired there, its kind:
        0-2 the DC joints' pots, `GRIPPER_POT`).
    gripper_pot
        The gripper pot's ``qpos`` address, low end (rad) and gain (V/rad).
    """

    def __init__(
        self,
        labmaster,
        board,
        timer,
        clock,
        sources: dict[int, tuple[Callable[[], float], int]],
        gripper_pot: tuple[int, float, float],
    ):
        self._lab, self._board, self._timer, self._clock = labmaster, board, timer, clock
        self._sources = dict(sources)
        self._gripper = gripper_pot
        loop = board.loop  # None on the Python loop (TASROBOT_SERVO=python: maybe not built)
        if loop is not None and not isinstance(loop, servo_loop.compiled_module().Loop):
            loop = None
        self._loop = loop
        self._plan: SweepPlan | bool | None = None  # None: to make; False: Python serves

    def invalidate(self) -> None:
        """The Lab Master's timetable or inputs changed: make the plan again when due."""
        self._plan = None

    def plan(self) -> SweepPlan | None:
        """The plan of the sweeps as they stand, or None where Python must serve them.

        Returns
        -------
        SweepPlan or None
            None: the reference is selected, the board runs on the Python loop, the
            interrupts are off, or an armed A/D sweep lists a channel the C cannot convert.
        """
        lab = self._lab
        if (
            self._loop is None
            or not lab.interrupts
            or compiled.environment_selects(REFERENCE_ENV, "python")
        ):
            return None
        ad, da = lab.ad_sweep, lab.da_sweep
        kinds = []
        if ad is not None and ad.next_k is not None:
            for channel in ad.channels:
                source = lab.source(channel)
                known = self._sources.get(channel)
                if source is None:
                    kinds.append(UNCONNECTED)
                elif known is not None and known[0] is source:
                    kinds.append(known[1])
                else:
                    return None
        codes = None if da is None else array("q", da.codes)
        return SweepPlan(
            self._clock.t0,
            self._clock.dt,
            lab.clock_origin_s,
            lab.clock_period_s,
            CODES_PER_VOLT,
            *self._gripper,
            bytes(kinds),
            codes,
        )

    def serve(self, n: int, stop: int) -> int | None:
        """Serve the board's and the timer's events before step ``stop`` in the C.

        Parameters
        ----------
        n
            The physics step the arm is at.
        stop
            The first step not to serve here (another source's next event, or one past
            the advance's target).

        Returns
        -------
        int or None
            The physics step reached (the last event's), or None: nothing served (the
            timer is not due before ``stop``, or Python must serve it).
        """
        timer = self._timer
        if timer.next_step >= stop:
            return None
        plan = self._plan
        if plan is None:
            plan = self._plan = self.plan() or False
        if plan is False:
            return None
        lab, board = self._lab, self._board
        n, board.next_step, python = self._loop.sweep(
            n,
            stop,
            board.next_step,
            board.steps,
            lab.ad_sweep,
            lab.da_sweep,
            lab.dac_codes,
            lab.dac_volts,
            plan,
        )
        timer.reschedule()
        if python:
            self._plan = False  # the next event's conversion raises in Python, as there
        return n
