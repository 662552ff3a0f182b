"""Measurement topic ``calibration_time``: where ``tasrobot calibrate``'s time goes (§4.7, ch. 5).

The profile of the calibration's waits (docs/decisions.md#calibration-in-a-minute), so
that whoever speeds it up next starts from numbers: ``tasrobot calibrate --check``'s
experiments on an embedded cluster of two workers
(:func:`tasrobot.bench.calibration.check_timeline`), each task with the worker that ran
it, its start, wall and CPU seconds; the cluster's start-up, each worker's CPU over the
run, this process's, and the floor (the tasks' CPU seconds over the two workers); then
``tasrobot calibrate`` at its defaults (from the committed model's numbers): each
joint's evaluations and wall time. Also the check's physics floor (each kind of task's
simulated seconds times bare ``mj_step``'s CPU per simulated second,
:func:`tasrobot.bench.calibration.physics_floor`) and the command itself run as a user
runs it (its wall from start to exit, beside the machine's load, and its timeline: the
first task's start, the span, its own process's CPU,
:func:`tasrobot.bench.calibration.command_timeline`). Run by ``make measurements``
(``python -m tasrobot.measurements --only calibration_time``).
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable

__all__ = [
    "WORKERS",
    "check_rows",
    "command_rows",
    "command_timeline_rows",
    "descendants_cpu_s",
    "floor_rows",
    "measure",
    "task_rows",
]

#: Worker processes of the runs measured (the machine's two cores).
WORKERS = 2


def check_rows(timeline: dict) -> list[list]:
    """The check's summary: ``[quantity, value]`` rows of a `check_timeline` result.

    Parameters
    ----------
    timeline
        :func:`tasrobot.bench.calibration.check_timeline`'s result.

    Returns
    -------
    list of list
        Start-up, span, the tasks' CPU and its floor on the workers, each worker's CPU
        and idle share, this process's CPU (seconds).
    """
    stamps, span = timeline["stamps"], timeline["span_s"]
    task_cpu = sum(s.cpu_s for s in stamps)
    rows = [
        ["load average at the start", timeline.get("load", "")],
        ["cluster start-up (s)", timeline["startup_s"]],
        ["tasks: first start to last end (s)", span],
        ["tasks", len(stamps)],
        ["tasks' CPU in all (s)", task_cpu],
        [f"floor: tasks' CPU over {WORKERS} workers (s)", task_cpu / WORKERS],
        ["longest task's CPU (s)", max(s.cpu_s for s in stamps)],
        ["this process's CPU over the tasks (s)", timeline["main_cpu_s"]],
    ]
    pids = sorted({s.pid for s in stamps})
    for i, pid in enumerate(pids):
        mine = [s for s in stamps if s.pid == pid]
        busy = sum(s.end - s.start for s in mine)
        rows.append(
            [f"worker {i}: tasks, busy wall share of the span", f"{len(mine)}, {busy / span:.2f}"]
        )
    for i, cpu in enumerate(timeline["worker_cpu_s"]):
        rows.append([f"worker process {i}: CPU over the run (s)", cpu])
    rows.append(
        ["child processes' CPU, start-up included (s)", timeline.get("descendants_cpu_s", "")]
    )
    return rows


def task_rows(stamps: list) -> list[list]:
    """Each task as it ran: ``[task, arguments, worker, start_s, wall_s, cpu_s]`` (workers
    numbered by process id; start after the first task's, s).

    Parameters
    ----------
    stamps
        The `tasrobot.bench.calibration.Stamp` s of the tasks, in the order they started.

    Returns
    -------
    list
        One row per stamp, in their order.
    """
    pids = sorted({s.pid for s in stamps})
    t0 = stamps[0].start
    return [
        [s.name, s.shown, pids.index(s.pid), s.start - t0, s.end - s.start, s.cpu_s] for s in stamps
    ]


def floor_rows(floor, workers: int = WORKERS) -> list[list]:
    """The physics floor's rows: ``[task, tasks, simulated_s, cpu_s, bare_cpu_s, ratio]``
    per kind of task (longest simulated first), then the totals and the floor on
    ``workers``.

    Parameters
    ----------
    floor
        A :class:`tasrobot.bench.calibration.PhysicsFloor`.
    workers
        Workers the floor is shared by.

    Returns
    -------
    list of list
        The rows; ``ratio`` is the CPU over bare MuJoCo's for the same simulated time.
    """
    per = floor.bare_cpu_per_s
    rows = []
    for name, (n, sim, cpu) in sorted(floor.kinds.items(), key=lambda kv: -kv[1][1]):
        bare = sim * per
        rows.append([name, n, sim, cpu, bare, cpu / bare if bare > 0 else ""])
    cpu = sum(c for _, _, c in floor.kinds.values())
    rows.append(
        [
            "all",
            sum(n for n, _, _ in floor.kinds.values()),
            floor.simulated_s,
            cpu,
            floor.cpu_s,
            cpu / floor.cpu_s,
        ]
    )
    rows.append(
        [
            f"floor on {workers} workers (bare CPU s over {workers})",
            "",
            "",
            "",
            floor.cpu_s / workers,
            "",
        ]
    )
    rows.append(["bare mj_step: CPU s per simulated s", "", "", "", per, ""])
    return rows


def command_rows(runs: int = 2, workers: int = WORKERS) -> list[list]:
    """``tasrobot calibrate --check --json`` run ``runs`` times as a user runs it: each
    run's wall from start to exit and the wall it reports, beside the load at its start.

    Parameters
    ----------
    runs
        Runs of the command.
    workers
        Its ``--workers``.

    Returns
    -------
    list of list
        ``[run, load at the start, wall to exit (s), reported wall_s]`` per run.
    """
    from tasrobot.bench.calibration import command_wall

    rows = []
    for i in range(runs):
        load = os.getloadavg()[0]
        wall, doc = command_wall(["calibrate", "--check", "--json", "--workers", str(workers)])
        rows.append([i + 1, load, wall, doc["wall_s"]])
    return rows


def command_timeline_rows(timeline: dict, load: float) -> list[list]:
    """The command's own timeline (:func:`tasrobot.bench.calibration.command_timeline`)
    as ``[quantity, value]`` rows.

    Parameters
    ----------
    timeline
        Its result.
    load
        The 1-minute load average at its start.

    Returns
    -------
    list of list
        The load, the first task's start, the span, the tasks' CPU and its floor over
        the workers, the command's end and its own process's CPU (seconds).
    """
    return [
        ["load average at the start", load],
        ["first task's start after the command's (s)", timeline["first_task_s"]],
        ["tasks: first start to last end (s)", timeline["span_s"]],
        ["tasks", timeline["tasks"]],
        ["tasks' CPU in all, the workers' imports included (s)", timeline["tasks_cpu_s"]],
        [f"floor: tasks' CPU over {WORKERS} workers (s)", timeline["tasks_cpu_s"] / WORKERS],
        ["the command's exit after its start (s)", timeline["exit_s"]],
        ["the command's process: CPU over the whole run (s)", timeline["command_cpu_s"]],
    ]


def descendants_cpu_s(fn: Callable[[], object], every_s: float = 0.2) -> tuple[object, float]:
    """``fn()`` and the CPU seconds its child processes and theirs used meanwhile (the
    cluster's workers are the fork server's children), sampled every ``every_s``.

    Parameters
    ----------
    fn
        The work.
    every_s
        Sampling period, s (a process's last interval before it ends is lost).

    Returns
    -------
    tuple
        ``fn``'s result and the descendants' user + system CPU seconds.
    """
    import psutil

    me, seen, stop = psutil.Process(os.getpid()), {}, threading.Event()

    def sample() -> None:
        while not stop.wait(every_s):
            for p in me.children(recursive=True):
                try:
                    t = p.cpu_times()
                except psutil.Error:
                    continue
                seen[p.pid] = t.user + t.system

    thread = threading.Thread(target=sample, daemon=True)
    thread.start()
    try:
        out = fn()
    finally:
        stop.set()
        thread.join()
    return out, sum(seen.values())


def _calibrate_rows() -> list[list]:
    from calibration import fit

    load = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    cal, workers = descendants_cpu_s(lambda: fit.calibrate(workers=WORKERS))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rows = [[f.joint, f.evaluations, f.wall_s] for f in cal.fits]
    kept = cal.text == fit.model_text()
    return rows + [
        ["all: wall s", f"load {load:.2f} at the start; text kept byte for byte: {kept}", wall],
        ["all: CPU s of this process, of the workers", "", f"{cpu:.3g}, {workers:.3g}"],
    ]


def _command_sections() -> list:
    """The two sections of the command as a user runs it: its walls, its timeline."""
    from tasrobot.bench.calibration import command_timeline
    from tasrobot.measurements import Section

    commands = command_rows()
    load = os.getloadavg()[0]
    own = command_timeline_rows(command_timeline(WORKERS), load)
    return [
        Section(
            "Calibration check as a user runs it",
            "`tasrobot calibrate --check --json` in a process of its own, on two workers: "
            "its wall from start to exit (imports and the cluster's start-up included) and "
            "the wall it reports, beside the 1-minute load average at its start (2 cores).",
            ["run", "load", "wall_to_exit_s", "wall_s"],
            commands,
        ),
        Section(
            "Calibration check as a user runs it: its timeline",
            "`tasrobot calibrate --check --json` in a process of its own on two workers, "
            "its tasks stamped: when the first started after the command did (its imports "
            "and the cluster's start before it), the tasks' span and CPU, the command's "
            "exit and its own process's CPU over the whole run "
            "(docs/decisions.md#calibration-start-up).",
            ["quantity", "value"],
            own,
        ),
    ]


def measure() -> list:
    """The topic's sections (:class:`tasrobot.measurements.Section`).

    Returns
    -------
    list of Section
        The check on two workers (summary, tasks), its physics floor, the command as a
        user runs it, the calibration's evaluations.
    """
    from tasrobot.bench.calibration import check_timeline, physics_floor
    from tasrobot.measurements import Section

    commands = _command_sections()

    load = os.getloadavg()[0]
    timeline, cpu = descendants_cpu_s(lambda: check_timeline(workers=WORKERS))
    timeline["load"], timeline["descendants_cpu_s"] = load, cpu
    return [
        Section(
            "Calibration check on two workers",
            "`tasrobot calibrate --check`'s tasks on an embedded cluster of two workers, "
            "handed out longest first (`calibration.plan.LONGEST_FIRST`); seconds of wall "
            "and CPU time. On two idle cores the check's wall is the start-up plus the "
            "span; on a loaded machine, the floor and the longest task bound it.",
            ["quantity", "value"],
            check_rows(timeline),
        ),
        Section(
            "Calibration check: its tasks as they ran",
            "Each task (a shared §4.7 record once), the worker that ran it, its start "
            "after the first task's and its wall and CPU seconds.",
            ["task", "arguments", "worker", "start_s", "wall_s", "cpu_s"],
            task_rows(timeline["stamps"]),
        ),
        Section(
            "Calibration check: its physics floor",
            "Each kind of the check's tasks run here one by one: tasks, simulated seconds "
            "(the twins' advance, the bare arm's steps, or the arms' clocks where more), "
            "CPU seconds, bare `mj_step`'s CPU seconds for the same simulated time "
            "(`twin.cost.BareReference`) and the ratio of the two. The floor is what "
            "two workers need however the rest is cut.",
            ["task", "tasks", "simulated_s", "cpu_s", "bare_cpu_s", "ratio"],
            floor_rows(physics_floor()),
        ),
        *commands,
        Section(
            "Calibration from the committed model's numbers",
            "`tasrobot calibrate` at its defaults on two workers: each joint's evaluations "
            "(full experiment sets) and wall seconds; whether the model text came back "
            "byte for byte.",
            ["joint", "evaluations", "wall_s"],
            _calibrate_rows(),
        ),
    ]
