"""The scheduler's event sources: what acts on the twin, and when (thesis ch. 2-3).

Every source of events answers the scheduler (:meth:`twin.system.Twin.advance`) through
one protocol, :class:`EventSource`, as a discrete system declares its events: the
physics step of its next event (``next_step``, :data:`NEVER` for none), that event's
instant (``next_event_time()``, s), and ``fire(n)``, which serves the event due at step
``n`` and schedules the next one. ``reschedules_others`` says whether serving it can make
another source's event due (a clock edge steps the wrist, a lab process writes the
teach arm's switches): after the sources that cannot, the scheduler need not look again.

The sources, in the order the scheduler serves the events due at one step:

* :class:`LabProcesses` - lab-side processes (the operator at the teach arm, a person
  pressing ESC), each with its own timetable.
* :class:`WristClock` - the digital board's rising clock edges (§3.2d(i)), only while a
  wrist axis is away from its command (an idle clock does nothing, so it costs nothing).
* :class:`LabMasterTimer` - the Lab Master's clock while a sweep runs (§2.2a, App. D).
* :class:`ServoBoard` - the analog board, every ``k`` physics steps (§3.1), with its fast
  path :meth:`ServoBoard.serve_stretch` for the stretches in which only it is due.
* :class:`TraceSampler` - one trace row every ``every`` physics steps.

Time is counted in whole physics steps (:class:`StepClock`); an event between two steps
is served at the next one (at most ``dt`` late).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol, runtime_checkable

__all__ = [
    "NEVER",
    "EventSource",
    "LabMasterTimer",
    "LabProcesses",
    "ServoBoard",
    "StepClock",
    "TraceSampler",
    "WristClock",
]

#: The physics-step index of "no event".
NEVER = 1 << 62


@runtime_checkable
class EventSource(Protocol):
    """What the scheduler asks of every event source."""

    #: Physics step of the next event (:data:`NEVER` for none).
    next_step: int
    #: Whether serving an event can make another source's event due at the same step.
    reschedules_others: bool

    def next_event_time(self) -> float:
        """Instant of the next event.

        Returns
        -------
        float
            Time (s), ``math.inf`` for none.
        """
        ...

    def fire(self, n: int) -> None:
        """Serve the event due at physics step ``n`` and schedule the next one.

        Parameters
        ----------
        n
            The physics step the arm is at (the event's step or the first after its instant).
        """
        ...


class StepClock:
    """Simulated time counted in whole physics steps from ``t0``.

    Parameters
    ----------
    t0
        Time of step 0 (s).
    dt
        Physics timestep (s).
    """

    def __init__(self, t0: float, dt: float):
        self.t0 = t0
        self.dt = dt

    def step_of(self, t: float) -> int:
        """The first physics step at or after ``t``.

        Parameters
        ----------
        t
            Time (s), or ``math.inf``.

        Returns
        -------
        int
            The step index (an instant within ``1e-6`` steps of a step is that step);
            :data:`NEVER` for ``inf``.
        """
        if t == math.inf:
            return NEVER
        return math.ceil((t - self.t0) / self.dt - 1e-6)

    def time_of(self, n: int) -> float:
        """The time of physics step ``n``.

        Parameters
        ----------
        n
            Step index.

        Returns
        -------
        float
            ``t0 + n·dt`` (s).
        """
        return self.t0 + n * self.dt


class LabProcesses:
    """The lab-side processes attached to the twin, one event source (see module doc).

    A process has ``next_time(t)`` (the next instant, s, after ``t`` at which it wants to
    act; ``math.inf`` for none) and ``act(t)``. It acts at the first physics step at or
    after its instant, never twice in one step.
    """

    reschedules_others = True

    def __init__(self, clock: StepClock):
        self._clock = clock
        self._entries: list[list] = []  # [physics step of the next act, process]
        self.next_step = NEVER

    def add(self, process, t: float) -> None:
        """Attach ``process``, asking it at once for its first instant.

        Parameters
        ----------
        process
            An object with ``next_time(t)`` and ``act(t)`` (times in s).
        t
            The present time (s).
        """
        if not (
            callable(getattr(process, "next_time", None))
            and callable(getattr(process, "act", None))
        ):
            raise ValueError("a lab process needs next_time(t) and act(t) methods")
        self._entries.append([self._clock.step_of(process.next_time(t)), process])
        self.next_step = min(e[0] for e in self._entries)

    def remove(self, process) -> None:
        """Detach ``process`` (a no-op if it is not attached).

        Parameters
        ----------
        process
            A process given to :meth:`add`.
        """
        self._entries = [e for e in self._entries if e[1] is not process]
        self.next_step = min((e[0] for e in self._entries), default=NEVER)

    def next_event_time(self) -> float:
        """The time of the step at which the next process acts.

        Returns
        -------
        float
            Time (s), ``math.inf`` for none.
        """
        return math.inf if self.next_step == NEVER else self._clock.time_of(self.next_step)

    def fire(self, n: int) -> None:
        """Let every process due at step ``n`` act, then ask each for its next instant.

        Parameters
        ----------
        n
            The physics step the arm is at.
        """
        step_of = self._clock.step_of
        t = self._clock.time_of(n)
        for entry in list(self._entries):
            if entry[0] <= n:
                proc = entry[1]
                proc.act(t)
                # never twice in one step: the next act is at least one step later
                entry[0] = max(n + 1, step_of(proc.next_time(t)))
        self.next_step = min((e[0] for e in self._entries), default=NEVER)


class _AtOneTime:
    """An event source whose next event is one time it is told (the wrist clock, the Lab
    Master's timer): ``next_event_time`` and ``next_step`` kept together."""

    reschedules_others = True

    def __init__(self, clock: StepClock):
        self._clock = clock
        self._t = math.inf
        self.next_step = NEVER

    def next_event_time(self) -> float:
        """The time of the source's next event.

        Returns
        -------
        float
            Time (s), ``math.inf`` for none.
        """
        return self._t

    def _schedule(self, t: float) -> None:
        self._t = t
        self.next_step = self._clock.step_of(t)


class WristClock(_AtOneTime):
    """The digital board's clock edges that can act (§3.2d), one event source.

    Parameters
    ----------
    digital
        The :class:`twin.digital_board.DigitalBoard`.
    clock
        The scheduler's :class:`StepClock`.
    """

    def __init__(self, digital, clock: StepClock):
        super().__init__(clock)
        self._digital = digital

    def reschedule(self, t: float) -> None:
        """Ask the board for its next acting edge: its state changed.

        Parameters
        ----------
        t
            The present time (s); the edge is strictly after it.
        """
        self._schedule(self._digital.next_event_time(t))

    def stop(self) -> None:
        """No more edges (the board is off)."""
        self._t = math.inf
        self.next_step = NEVER

    def fire(self, n: int) -> None:
        """The edge due at step ``n``: the board acts at the edge's own instant.

        Parameters
        ----------
        n
            The physics step the arm is at.
        """
        t_e = self._t
        self._digital.clock_edge(t_e)
        self.reschedule(t_e)


class LabMasterTimer(_AtOneTime):
    """The Lab Master's clock ticks at which a sweep acts (§2.2a), one event source.

    Parameters
    ----------
    labmaster
        The :class:`twin.labmaster.LabMaster`; its ``on_timetable_change`` is to call
        :meth:`reschedule`.
    clock
        The scheduler's :class:`StepClock`.
    """

    def __init__(self, labmaster, clock: StepClock):
        super().__init__(clock)
        self._labmaster = labmaster

    def reschedule(self) -> None:
        """The Lab Master's timetable moved: ask it for its next event."""
        self._schedule(self._labmaster.next_event_time())

    def fire(self, n: int) -> None:
        """The tick due at step ``n``, served at the tick's own instant.

        Parameters
        ----------
        n
            The physics step the arm is at.
        """
        self._labmaster.timer_event(self._t)
        self.reschedule()


class ServoBoard:
    """The analog board evaluated every ``steps`` physics steps (§3.1), one event source.

    Each event reads the three pot voltages, evaluates the board (``servo``, from
    :meth:`twin.analog_board.AnalogBoard.servo_function`) and sets the armature voltages,
    held until the next event (zero-order hold).

    Parameters
    ----------
    analog
        The :class:`twin.analog_board.AnalogBoard` (unpowered, an event does nothing).
    arm
        The :class:`twin.arm.Arm` whose pots it reads and whose motors it drives.
    servo
        ``servo(body, shoulder, elbow pot volts) -> armature volts`` (V).
    clock
        The scheduler's :class:`StepClock`.
    """

    reschedules_others = False

    def __init__(self, analog, arm, servo: Callable, clock: StepClock):
        self._analog = analog
        self._arm = arm
        self._servo = servo
        self._run = arm.servo_stepper(servo)  # Arm.step_servo, bound once
        #: The compiled loop whose ``run`` that is (None: the Python loop), for
        #: `twin.sweep_loop`.
        self.loop = getattr(self._run, "__self__", None)
        self._clock = clock
        self.steps = 1
        self.next_step = NEVER

    @property
    def powered(self) -> bool:
        """Whether the board is on (an unpowered board's events do nothing)."""
        return self._analog.powered

    def configure(self, rate_hz: float, n: int) -> None:
        """Set the board's rate; the next event one period after step ``n``.

        Parameters
        ----------
        rate_hz
            Rate (Hz), rounded to a whole number of physics steps per evaluation.
        n
            The physics step the arm is at.
        """
        k = max(1, round(1.0 / (float(rate_hz) * self._clock.dt)))
        self.steps = k
        self._analog.set_rate(1.0 / (k * self._clock.dt))
        self.next_step = n + k

    def restart(self, n: int) -> None:
        """The board switched on: its first event one period later.

        Parameters
        ----------
        n
            The physics step the arm is at.
        """
        self.next_step = n + self.steps

    def next_event_time(self) -> float:
        """The time of the next board evaluation.

        Returns
        -------
        float
            Time (s).
        """
        return self._clock.time_of(self.next_step)

    def fire(self, n: int) -> None:
        """The evaluation due at step ``n``.

        Parameters
        ----------
        n
            The physics step the arm is at (the event's step).
        """
        if self._analog.powered:
            arm = self._arm
            arm.set_armature_voltages(*self._servo(*arm.dc_pot_voltages()))
        self.next_step += self.steps

    def serve_stretch(self, n: int, stop: int) -> int:
        """Step the physics from step ``n`` through every event before step ``stop``.

        The fast path of a stretch in which only the board is due: a general pass per
        event would step to each event and :meth:`fire` it, one per pass;
        :meth:`twin.arm.Arm.step_servo` (bound once, ``Arm.servo_stepper``) does the same
        steps, pot readings and drive settings in one call. The first event is
        ``next_step`` (``n <= next_step < stop``).

        Parameters
        ----------
        n
            The physics step the arm is at.
        stop
            The first step whose event is not to be served here.

        Returns
        -------
        int
            The physics step the arm is at afterwards (the last event's).
        """
        k, nb = self.steps, self.next_step
        count = (stop - 1 - nb) // k + 1
        self._run(nb - n, k, count)
        last = nb + (count - 1) * k
        self.next_step = last + k
        return last


class TraceSampler:
    """One trace row every ``every`` physics steps while a trace runs, one event source.

    Parameters
    ----------
    clock
        The scheduler's :class:`StepClock`.
    row
        Returns the present row of the trace (its columns' values).
    """

    reschedules_others = False

    def __init__(self, clock: StepClock, row: Callable[[], list[float]]):
        self._clock = clock
        self._row = row
        self.trace = None
        self.every = 0
        self.next_step = NEVER

    def start(self, trace, every: int, n: int) -> None:
        """Append a row to ``trace`` every ``every`` steps.

        Parameters
        ----------
        trace
            The :class:`twin.trace.Trace` to fill.
        every
            Physics steps between rows (>= 1).
        n
            The step of the first row.
        """
        self.trace = trace
        self.every = every
        self.next_step = n

    def stop(self) -> None:
        """No more rows (the trace is kept)."""
        self.every = 0
        self.next_step = NEVER

    def next_event_time(self) -> float:
        """The time of the next row.

        Returns
        -------
        float
            Time (s), ``math.inf`` when not tracing.
        """
        return math.inf if self.next_step == NEVER else self._clock.time_of(self.next_step)

    def fire(self, n: int) -> None:
        """The row due at step ``n``.

        Parameters
        ----------
        n
            The physics step the arm is at.
        """
        self.trace.append(self._clock.time_of(n), self._row())
        self.next_step += self.every
