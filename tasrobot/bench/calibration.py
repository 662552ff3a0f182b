"""The calibration's figures for ``tasrobot bench``: the waits of ``tasrobot calibrate``.

* ``calibrate_wall_s`` - ``tasrobot calibrate --json`` at its defaults (the three DC
  joints from the model's own numbers, three rounds at most, one pass) on an embedded
  Dask cluster of two workers. Target <= 60 s on two free cores.
* ``calibrate_check_wall_s`` - ``tasrobot calibrate --check --json``'s measurement of
  every figure on the committed model (`calibration.check.check`) on two workers: the
  median of `CHECK_RUNS` runs, beside each run's wall. Target <= 15 s.

Each is the command run as a user runs it (:func:`command_wall`): in a process of its
own, from its start to its exit, its imports and the cluster's start and close included.
:func:`command_timeline` runs ``tasrobot calibrate --check`` the same way with its tasks
stamped: when the first began after the command's start, the span, and the command's
own CPU.
:func:`check_timeline` runs the check's tasks with each one's worker, start, wall and CPU
seconds recorded (the profile of the check, docs/measurements/calibration_time.md).
"""

from __future__ import annotations

import os
import statistics
import time
from dataclasses import dataclass, replace

__all__ = [
    "CHECK_RUNS",
    "PhysicsFloor",
    "Stamp",
    "Timed",
    "bare_cpu_per_s",
    "bench_calibration",
    "check_timeline",
    "command_timeline",
    "command_wall",
    "physics_floor",
    "worker_cpu_s",
]

#: Runs of ``tasrobot calibrate --check`` behind ``calibrate_check_wall_s`` (their median).
CHECK_RUNS = 3


def command_wall(argv: list[str]) -> tuple[float, dict]:
    """``tasrobot ARGV`` (a ``--json`` command) in a process of its own: its wall from
    start to exit, and its document.

    Parameters
    ----------
    argv
        The command's arguments after ``tasrobot``, ``--json`` among them.

    Returns
    -------
    tuple
        ``(wall_s, document)``: seconds from the start to the exit, the parsed output.
    """
    import json
    import subprocess
    import sys

    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-m", "tasrobot.cli", *argv], capture_output=True, text=True, check=True
    )
    return time.perf_counter() - t0, json.loads(out.stdout)


def command_timeline(workers: int = 2) -> dict:
    """``tasrobot calibrate --check --json`` in a process of its own with its tasks
    stamped (`Timed`), each time from the moment this process started it.

    Parameters
    ----------
    workers
        Its ``--workers`` (>= 2: the stamps are the cluster's tasks).

    Returns
    -------
    dict
        ``first_task_s`` (the first task's start), ``last_task_s`` (the last one's end),
        ``exit_s`` (the command's end), ``span_s``, ``tasks``, ``tasks_cpu_s`` (the
        tasks' CPU in all), ``command_cpu_s`` (the command's process over the whole run,
        its imports included), all seconds.
    """
    import json
    import subprocess
    import sys

    start = f"_stamped_check({time.time()!r}, {int(workers)})"
    code = f"from tasrobot.bench.calibration import _stamped_check; {start}"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.splitlines()[-1])


def _stamped_check(t0: float, workers: int) -> None:
    """:func:`command_timeline`'s child: the command with `calibration.plan.dask_map`'s
    calls stamped, its output dropped, the timeline printed as one JSON line."""
    import contextlib
    import io
    import json

    from calibration import plan as plans
    from tasrobot.cli import main

    stamps, dask_map = [], plans.dask_map

    def stamped(client, done=None):
        run = dask_map(client, done)

        def timed(calls):
            out = run(_timed_calls(calls))
            stamps.extend({(s.pid, s.start): s for t in out for s in (*t.inputs, t)}.values())
            return [t.value for t in out]

        return timed

    plans.dask_map = stamped
    argv = ["calibrate", "--check", "--json", "--workers", str(workers)]
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            status = main(argv)
    finally:
        plans.dask_map = dask_map
    if status:
        raise SystemExit(status)
    end, first, last = time.time(), min(s.start for s in stamps), max(s.end for s in stamps)
    doc = {
        "first_task_s": first - t0,
        "last_task_s": last - t0,
        "exit_s": end - t0,
        "span_s": last - first,
        "tasks": len(stamps),
        "tasks_cpu_s": sum(s.cpu_s for s in stamps),
        "command_cpu_s": time.process_time(),
    }
    print(json.dumps(doc))


def bench_calibration(workers: int = 2, check_runs: int = CHECK_RUNS, probe=None) -> dict:
    """Wall time of the calibration and of its check on ``workers`` processes, each the
    command as a user runs it (:func:`command_wall`); the check's the median of
    ``check_runs`` runs (docs/decisions.md#calibrate-check-median).

    Parameters
    ----------
    workers
        Worker processes of each run's embedded cluster, >= 1.
    check_runs
        Runs of ``calibrate --check``, >= 1.
    probe
        ``probe() -> SpeedProbe`` (:func:`tasrobot.bench.machine.probe_speed`), run
        before and after the check's runs and the calibration's, or None: no probe.

    Returns
    -------
    dict
        ``calibrate_check_wall_s`` (the median run, s) beside every run's wall
        (``calibrate_check_wall_runs_s``) and their spread (100 (longest - shortest) /
        median, %), and ``calibrate_wall_s`` (s), with their figures' counts; with a
        probe, the machine's speed around each (``machine.<figure>.*``,
        :func:`tasrobot.bench.machine.speed_figures`).
    """
    from tasrobot.bench.machine import probed, speed_figures

    if int(check_runs) < 1:
        raise ValueError(f"check_runs must be >= 1, got {check_runs}")
    argv = ["calibrate", "--check", "--json", "--workers", str(workers)]
    cal_argv = ["calibrate", "--json", "--workers", str(workers)]
    speeds = {}

    def around(name: str, measure):
        if probe is None:
            return measure()
        out, speeds[name] = probed(probe, measure)
        return out

    runs = around(
        "calibrate_check_wall_s", lambda: [command_wall(argv) for _ in range(int(check_runs))]
    )
    walls = [wall for wall, _ in runs]
    check_s = statistics.median(walls)
    cal_s, cal = around("calibrate_wall_s", lambda: command_wall(cal_argv))
    out = {
        "calibrate_check_wall_s": check_s,
        "calibrate_check_wall_runs_s": walls,
        "calibrate_check_spread_pct": 100.0 * (max(walls) - min(walls)) / check_s,
        "calibrate_check_figures": len(runs[0][1]["figures"]),
        "calibrate_wall_s": cal_s,
        "calibrate_figures": len(cal["figures"]),
    }
    for name, speed in speeds.items():
        out.update(speed_figures(name, speed))
    return out


@dataclass(frozen=True)
class Stamp:
    """One task as it ran: its function's name, arguments shown, the worker's process id,
    its start and end (s, epoch) and CPU seconds; ``value`` its result."""

    name: str
    shown: str
    pid: int
    start: float
    end: float
    cpu_s: float
    value: object
    inputs: tuple


class Timed:
    """``fn`` run with a `Stamp` of the run (its `Stamp` arguments unwrapped first, and
    kept as ``inputs``); ``__wrapped__`` is ``fn`` (`calibration.plan.priority` reads it)."""

    def __init__(self, fn):
        self.__wrapped__ = fn

    def __eq__(self, other) -> bool:
        return isinstance(other, Timed) and other.__wrapped__ == self.__wrapped__

    def __hash__(self) -> int:
        return hash(self.__wrapped__)

    def __call__(self, *args) -> Stamp:
        # the inputs' values left behind: only the figures come back from the workers
        inputs = tuple(replace(a, value=None) for a in args if isinstance(a, Stamp))
        plain = tuple(a.value if isinstance(a, Stamp) else a for a in args)
        w0, c0 = time.time(), time.process_time()
        value = self.__wrapped__(*plain)
        w1, c1 = time.time(), time.process_time()
        fn = getattr(self.__wrapped__, "function", self.__wrapped__)  # a Task's function
        # the model path (first) left out; a shared record shown by its own arguments
        shown = [args[0].shown] if args and isinstance(args[0], Stamp) else []
        shown += [str(p) for p in plain[1:] if isinstance(p, str | float | tuple)]
        name = f"{fn.__module__}.{fn.__name__}"
        return Stamp(name, ", ".join(shown), os.getpid(), w0, w1, c1 - c0, value, inputs)


def worker_cpu_s(client) -> dict[str, float]:
    """CPU seconds each worker process of ``client``'s cluster has used so far.

    Parameters
    ----------
    client
        A ``distributed.Client``.

    Returns
    -------
    dict
        Worker address -> user + system CPU seconds of its process.
    """

    def own() -> float:
        import resource

        r = resource.getrusage(resource.RUSAGE_SELF)
        return r.ru_utime + r.ru_stime

    return client.run(own)


def _timed_calls(calls: list) -> list:
    from calibration import plan as plans

    def of(a):
        return plans.Of(Timed(a.fn), a.args) if isinstance(a, plans.Of) else a

    return [(Timed(fn), tuple(of(a) for a in args)) for fn, args in calls]


def check_timeline(joints: tuple[str, ...] | None = None, workers: int = 2) -> dict:
    """``tasrobot calibrate --check``'s tasks on an embedded cluster, each one stamped.

    Parameters
    ----------
    joints
        DC joints (None: all three).
    workers
        Worker processes, >= 1.

    Returns
    -------
    dict
        ``startup_s`` (the cluster's start, s), ``span_s`` (the first task's start to
        the last one's end, s), ``main_cpu_s`` (this process over the span), ``worker_cpu_s``
        (each worker process over the span) and ``stamps`` (every `Stamp`, the shared
        records once, in the order they started).
    """
    from calibration import WORKER_MODULES
    from calibration import plan as plans
    from calibration.check import check_plan
    from parallel.cluster import embedded_client
    from thesis import DC_JOINTS

    calls = [c for p in check_plan(joints or DC_JOINTS, None) for c in p.calls]
    t0 = time.perf_counter()
    with embedded_client(workers, preload=WORKER_MODULES) as client:
        startup = time.perf_counter() - t0
        before, c0 = worker_cpu_s(client), time.process_time()
        stamps = plans.dask_map(client)(_timed_calls(calls))
        main = time.process_time() - c0
        after = worker_cpu_s(client)
    every = {(s.pid, s.start): s for st in stamps for s in (*st.inputs, st)}
    ordered = sorted(every.values(), key=lambda s: s.start)
    return {
        "startup_s": startup,
        "span_s": max(s.end for s in ordered) - ordered[0].start,
        "main_cpu_s": main,
        "worker_cpu_s": [after[w] - before[w] for w in sorted(after)],
        "stamps": ordered,
    }


class _SimulatedTime:
    """Simulated seconds the twins and arms of this process run while it is active: each
    `twin.system.Twin.advance`'s seconds with each `twin.arm.Arm.step`,
    `twin.arm.Arm.ramp_until_moved` and `twin.arm.Arm.record_pot` made outside one (an
    experiment that drives the bare arm) at the arm's timestep, or, where more, the
    clocks of the arms made meanwhile (a compiled host loop steps its arm itself; a reset
    turns a clock back, so each count alone is a lower bound). Installed on the classes
    for the block, removed after it; :meth:`take` reads the count and starts the next."""

    def __init__(self) -> None:
        self._counted, self._depth, self._arms = 0.0, 0, []

    def take(self) -> float:
        """The simulated seconds since the last call (or the block's start)."""
        seconds = max(self._counted, sum(arm.time for arm in self._arms))
        self._counted, self._arms = 0.0, []
        return seconds

    def __enter__(self) -> _SimulatedTime:
        from twin.arm import Arm
        from twin.system import Twin

        self._saved = (Twin.advance, Arm.step, Arm.__init__, Arm.ramp_until_moved, Arm.record_pot)
        advance, step, init, ramp, record = self._saved
        clock = self

        def counted_advance(twin, seconds) -> None:
            clock._counted += float(seconds)
            clock._depth += 1
            try:
                advance(twin, seconds)
            finally:
                clock._depth -= 1

        def counted_step(arm, n: int = 1) -> None:
            if clock._depth == 0:
                clock._counted += n * arm.dt
            step(arm, n)

        def listed_init(arm, *args, **kwargs) -> None:
            init(arm, *args, **kwargs)
            clock._arms.append(arm)

        def counted_ramp(arm, i, sign, dv, count, move_rad):
            clock._depth += 1  # its steps on the Python reference are counted here
            try:
                s = ramp(arm, i, sign, dv, count, move_rad)
            finally:
                clock._depth -= 1
            if clock._depth == 0:
                clock._counted += (count if s is None else s) * arm.dt
            return s

        def counted_record(arm, *args):
            clock._depth += 1
            try:
                n = record(arm, *args)
            finally:
                clock._depth -= 1
            if clock._depth == 0:
                clock._counted += n * arm.dt
            return n

        Twin.advance, Arm.step, Arm.__init__ = counted_advance, counted_step, listed_init
        Arm.ramp_until_moved, Arm.record_pot = counted_ramp, counted_record
        return self

    def __exit__(self, *exc) -> None:
        from twin.arm import Arm
        from twin.system import Twin

        Twin.advance, Arm.step, Arm.__init__, *drives = self._saved
        Arm.ramp_until_moved, Arm.record_pot = drives


@dataclass(frozen=True)
class PhysicsFloor:
    """The physics the check needs: the simulated seconds of each kind of task (its
    function's name -> tasks, simulated s, CPU s run here one by one) and bare MuJoCo's
    CPU seconds per simulated second of the arm (`twin.cost.BareReference`)."""

    kinds: dict[str, tuple[int, float, float]]
    bare_cpu_per_s: float

    @property
    def simulated_s(self) -> float:
        """All the tasks' simulated seconds."""
        return sum(s for _, s, _ in self.kinds.values())

    @property
    def cpu_s(self) -> float:
        """Bare MuJoCo's CPU seconds for all of them (one core)."""
        return self.simulated_s * self.bare_cpu_per_s


def bare_cpu_per_s(simulated_s: float = 20.0, repeats: int = 3) -> float:
    """Bare ``mj_step``'s CPU seconds per simulated second of the project's arm (the best
    of ``repeats`` runs of ``simulated_s``).

    Parameters
    ----------
    simulated_s
        Simulated seconds per run.
    repeats
        Runs, >= 1.

    Returns
    -------
    float
        CPU seconds per simulated second.
    """
    from tasrobot.bench.machine import bare_probe

    run = bare_probe(simulated_s)
    return min(run() for _ in range(repeats)) / simulated_s


def physics_floor(joints: tuple[str, ...] | None = None) -> PhysicsFloor:
    """The check's tasks run here one by one, each one's simulated seconds counted, and
    bare MuJoCo's cost of a simulated second (:func:`bare_cpu_per_s`).

    Parameters
    ----------
    joints
        DC joints (None: all three).

    Returns
    -------
    PhysicsFloor
        Per kind of task: tasks, simulated s, CPU s; bare CPU s per simulated s.
    """
    from calibration import plan as plans
    from calibration.check import check_plan
    from thesis import DC_JOINTS

    calls = [c for p in check_plan(joints or DC_JOINTS, None) for c in p.calls]
    kinds: dict[str, tuple[int, float, float]] = {}
    with _SimulatedTime() as sim:
        c0 = time.process_time()
        for fn, _, _, _ in plans.serial_runs(calls):
            c1 = time.process_time()
            n, s, c = kinds.get(fn.__name__, (0, 0.0, 0.0))
            kinds[fn.__name__] = (n + 1, s + sim.take(), c + c1 - c0)
            c0 = time.process_time()
    return PhysicsFloor(kinds, bare_cpu_per_s())
