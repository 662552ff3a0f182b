"""Teach, compile and replay on the twin, and what a replay shows (thesis §7.2, ch. 8 Fig. 8-1).

The workflow a user runs (``tasrobot teach``, ``compile``, ``replay``):

* :func:`teach` - a scripted operator (:mod:`controllers.trajectory.operator`) plays a
  session on the twin's teach arm while LEARN (:func:`controllers.trajectory.programs.learn`)
  runs on the host;
* :func:`compile_recording` - TRIM then SMOOTH (:mod:`controllers.trajectory.compiler`) into
  a job file in BUFFER.JOB's layout;
* :func:`replay` - GO (:func:`controllers.trajectory.programs.go`) runs the job ``cycles``
  times on a twin recording a trace; the result compares planned with executed motion
  (:class:`ReplayResult`, which the application logs to Rerun).

What the summary measures (lab-side, from the twin's trace; angles from pot volts, so
planned and executed share one scale, ``deg = V / (V/rad of the joint's pot)``):

* ``goal_error_deg`` - per DC joint, the largest ``|executed - taught|`` over every goal
  point visit, taken when GO leaves the goal point (after any gripper action; the
  arrival instant of the last goal point of the job is followed by GO's closing
  actions and taken at the end). Taught = the job's section end points.
* ``repeatability_rms_deg`` - per joint, the cycle-to-cycle spread of the executed path
  in steady cyclic operation: cycles 2..N sampled at the same 50 fractions of every
  segment, ``sqrt(mean((x_c - mean_c x)^2))`` over samples and cycles (Fig. 8-1
  overlays the repeated paths "after training"). Cycle 1 is reported apart as
  ``first_cycle_rms_deg`` (its RMS distance from the steady mean path): it starts from
  SELFADJ's rest, every later cycle from the end of the previous one, and the servo's
  lag networks (Table 5.5-4) still hold the drive they needed against the dead-space at
  that goal, so the shoulder starts its first section later in cycle 1 than in the
  cycles after it (docs/decisions.md#first-cycle). Decision: the steady cycles define
  the repeatability; the first cycle's difference is shown, not hidden.
* ``max_tracking_error_deg`` - per joint, the largest ``|planned - executed|`` during the
  job's segments (the servo's lag behind the real-time polynomial).
* ``wrist_register_error`` - the largest ``|counter - taught code|`` of pitch and roll at
  the goal points; ``wrist_ok`` when both are 0.
* ``gripper_ok`` - every gripper action GO took happened at the goal point where the
  taught gripper value changes, in the taught order, and the gripper pot was at or above
  the taught opening through every open section and at 0 at every closed segment start.
* ``damage`` - the twin's latched string-damage flag.
"""

from __future__ import annotations

import contextlib
import os
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from controllers.trajectory.compiler import (
    TrimReport,
    check_path_range,
    motion_hazards,
    smooth_sets,
    trim_sets,
)
from controllers.trajectory.jobfile import (
    MAX_SESSION_S,
    Job,
    LearnRecording,
    check_job,
    read_job,
    read_recording,
    write_job,
    write_recording,
)
from controllers.trajectory.operator import (
    JOINTS,
    LabAssistant,
    Operator,
    Session,
    SessionError,
    attach,
    read_session,
)
from controllers.trajectory.programs import (
    Console,
    GoLog,
    LearnResult,
    align,
    go,
    learn,
    opfile,
    write_name_file,
)
from controllers.trajectory.programs.go_program import DEFAULT_DWELL_S
from controllers.trajectory.programs.learn_program import KEPT_OLD
from files import FileRefusedError, check_output_path, claim, commit_together
from records import Record
from thesis import DC_JOINTS
from twin.labmaster import CODES_PER_VOLT

__all__ = [
    "EXAMPLE_SESSION",
    "teach",
    "compile_recording",
    "ReplaySummary",
    "ReplayResult",
    "replay",
    "load_job",
]

#: The shipped pick-and-place session (``examples/pick_and_place.session``).
EXAMPLE_SESSION = Path(__file__).resolve().parents[2] / "examples" / "pick_and_place.session"

if TYPE_CHECKING:
    from twin.system import Twin


def _new_twin():
    from twin.system import Twin

    return Twin()


def check_session(ses: Session, twin) -> None:
    """A session LEARN can finish on ``twin``, or :class:`SessionError` naming file and line.

    Checked before anything is written: every pose and move inside the joint ranges of the
    twin's arm (the teach arm has the manipulator's ranges, §2.4), and an ``esc`` press
    (LEARN ends only at ESC, §7.2b; without one it would wait for its time limit).
    """
    for e in ses.events:
        for j, value in e.targets_rad:
            name = JOINTS[j]
            lo, hi = twin.arm.joint_range(name)
            if not lo - 1e-9 <= value <= hi + 1e-9:
                raise SessionError(
                    ses.source,
                    e.line,
                    f"{name} = {np.degrees(value):.4g} deg is outside the joint's range "
                    f"{np.degrees(lo):.4g}..{np.degrees(hi):.4g} deg",
                )
    for e in ses.events:
        if e.time_s + e.duration_s > MAX_SESSION_S:
            raise SessionError(
                ses.source,
                e.line,
                f"the {e.kind} ends {e.time_s + e.duration_s:.6g} s into the session; a session "
                f"lasts at most {MAX_SESSION_S:g} s (LEARN's time limit)",
            )
    if not any(e.kind == "esc" for e in ses.events):
        raise SessionError(
            ses.source,
            ses.events[-1].line,
            "the session never presses esc; LEARN ends only at ESC (add e.g. "
            f"'{ses.duration_s + 1:g} esc')",
        )


def teach(
    session: str | os.PathLike,
    out: str | os.PathLike,
    *,
    twin=None,
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
    on_message: Callable[[str], None] | None = None,
) -> tuple[LearnResult, object]:
    """Run OPFILE and LEARN with the session's operator on ``twin`` (a fresh one if None).

    The session is checked first (:func:`check_session`). An existing ``out`` is replaced
    only with ``overwrite`` (``--overwrite``), and then only if the session's answer to
    OPFILE's question (``answer overwrite``; yes when the session gives none) is yes.
    Returns the LEARN result and the twin.
    """
    ses = read_session(session)
    out = check_output_path(out, "recording")  # a trailing separator is refused here
    if out.exists() and _same_path(out, Path(session)):
        raise FileRefusedError(f"recording {str(out)!r} is the session being read; choose another")
    twin = twin if twin is not None else _new_twin()
    check_session(ses, twin)
    consent = ses.answer("overwrite", "yes") == "yes"
    path = opfile(
        out.name, out.parent, consent=lambda _p: consent, overwrite=overwrite, name_file=False
    )
    handle = attach(Operator(ses), twin)
    lab = LabAssistant(twin, handle)
    console = Console(ses.answers, on_pause=lab.on_pause, on_message=on_message)
    timeout_s = ses.duration_s + 60.0
    try:
        result = learn(
            twin.host, path, console, progress=progress, overwrite=overwrite, timeout_s=timeout_s
        )
    finally:
        handle.detach()
    if recording_written(result):
        write_name_file(path, out.parent, overwrite=overwrite)
    return result, twin


def recording_written(result: LearnResult) -> bool:
    """Whether LEARN's recording was written (not discarded, no old file kept instead)."""
    return result.status != "discarded" and not any(w.startswith(KEPT_OLD) for w in result.warnings)


def compile_recording(
    recording: str | os.PathLike,
    *,
    wrist_mode: str = "K",
    job_path: str | os.PathLike | None = None,
    trimmed_path: str | os.PathLike | None = None,
    precision: str = "full",
    overwrite: bool = False,
) -> tuple[Job, TrimReport, Path]:
    """TRIM a recording (to ``<stem>.TRM`` beside it) and SMOOTH it (to ``BUFFER.JOB``).

    The recording itself is left as LEARN wrote it (TRIM in the thesis rewrote it in
    place; here the trimmed copy is a separate file in TRIM's layout; a recording that is
    itself a ``.TRM`` gets no second copy). Both outputs are claimed before the work
    (:func:`files.claim`): an existing one needs ``overwrite``, and neither may be
    the recording itself. The planned path is checked against the joints' ranges
    (:func:`controllers.trajectory.compiler.check_path_range`).
    """
    for given, what in ((job_path, "job file"), (trimmed_path, "TRIM copy")):
        if given is not None:
            check_output_path(given, what)  # a trailing separator names a folder
    recording = Path(recording)
    trimmed = Path(trimmed_path) if trimmed_path else recording.with_suffix(".TRM")
    if trimmed_path is None and recording.suffix.upper() == ".TRM":
        trimmed = None
    out = Path(job_path) if job_path else recording.with_name("BUFFER.JOB")
    if trimmed is not None and _same_path(trimmed, out):
        raise FileRefusedError(f"the job {str(out)!r} and the TRIM copy would be the same file")
    reads = [recording]
    kw = {"overwrite": overwrite, "reads": reads, "together": True}  # both files or neither
    with contextlib.ExitStack() as stack:
        t_job = stack.enter_context(claim(out, what="job file", **kw))
        t_trm = None
        if trimmed is not None:
            t_trm = stack.enter_context(claim(trimmed, what="TRIM copy", **kw))
        sets, report, job = _trim_and_smooth(recording, wrist_mode)
        if t_trm is not None:
            write_recording(t_trm.path, LearnRecording(sets, report.cyclic), overwrite=overwrite)
        write_job(t_job.path, job, precision=precision, overwrite=overwrite)
        commit_together([t for t in (t_job, t_trm) if t is not None])
    return job, report, out


def _trim_and_smooth(recording: Path, wrist_mode: str) -> tuple[np.ndarray, TrimReport, Job]:
    """Read, TRIM, SMOOTH and range-check; every refusal names the recording."""
    rec = read_recording(recording)
    try:
        sets, report = trim_sets(rec.sets)
        job, _ = smooth_sets(
            sets, cyclic=report.cyclic, source=recording.name, wrist_mode=wrist_mode
        )
        check_path_range(job)
    except ValueError as exc:
        raise ValueError(f"{recording}: {exc}") from None
    check_job(job, recording)  # what replay's reader would refuse (names the recording)
    return sets, report, job


def _same_path(a: Path, b: Path) -> bool:
    return a.absolute().resolve() == b.absolute().resolve()


@dataclass
class ReplaySummary(Record):
    """The numbers a replay shows (see the module docstring)."""

    cycles: int
    status: str
    goal_error_deg: list[float]
    repeatability_rms_deg: list[float]
    first_cycle_rms_deg: list[float]
    max_tracking_error_deg: list[float]
    wrist_register_error: list[int]
    wrist_ok: bool
    gripper_ok: bool
    gripper_events: list[str]
    damage: bool
    n_goal_visits: int
    n_commands: int
    sim_s: float
    wall_s: float
    command_sets_per_s: float
    realtime_factor: float
    hazards: list[str] = field(default_factory=list)

    #: NaN (e.g. the repeatability of a single cycle) is None.
    json_none_for_nan = True


@dataclass
class ReplayResult:
    """A replay's summary and its data (trace, GO's log) for plots and Rerun."""

    summary: ReplaySummary
    job: Job
    log: GoLog
    times: np.ndarray
    executed_deg: np.ndarray
    planned_deg: np.ndarray
    moving: np.ndarray
    qpos: np.ndarray
    wrist_counters: np.ndarray
    gripper_pot_v: np.ndarray
    tension_n: np.ndarray
    goal_rows: list[dict] = field(default_factory=list)
    cycle_paths_deg: np.ndarray | None = None

    def cycle_starts(self) -> list[float]:
        """When each cycle's first segment began (s), in cycle order."""
        starts: dict[int, float] = {}
        for seg in self.log.segments:
            starts[seg.cycle] = min(seg.t_start_s, starts.get(seg.cycle, np.inf))
        return [starts[c] for c in sorted(starts)]


def _planned_codes(job: Job, log: GoLog, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Planned DC joint codes at ``times`` and whether a segment was running.

    Between segments (wrist and gripper commands) the plan holds the last segment's end;
    before GO's first segment (SELFADJ) it is NaN.
    """
    planned = np.full((times.size, 3), np.nan)
    moving = np.zeros(times.size, dtype=bool)
    hold_from, hold = 0, None
    for seg in sorted(log.segments, key=lambda r: r.t_start_s):
        coef = job.sections[seg.section].coef[seg.segment]
        t0, dur = seg.t_start_s, seg.duration_s
        a = int(np.searchsorted(times, t0, side="left"))
        b = int(np.searchsorted(times, t0 + dur, side="right"))
        if hold is not None:
            planned[hold_from:a] = hold
        tm = (times[a:b] - t0) * 1000.0
        planned[a:b] = (tm[:, None] ** np.arange(6.0)) @ coef.T
        moving[a:b] = True
        hold = (coef * (dur * 1000.0) ** np.arange(6.0)).sum(axis=1)
        hold_from = b
    if hold is not None:
        planned[hold_from:] = hold
    return planned, moving


def load_job(path: str | os.PathLike) -> Job:
    """Read a job file and check its planned path against the joints' ranges.

    A hand-edited job can pass the reader (every point in range) and still swing past a
    stop between its points; that is refused here, naming the file, section and joint.
    """
    job = read_job(path)
    try:
        check_path_range(job)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return job


def replay(
    job: Job | str | os.PathLike,
    *,
    twin=None,
    cycles: int = 5,
    trace_rate_hz: float = 200.0,
    progress: Callable[[int, int], None] | None = None,
    console: Console | None = None,
    dwell_s: float | None = DEFAULT_DWELL_S,
    on_twin: Callable[[Twin], None] | None = None,
) -> tuple[ReplayResult, object]:
    """Run GO for ``cycles`` cycles on ``twin`` (a fresh one if None) and measure it.

    Parameters
    ----------
    job
        The job, or the path of a job file (:func:`load_job`).
    twin
        The twin (a fresh one, ALIGNed first, when ``None``).
    cycles
        GO's cycles, an integer >= 1.
    trace_rate_hz
        The trace's sampling rate (Hz).
    progress
        ``progress(done, total)`` as GO's cycles go.
    console
        The operator's console (a lab assistant's when ``None``).
    dwell_s
        The dwell at goal points (s; ``None``: GO's own).
    on_twin
        Called with the twin before anything runs on it (on a fresh twin, before the
        initializing stage's ALIGN): where a live view attaches to stream the whole run.

    Returns
    -------
    result, twin
        The :class:`ReplayResult` (angles in °, times in s) and the twin.
    """
    if isinstance(cycles, bool) or int(cycles) != cycles or cycles < 1:
        raise ValueError(f"cycles must be an integer >= 1 for a measured replay, got {cycles!r}")
    job = load_job(job) if not isinstance(job, Job) else job
    check_path_range(job)
    twin, result, trace, wall = _run_go(
        job, twin, int(cycles), trace_rate_hz, progress, console, dwell_s, on_twin
    )
    return _measure(job, twin, result, trace, wall), twin


def _measure(job: Job, twin, result, trace, wall: float) -> ReplayResult:
    """The replay's figures (see the module docstring) from GO's log and the trace."""
    from twin.trace import qpos_of

    times = trace.times.copy()
    # degrees per pot volt, from the compiled model through the arm (no second copy)
    k = np.degrees(1.0 / np.array([twin.arm.pot_v_per_rad(i) for i in range(3)]))
    executed = np.column_stack([trace.column(f"{j}/pot_v") for j in DC_JOINTS]) * k
    planned_codes, moving = _planned_codes(job, result.log, times)
    planned = planned_codes / CODES_PER_VOLT * k
    counters = np.column_stack(
        [trace.column("wrist/pitch_counter"), trace.column("wrist/roll_counter")]
    )
    gpot = trace.column("gripper/pot_v").copy()
    rows, goal_err, wrist_err = _goal_rows(job, result.log, times, executed, counters, k)
    track = np.zeros(3)
    if moving.any():  # tracking during motion
        track = np.nanmax(np.abs(planned[moving] - executed[moving]), axis=0)
    paths, spread, first = _repeatability(result.log, times, executed, result.cycles)
    gripper_ok, labels = _check_gripper(job, result.log, times, gpot)
    summary = ReplaySummary(
        cycles=result.cycles,
        status=result.status,
        goal_error_deg=goal_err.tolist(),
        repeatability_rms_deg=spread.tolist(),
        first_cycle_rms_deg=first.tolist(),
        max_tracking_error_deg=track.tolist(),
        wrist_register_error=wrist_err.tolist(),
        wrist_ok=bool(np.all(wrist_err == 0)),
        gripper_ok=gripper_ok,
        gripper_events=labels,
        damage=bool(twin.arm.damaged),
        n_goal_visits=len(rows),
        n_commands=result.n_commands,
        sim_s=result.sim_s,
        wall_s=wall,
        command_sets_per_s=result.n_commands / wall if wall > 0 else float("nan"),
        realtime_factor=result.sim_s / wall if wall > 0 else float("nan"),
        hazards=motion_hazards(job)
        + [f"{h.message} (x{h.count}, first at {h.first_t_s:.3f} s)" for h in twin.host.hazards],
    )
    return ReplayResult(
        summary=summary,
        job=job,
        log=result.log,
        times=times,
        executed_deg=executed,
        planned_deg=planned,
        moving=moving,
        qpos=qpos_of(trace, twin.arm.model.nq),
        wrist_counters=counters,
        gripper_pot_v=gpot,
        tension_n=trace.column("string_tension_n").copy(),
        goal_rows=rows,
        cycle_paths_deg=paths,
    )


def _run_go(
    job: Job, twin, cycles: int, trace_rate_hz: float, progress, console, dwell_s, on_twin=None
):
    """GO on ``twin`` (a fresh, ALIGNed one if None) with the trace running; its wall time."""
    fresh = twin is None
    twin = twin if twin is not None else _new_twin()
    if on_twin is not None:
        on_twin(twin)
    console = console if console is not None else Console(on_pause=LabAssistant(twin).on_pause)
    if fresh:
        # the initializing stage first (TASROBOT.BAT, Fig. 7.2-1): ALIGN sets the wrist
        # reference, so the arm's wrist and the teach arm's (read by SELFADJ) agree
        align(twin.host, console)
    trace = twin.start_trace(trace_rate_hz)
    wall0 = _time.perf_counter()
    result = go(twin.host, job, console, cycles=cycles, progress=progress, dwell_s=dwell_s)
    wall = _time.perf_counter() - wall0
    twin.stop_trace()
    return twin, result, trace, wall


def _goal_rows(job: Job, log: GoLog, times, executed, counters, k):
    """Each goal-point visit as it was left: taught against executed, and the largest
    joint and wrist-register errors over all visits."""
    rows = []
    goal_err = np.zeros(3)
    wrist_err = np.zeros(2, dtype=int)
    for visit in log.goals:
        js = job.sections[visit.section]
        t_leave = visit.t_leave_s
        taught_deg = js.goal_points()[1] / CODES_PER_VOLT * k
        i = int(np.clip(np.searchsorted(times, t_leave, side="right") - 1, 0, times.size - 1))
        goal_err = np.maximum(goal_err, np.abs(executed[i] - taught_deg))
        wrist_taught = js.wrist[-1]
        wrist_err = np.maximum(wrist_err, np.abs(counters[i] - wrist_taught).astype(int))
        rows.append(
            {
                "cycle": visit.cycle,
                "section": visit.section,
                "t_arrive_s": visit.t_arrive_s,
                "t_leave_s": t_leave,
                "taught_deg": taught_deg.tolist(),
                "executed_deg": executed[i].tolist(),
                "wrist_register": counters[i].astype(int).tolist(),
                "wrist_taught": [int(v) for v in wrist_taught],
            }
        )
    return rows, goal_err, wrist_err


def _repeatability(log: GoLog, times, executed, n_cycles: int):
    """Every cycle sampled at the same fractions of each segment: the paths, the RMS spread
    of cycles 2.. about their mean, and the first cycle's RMS distance from it."""
    frac = (np.arange(50) + 0.5) / 50.0
    by_cycle: dict[int, list[np.ndarray]] = {}
    for seg in sorted(log.segments, key=lambda r: r.t_start_s):
        ts = seg.t_start_s + frac * seg.duration_s
        by_cycle.setdefault(seg.cycle, []).append(
            np.column_stack([np.interp(ts, times, executed[:, j]) for j in range(3)])
        )
    full = [np.vstack(v) for c, v in sorted(by_cycle.items()) if c < n_cycles]
    paths = np.array(full) if full and all(p.shape == full[0].shape for p in full) else None
    spread = np.full(3, np.nan)
    first = np.full(3, np.nan)
    if paths is not None and paths.shape[0] >= 3:
        steady = paths[1:]
        mean = steady.mean(axis=0)
        spread = np.sqrt(((steady - mean) ** 2).mean(axis=(0, 1)))
        first = np.sqrt(((paths[0] - mean) ** 2).mean(axis=0))
    return paths, spread, first


def _check_gripper(
    job: Job, log: GoLog, times: np.ndarray, gpot_v: np.ndarray
) -> tuple[bool, list[str]]:
    """Gripper actions at the right goal points, in order, and the jaws as taught."""
    n_sec = len(job.sections)
    expected: list[tuple[int, int, str]] = []
    for visit in log.goals:
        cyc, k = visit.cycle, visit.section
        now = job.sections[k].gripper
        last = (cyc, k) == (log.goals[-1].cycle, log.goals[-1].section)
        nxt = 0 if last else job.sections[(k + 1) % n_sec].gripper
        if now != nxt:
            if now != 0:
                expected.append((cyc, k, "close"))
            if nxt != 0:
                expected.append((cyc, k, "open"))
    actual = []
    labels = []
    goals = log.goals
    for ev in log.gripper:
        owner = None
        for visit in goals:
            if visit.t_arrive_s - 1e-9 <= ev.t_s <= visit.t_leave_s + 1e-9:
                owner = visit
                break
        actual.append((owner.cycle, owner.section, ev.action) if owner else (-1, -1, ev.action))
        where = (
            f"goal {owner.section + 1} of cycle {owner.cycle + 1}" if owner else "outside a goal"
        )
        labels.append(f"{ev.action} ({ev.pot_code}) at {where}")
    ok = actual == expected
    # the jaws during the segments: open sections at/above the taught opening, closed
    # sections start closed
    for seg in log.segments:
        g = job.sections[seg.section].gripper
        i = int(np.clip(np.searchsorted(times, seg.t_start_s), 0, times.size - 1))
        code = gpot_v[i] * CODES_PER_VOLT
        # pot volts in codes; GCLOSE stops at ADC code <= 0 (< 0.5), GOPEN at >= g (> g - 0.5)
        if g == 0 and seg.segment == 0 and code >= 1.0:
            ok = False
        if g > 0 and code < g - 1.0:
            ok = False
    return ok, labels
