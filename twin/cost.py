"""Cost of the physical twin against bare MuJoCo, measured in the same run.

The physical twin (:class:`twin.arm.Arm`) must add almost nothing to ``mj_step``: the
project's performance bar is at most 1.25x bare ``mujoco.mj_step(model, data,
nstep=N)`` on the same model (:func:`bench_physical_twin`). The full twin
(:func:`bench_full_twin`: boards, Lab Master, scheduler and host door on a servo
scenario) is the other figure. Both are measured against :class:`BareReference`, the one
bare-physics baseline every benchmark above ``twin/`` uses too, by :func:`paired_cost`:
each twin run between two bare runs on this process's CPU clock, the median of the
repeats' ratios (the machine's speed drifts over seconds; a bare run on each side of
the twin's sees the same drift, and the CPU clock is not stretched by the other jobs of
a busy machine as the wall clock is).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import mujoco

from records import Record

__all__ = [
    "PairedFigures",
    "PhysicalTwinBench",
    "FullTwinBench",
    "BareReference",
    "bench_physical_twin",
    "bench_full_twin",
    "bare_mujoco_seconds",
    "PairedCost",
    "paired_cost",
    "sandwiched",
]


@dataclass
class PairedFigures(Record):
    """A twin's cost against bare ``mj_step`` over the same simulated time, from
    :func:`paired_cost`'s repeats.

    Attributes
    ----------
    sim_seconds
        Simulated time per repeat (s).
    bare_cpu_s
        Bare ``mj_step`` for that simulated time (CPU s, the median repeat:
        :attr:`PairedCost.bare_cpu_s`).
    cpu_s
        The twin over the same simulated time (CPU s, the median repeat).
    cost_ratio
        :attr:`PairedCost.cost_ratio`: the median of the repeats' own ratios.
    pair_spread_pct
        :attr:`PairedCost.pair_spread_pct` (%).
    realtime_factor
        Simulated seconds per CPU second of the twin.
    bare_realtime_factor
        The same for bare MuJoCo.
    """

    sim_seconds: float
    bare_cpu_s: float
    cpu_s: float
    cost_ratio: float
    pair_spread_pct: float
    realtime_factor: float
    bare_realtime_factor: float

    @staticmethod
    def fields_of(cost: PairedCost, sim_seconds: float) -> dict:
        """The figures of ``cost`` over ``sim_seconds`` simulated seconds, by field name.

        Parameters
        ----------
        cost
            :func:`paired_cost`'s result.
        sim_seconds
            Simulated time per repeat (s).

        Returns
        -------
        dict
            Keyword arguments of :class:`PairedFigures` (and of its subclasses' shared part).
        """
        return {
            "sim_seconds": sim_seconds,
            "bare_cpu_s": cost.bare_cpu_s,
            "cpu_s": cost.twin_cpu_s,
            "cost_ratio": cost.cost_ratio,
            "pair_spread_pct": cost.pair_spread_pct,
            "realtime_factor": sim_seconds / cost.twin_cpu_s,
            "bare_realtime_factor": sim_seconds / cost.bare_cpu_s,
        }


@dataclass
class PhysicalTwinBench(PairedFigures):
    """Figures of the physical-twin benchmark: the arm driven the way the controller unit
    drives it (:func:`bench_physical_twin`), as :class:`PairedFigures`."""


def bare_mujoco_seconds(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    nsteps: int,
    clock: Callable[[], float] = time.perf_counter,
) -> float:
    """Time of ``mj_step(model, data, nstep=nsteps)`` on a clock.

    Parameters
    ----------
    model, data
        The bare model and its data (stepped in place).
    nsteps
        Physics steps.
    clock
        The clock read before and after: ``time.perf_counter`` (the wall clock, the
        default) or ``time.process_time`` (this process's CPU time: on a loaded machine,
        unlike the wall clock, not stretched by the other jobs).

    Returns
    -------
    float
        Seconds on ``clock``.
    """
    t0 = clock()
    mujoco.mj_step(model, data, nstep=nsteps)
    return clock() - t0


class BareReference:
    """Bare MuJoCo on a twin's model, from the twin's state when this was made.

    For paired timings above ``twin/`` (which does not import MuJoCo): make it before the
    twin runs, then :meth:`seconds` times ``mj_step(model, data, nstep=N)`` from there.
    The model is the twin's MJCF as written (:meth:`twin.arm.Arm.bare_copy`: without the
    twin's drive-delay buffer, which is part of the twin's cost), so the baseline is what
    bare MuJoCo does with the same arm.
    """

    def __init__(self, twin) -> None:
        self._model, self._start = twin.arm.bare_copy()
        self._data = mujoco.MjData(self._model)

    @classmethod
    def of_arm(cls, arm) -> BareReference:
        """The bare reference of a :class:`twin.arm.Arm` alone (the physical twin), from
        where it stands."""
        return cls(_ArmOnly(arm))

    def seconds(self, nsteps: int, clock: Callable[[], float] = time.perf_counter) -> float:
        """Time of bare steps from the saved state (restored first), on a clock.

        Parameters
        ----------
        nsteps
            Physics steps (at least 1 is run).
        clock
            As in :func:`bare_mujoco_seconds` (default: the wall clock).

        Returns
        -------
        float
            Seconds on ``clock``.
        """
        mujoco.mj_copyData(self._data, self._model, self._start)
        return bare_mujoco_seconds(self._model, self._data, max(1, int(nsteps)), clock)


class _ArmOnly(NamedTuple):
    """An arm where :class:`BareReference` reads a twin's."""

    arm: object


@dataclass
class PairedCost(Record):
    """A twin's run against bare ``mj_step`` for the same physics steps, interleaved.

    Attributes
    ----------
    twin_cpu_s
        The median twin repeat (s on the clock, by default this process's CPU time).
    bare_cpu_s
        The median bare time (s; each repeat's is the mean of the bare runs just before
        and just after its twin run).
    cost_ratio
        The median over the repeats of their own ratio (twin over bare).
    pair_spread_pct
        How far the repeats' ratios spread: 100 (largest - smallest) / median (%).
    repeats
        Repeats timed.
    """

    twin_cpu_s: float
    bare_cpu_s: float
    cost_ratio: float
    pair_spread_pct: float
    repeats: int


def paired_cost(
    trial: Callable[[Callable[[], float]], tuple[float, float]],
    repeats: int = 7,
    clock: Callable[[], float] = time.process_time,
) -> PairedCost:
    """The median over ``repeats`` of a twin run's time over bare MuJoCo's around it.

    Each call of ``trial(clock)`` times one twin run between two bare runs of the same
    physics steps, all on ``clock``, and returns the twin's time and the bare runs' mean:
    the machine's speed drifts over seconds (other jobs, the host under a virtual
    machine), and a bare run on each side of the twin's sees the same drift.

    Parameters
    ----------
    trial
        ``trial(clock) -> (twin_s, bare_s)``: one repeat, both times in s on ``clock``
        (each > 0).
    repeats
        Repeats, >= 1.
    clock
        The clock (default ``time.process_time``: this process's CPU time, which the
        other jobs of a busy machine stretch far less than the wall clock).

    Returns
    -------
    PairedCost
    """
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    twin_times, bare_times = [], []
    for _ in range(repeats):
        twin_s, bare_s = trial(clock)
        if not (twin_s > 0.0 and bare_s > 0.0):
            raise ValueError(f"a repeat measured no time: twin {twin_s} s, bare {bare_s} s")
        twin_times.append(twin_s)
        bare_times.append(bare_s)
    ratios = [t / b for t, b in zip(twin_times, bare_times, strict=True)]
    median = statistics.median(ratios)
    return PairedCost(
        twin_cpu_s=statistics.median(twin_times),
        bare_cpu_s=statistics.median(bare_times),
        cost_ratio=median,
        pair_spread_pct=100.0 * (max(ratios) - min(ratios)) / median,
        repeats=repeats,
    )


def sandwiched(
    bare: BareReference, nsteps: int, run: Callable[[], object], clock: Callable[[], float]
) -> tuple[float, float]:
    """One :func:`paired_cost` repeat: ``run()`` timed between two bare runs.

    Parameters
    ----------
    bare
        The bare reference, made from the twin's state before ``run``.
    nsteps
        The physics steps ``run`` takes (each bare run takes as many).
    run
        The twin's work, untimed by itself.
    clock
        The clock all three runs are timed on.

    Returns
    -------
    tuple of float
        ``(twin_s, bare_s)``: ``run``'s time and the mean of the bare runs' (s on
        ``clock``), as :func:`paired_cost`'s ``trial`` returns them.
    """
    before = bare.seconds(nsteps, clock)
    t0 = clock()
    run()
    twin_s = clock() - t0
    return twin_s, 0.5 * (before + bare.seconds(nsteps, clock))


def bench_physical_twin(
    sim_seconds: float = 2.0,
    repeats: int = 11,
    chunk_steps: int | None = None,
    clock: Callable[[], float] = time.process_time,
) -> PhysicalTwinBench:
    """Time the physical twin against bare MuJoCo on the same model, in the same run.

    The twin is driven as the controller unit drives it: new armature voltages every
    ``chunk_steps`` physics steps (default: the analog board's period at the twin's
    default 500 Hz, i.e. 2 steps at dt = 1 ms), then ``Arm.step(chunk_steps)``. Bare
    MuJoCo runs the same number of steps in one ``mj_step(..., nstep=N)`` call, from the
    same state, just before and just after each twin run (:func:`paired_cost`,
    :func:`sandwiched`).

    Parameters
    ----------
    sim_seconds
        Simulated time per repeat (s).
    repeats
        Repeats timed.
    chunk_steps
        Physics steps between voltage settings; None for the analog board's period.
    clock
        As in :func:`paired_cost` (default this process's CPU time).

    Returns
    -------
    PhysicalTwinBench
    """
    from twin.arm import Arm
    from twin.system import DEFAULT_ANALOG_RATE_HZ

    arm = Arm()
    if chunk_steps is None:
        chunk_steps = max(1, round(1.0 / (DEFAULT_ANALOG_RATE_HZ * arm.dt)))
    if sim_seconds <= 0 or repeats < 1 or chunk_steps < 1:
        raise ValueError("sim_seconds > 0, repeats >= 1 and chunk_steps >= 1 are required")
    nchunks = max(1, int(round(sim_seconds / arm.dt)) // chunk_steps)
    nsteps = nchunks * chunk_steps
    start = arm.snapshot()
    bare = BareReference.of_arm(arm)

    def run() -> None:
        for k in range(nchunks):
            v = 0.5 if (k // 200) % 2 else -0.5
            arm.set_armature_voltages(v, v, v)
            arm.step(chunk_steps)

    def trial(clock: Callable[[], float]) -> tuple[float, float]:
        arm.restore(start)
        return sandwiched(bare, nsteps, run, clock)

    cost = paired_cost(trial, repeats, clock)
    return PhysicalTwinBench(**PairedFigures.fields_of(cost, nsteps * arm.dt))


@dataclass
class FullTwinBench(PairedFigures):
    """Figures of the full-twin benchmark (boards + physics against bare ``mj_step``): the
    :class:`PairedFigures`, and

    Attributes
    ----------
    analog_rate_hz
        Analog board rate used.
    wrist_steps
        Wrist steps taken during one full-twin repeat (shows the digital board was busy).
    """

    analog_rate_hz: float
    wrist_steps: int


class _FullTwinTrial:
    """The full-twin scenario as one repeat of :func:`paired_cost`: called with the clock,
    it returns the twin's and the bare run's seconds, and keeps what the last repeat's
    twin ran at (``rate_hz``, the board rate; ``wrist_steps``, the digital board's steps)."""

    def __init__(self, seconds: float, analog_rate_hz: float):
        self.seconds = seconds
        self.analog_rate_hz = analog_rate_hz
        self.rate_hz = float("nan")
        self.wrist_steps = 0

    def __call__(self, clock: Callable[[], float]) -> tuple[float, float]:
        from twin.labmaster import CODES_PER_VOLT
        from twin.system import Twin

        twin = Twin(analog_rate_hz=self.analog_rate_hz)
        t_start = twin.time
        host = twin.host
        host.stport()
        nsteps = max(1, round(self.seconds / twin.dt))
        code = round(2.0 * CODES_PER_VOLT)
        p, r = twin.unit.digital.counters

        def run() -> None:
            host.positn([code, code, code])
            host.wrist([p + 40, r + 40])
            twin.advance(max(0.0, nsteps * twin.dt - (twin.time - t_start)))

        twin_s, bare_s = sandwiched(BareReference(twin), nsteps, run, clock)
        self.rate_hz = 1.0 / (twin.board_steps * twin.dt)
        self.wrist_steps = twin.unit.digital.steps_taken
        return twin_s, bare_s


def bench_full_twin(
    seconds: float = 5.0,
    repeats: int = 9,
    analog_rate_hz: float = 500.0,
    clock: Callable[[], float] = time.process_time,
) -> dict:
    """Time the full twin against bare ``mj_step`` on the same model, in the same run.

    The full twin runs a servo scenario through the host: +2 V reference steps on the
    three DC joints and a 40-step pitch plus 40-step roll wrist move, then
    ``Twin.advance(seconds)``, on a fresh twin each repeat; bare MuJoCo runs the same
    number of physics steps in one ``mj_step(model, data, nstep=N)`` from the same state
    just before and just after. The ratio is :func:`paired_cost`'s: the median of the
    repeats' ratios.

    Parameters
    ----------
    seconds
        Simulated time per repeat (s), > 0.
    repeats
        Repeats timed, >= 1.
    analog_rate_hz
        The twin's analog board rate (Hz).
    clock
        As in :func:`paired_cost` (default this process's CPU time).

    Returns
    -------
    dict
        :meth:`FullTwinBench.to_dict`.
    """
    seconds = float(seconds)
    if not seconds > 0.0 or repeats < 1:
        raise ValueError(f"seconds must be > 0 and repeats >= 1, got {seconds}, {repeats}")
    trial = _FullTwinTrial(seconds, analog_rate_hz)
    cost = paired_cost(trial, repeats, clock)
    bench = FullTwinBench(
        **PairedFigures.fields_of(cost, seconds),
        analog_rate_hz=trial.rate_hz,
        wrist_steps=trial.wrist_steps,
    )
    return bench.to_dict()
