"""GO (§7.2d, App. B): execute a compiled job against the real-time clock."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from controllers.trajectory.jobfile import Job
from controllers.trajectory.programs.common import (
    gripper_close,
    gripper_open_to,
    settle,
)
from controllers.trajectory.programs.console import Console
from controllers.trajectory.programs.selfadj_program import SelfAdjResult, selfadj
from controllers.trajectory.spline import SMOOTH_LIMITS, Limits
from records import Record
from twin.mjcf.code_ranges import model_codes

__all__ = [
    "DEFAULT_DWELL_S",
    "GoLog",
    "GoResult",
    "GoSegment",
    "GoalVisit",
    "GripperEvent",
    "WristCommand",
    "go",
    "prepare_segments",
    "stream_segment",
    "stream_segment_python",
]

#: GO's wait at a goal point, s: the shortest scanned dwell at which every goal error of
#: the scanned jobs is within §5.3's 1° tolerance (docs/decisions.md#go-dwell-scan).
DEFAULT_DWELL_S = 2.0

_ESC_EVERY_MS = 50.0


class GoSegment(NamedTuple):
    """One streamed segment: its job position and when it ran (simulated s).

    The segment's coefficients are those of the job (``job.sections[section].coef[segment]``).
    """

    cycle: int
    section: int
    segment: int
    t_start_s: float
    duration_s: float


class GoalVisit(NamedTuple):
    """A section end: when GO arrived at its goal point and when it left (simulated s)."""

    cycle: int
    section: int
    t_arrive_s: float
    t_leave_s: float


class GripperEvent(NamedTuple):
    """A gripper command: when (simulated s), ``"open"``/``"close"``, the pot code reached."""

    t_s: float
    action: str
    pot_code: int


class WristCommand(NamedTuple):
    """A WRIST command: when (simulated s) and the pitch and roll register values."""

    t_s: float
    pitch: int
    roll: int


@dataclass
class GoLog:
    """What GO sent, for comparing planned with executed motion (times are simulated s).

    ``segments``: every streamed :class:`GoSegment`. ``goals``: a :class:`GoalVisit` at
    every section end. ``gripper``: every :class:`GripperEvent`. ``wrist``: every
    :class:`WristCommand`. ``stopped_s``: when ESC stopped the job (None if it ran to the
    end).
    """

    segments: list[GoSegment] = field(default_factory=list)
    goals: list[GoalVisit] = field(default_factory=list)
    gripper: list[GripperEvent] = field(default_factory=list)
    wrist: list[WristCommand] = field(default_factory=list)
    cycle_starts: list[float] = field(default_factory=list)
    stopped_s: float | None = None


@dataclass
class GoResult(Record):
    """What GO did."""

    status: str  # "done" or "emergency_stop"
    cycles: int
    n_commands: int
    wall_s: float
    sim_s: float
    log: GoLog
    selfadj: SelfAdjResult | None = None

    json_omit = ("log", "selfadj")  # a summary, without the log


def _set_gripper(host, current: int, wanted: int, log: GoLog) -> int:
    if wanted == current:
        return current
    if current != 0:
        gripper_close(host)
        log.gripper.append(GripperEvent(host.now, "close", 0))
    if wanted != 0:
        _, reached = gripper_open_to(host, wanted)
        log.gripper.append(GripperEvent(host.now, "open", int(reached)))
    return wanted


def prepare_segments(section) -> list[tuple[list[list[float]], float]]:
    """A job section's segments as Horner coefficient lists (t in ms) and end times (ms)."""
    segs = []
    for s in range(section.coef.shape[0]):
        c = section.coef[s]
        deg = int(np.max(np.nonzero(np.any(c != 0.0, axis=0))[0], initial=0))
        polys = [list(map(float, c[j, : deg + 1]))[::-1] for j in range(3)]
        segs.append((polys, float(section.times_ms[s])))
    return segs


#: Terms of a segment's polynomial: C1..C6 of the job file (quintic at most, §6.4).
SEGMENT_TERMS = 6


def _six_terms(poly: list[float], joint: int) -> list[float]:
    """``poly`` (Horner order) with leading zeros up to :data:`SEGMENT_TERMS` terms: Horner's
    rule gives the same values (each zero term is ``0.0 * t + 0.0``, zero)."""
    if len(poly) > SEGMENT_TERMS:
        raise ValueError(
            f"polys[{joint}] has {len(poly)} terms; a segment has at most {SEGMENT_TERMS}"
        )
    return [0.0] * (SEGMENT_TERMS - len(poly)) + [float(c) for c in poly]


def stream_segment(host, polys: list[list[float]], tout_ms: float) -> tuple[int, bool]:
    """GO's inner loop for one segment: read TIMRR, evaluate, POSITN, until ``tout_ms``.

    The clock was started (TIMST) by the caller. The segment's end point is sent once its
    time is up (decision 6); ESC is polled every 50 ms of segment time (decision 4).
    ``polys`` are the body, shoulder and elbow polynomials (Horner order, t in ms, at most
    :data:`SEGMENT_TERMS` terms each); each is evaluated by Horner's rule and rounded
    with NINT (``_nint``). This is the twin's hottest loop: on a twin's door it runs
    compiled (``Host.compiled_loops``, docs/decisions.md#compiled-host-loop), otherwise
    (another host, ``TASROBOT_GO=python``) as :func:`stream_segment_python`, the
    reference.

    Parameters
    ----------
    host
        The door (:class:`twin.host.Host`, or any object with ``timrr``, ``positn`` and
        ``esc``).
    polys
        Three polynomials (Horner order, t in ms).
    tout_ms
        The segment's end time (ms since TIMST).

    Returns
    -------
    tuple
        The number of command sets sent and whether ESC stopped the segment.
    """
    terms = [_six_terms(polys[j], j) for j in range(3)]
    loops = getattr(host, "compiled_loops", None)
    door = loops() if loops is not None and type(tout_ms) is float else None
    if door is None:
        return stream_segment_python(host, terms, tout_ms)
    n, stopped = door.stream(tuple(c for p in terms for c in p), tout_ms, _ESC_EVERY_MS)
    return n, stopped


def stream_segment_python(host, terms: list[list[float]], tout_ms: float) -> tuple[int, bool]:
    """The Python reference of :func:`stream_segment` over six-term polynomials.

    Horner's rule over the six terms (the polynomial padded with leading zeros, which
    leaves every value as the rule over its own terms gives it, up to the sign of a zero,
    which NINT does not see) and NINT as one ``floor``, written out.

    Parameters
    ----------
    host, tout_ms
        As :func:`stream_segment` takes them.
    terms
        Three polynomials of :data:`SEGMENT_TERMS` terms each (Horner order, t in ms).

    Returns
    -------
    tuple
        What :func:`stream_segment` returns.
    """
    positn, timrr, floor = host.positn, host.timrr, math.floor
    b0, b1, b2, b3, b4, b5 = terms[0]
    s0, s1, s2, s3, s4, s5 = terms[1]
    e0, e1, e2, e3, e4, e5 = terms[2]
    n = 0
    next_esc = _ESC_EVERY_MS
    while True:
        t = timrr(0)
        if t > tout_ms:
            t = tout_ms
        a0 = ((((b0 * t + b1) * t + b2) * t + b3) * t + b4) * t + b5
        a1 = ((((s0 * t + s1) * t + s2) * t + s3) * t + s4) * t + s5
        a2 = ((((e0 * t + e1) * t + e2) * t + e3) * t + e4) * t + e5
        positn(
            [
                floor(a0 + 0.5) if a0 >= 0 else -floor(0.5 - a0),
                floor(a1 + 0.5) if a1 >= 0 else -floor(0.5 - a1),
                floor(a2 + 0.5) if a2 >= 0 else -floor(0.5 - a2),
            ]
        )
        n += 1
        if t >= tout_ms:
            return n, False
        if t >= next_esc:
            next_esc += _ESC_EVERY_MS
            if host.esc():
                return n, True


def go(
    host,
    job: Job,
    console: Console,
    *,
    cycles: int = 1,
    realign: bool = False,
    limits: Limits = SMOOTH_LIMITS,
    max_cycles: int = 1000,
    settle_tol_deg: float = 0.8,
    settle_timeout_s: float = 10.0,
    dwell_s: float | None = DEFAULT_DWELL_S,
    progress: Callable[[int, int], None] | None = None,
) -> GoResult:
    """GO (§7.2d): execute a compiled job ``cycles`` times (cyclic jobs; 0 = until ESC).

    ``max_cycles`` bounds ``cycles = 0`` on a twin nobody stops. ``dwell_s`` (or, with
    ``dwell_s=None``, ``settle_tol_deg`` and ``settle_timeout_s``) sets the wait at goal
    points (decision 8). ``progress(done,
    total)`` is called after every cycle (``total`` = 0 when unbounded).
    """
    import time as _time

    if isinstance(cycles, bool) or int(cycles) != cycles or cycles < 0:
        raise ValueError(f"cycles must be an integer >= 0 (0 = until stopped), got {cycles!r}")
    wall0 = _time.perf_counter()
    _get_ready(host, job, console, realign)
    n_times = int(cycles) if job.cyclic else 1
    sa = selfadj(host, [int(v) for v in job.start], limits=limits)
    console.pause("THE ROBOT IS READY TO GO.")
    console.say("ROBOT IS IN OPERATION. PRESS ESC-BUTTON FOR EMERGENCY STOP.")
    run = _Run(host, job, host.now, [prepare_segments(sec) for sec in job.sections])
    run.wait_at_goal = _goal_wait(host, dwell_s, settle_tol_deg, settle_timeout_s)
    status, done_cycles = _run_cycles(run, console, n_times or max_cycles, n_times, progress)
    _goals_left(run)
    return GoResult(
        status,
        done_cycles,
        run.n_cmd,
        _time.perf_counter() - wall0,
        host.now - run.t_sim0,
        run.log,
        sa,
    )


@dataclass
class _Run:
    """GO's state over a job: the job, its prepared segments, the gripper, the log."""

    host: object
    job: Job
    t_sim0: float
    prepared: list[list[tuple[list[list[float]], float]]]
    log: GoLog = field(default_factory=GoLog)
    grip: int = 0
    n_cmd: int = 0
    wait_at_goal: Callable[[object], None] = field(default=lambda sec: None)


def _get_ready(host, job: Job, console: Console, realign: bool) -> None:
    """Set up the ports, name the job, and re-align the wrist if asked."""
    host.init()
    host.introff()
    host.stport()
    console.say(f"JOB DATA IS FROM:- {job.source}")
    if realign:
        console.pause(
            "RESET THE WRIST: POWER OFF, WRIST TO THE REFERENCE LINES, ALIGN ON, POWER ON."
        )
        host.wrist(list(model_codes().reference_codes))
        console.pause("WRIST REFERENCE POSITION SET. SWITCH ALIGNMENT SWITCH BACK TO OP. POSITION.")


def _goal_wait(host, dwell_s: float | None, tol_deg: float, timeout_s: float):
    """The wait at a goal point (decision 8): a dwell, none, or :func:`settle`."""
    if dwell_s is None:
        return lambda sec: settle(host, sec.goal_points()[1], tol_deg=tol_deg, timeout_s=timeout_s)
    if dwell_s > 0:
        return lambda sec: host.wait(dwell_s)
    return lambda sec: None


def _run_cycles(run: _Run, console: Console, limit: int, n_times: int, progress) -> tuple[str, int]:
    """The repeat loop: every section of every cycle, until done or ESC."""
    done_cycles = 0
    for cycle in range(limit):
        run.log.cycle_starts.append(run.host.now)
        if _run_cycle(run, cycle):
            run.log.stopped_s = run.host.now
            console.say("EMERGENCY STOP.")
            return "emergency_stop", done_cycles
        done_cycles += 1
        if progress is not None:
            progress(done_cycles, n_times)
    return "done", done_cycles


def _run_cycle(run: _Run, cycle: int) -> bool:
    """One pass over the job's sections; True if ESC stopped it."""
    host, log = run.host, run.log
    for k, sec in enumerate(run.job.sections):
        run.grip = _set_gripper(host, run.grip, sec.gripper, log)
        for s, (polys, tout) in enumerate(run.prepared[k]):
            if host.esc():
                return True
            if not run.job.fast or s == 0:
                w = [int(v) for v in sec.wrist[s]]
                host.wrist(w)
                log.wrist.append(WristCommand(host.now, *w))
            host.timst(0)
            t_seg0 = host.now
            sent, stop = stream_segment(host, polys, tout)
            run.n_cmd += sent
            log.segments.append(GoSegment(cycle, k, s, t_seg0, tout / 1000.0))
            if stop:
                return True
        t_arrive = host.now
        run.wait_at_goal(sec)
        log.goals.append(GoalVisit(cycle, k, t_arrive, t_arrive))
    return False


def _goals_left(run: _Run) -> None:
    """The time each goal point is left: the next section's first command (after the
    gripper action); the gripper closed at the end, which is when the last one is left."""
    host, log = run.host, run.log
    goals = log.goals
    seg_starts = {(g.cycle, g.section): g.t_start_s for g in log.segments if g.segment == 0}
    for i, visit in enumerate(goals):
        c, k = visit.cycle, visit.section
        nxt = (c, k + 1) if k + 1 < len(run.job.sections) else (c + 1, 0)
        goals[i] = visit._replace(t_leave_s=seg_starts.get(nxt, visit.t_arrive_s))
    if host.adin(5) > 0:
        gripper_close(host)
        log.gripper.append(GripperEvent(host.now, "close", 0))
    if goals and goals[-1].t_leave_s == goals[-1].t_arrive_s:
        goals[-1] = goals[-1]._replace(t_leave_s=host.now)
