"""The machine a bench ran on: its load, the cores the others left free, and the verdicts.

A speed figure only says something about the twin when it was measured with the cores
it needs: a wall time on a machine whose cores are taken by other jobs measures those
jobs. Around each group of figures ``tasrobot bench`` samples the machine twice
(:func:`sample_machine`: the 1-minute load of ``/proc/loadavg`` and, from two readings
of ``/proc/stat`` a short window apart while the bench itself sleeps, how many cores the
other processes kept busy). The group ran with the fewer free cores of the two samples.

:func:`judge` gives each figure with a target one of three verdicts: ``met``,
``missed``, or ``not judged`` with the reason, when the group had fewer free cores than
the figure needs (:data:`CORES_NEEDED`; a core counts as free when the others used less
than :data:`BUSY_SLACK` of it). A figure that is not judged does not fail the bench.

A wall time measures the machine's speed as well as the program: the same MJCF steps at
different speeds from one day, or one minute, to the next, and two busy processes slow
each other on a shared host in a way ``/proc/stat`` does not show. Around each group of
wall-time figures the bench probes the speed (:func:`probe_speed`: bare ``mj_step`` of
the arm, :class:`twin.cost.BareReference`, timed on the CPU clock alone and as two
processes at once). A wall-time figure (:data:`SPEED_BOUND`) that misses its target while
the machine ran slower than :data:`REFERENCE_REALTIME_FACTOR`, the speed the targets were
set at, is ``not judged`` when the figure scaled to that speed (:func:`at_reference_speed`)
meets it, the reason naming the speed; a miss at or above that speed, or one that the
scaled figure misses too, stays ``missed`` (docs/decisions.md#bench-machine-speed).
"""

from __future__ import annotations

import functools
import os
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

from records import Record

__all__ = [
    "BUSY_SLACK",
    "CORES_NEEDED",
    "MachineSample",
    "PROBE_SIM_S",
    "REFERENCE_REALTIME_FACTOR",
    "SPEED_BOUND",
    "SpeedProbe",
    "at_once",
    "at_reference_speed",
    "bare_probe",
    "probe_speed",
    "probed",
    "speed_figures",
    "read_cpu_seconds",
    "sample_machine",
    "judge",
    "tally",
]

#: The share of a core others may use while it still counts as free for a figure.
BUSY_SLACK = 0.25
#: Free cores a figure needs to be judged; figures not listed need one. Two-worker
#: figures (the sweep's speed-up and overhead, the three-joint identification on two
#: processes, the calibration) and the grey-box's short targets (its rollouts run on a
#: thread each) need both cores.
CORES_NEEDED = {
    "sweep_speedup_2_workers": 2,
    "sweep_overhead_pct": 2,
    "identification_wall_s": 2,
    "identification_cost_ratio": 2,
    "calibrate_wall_s": 2,
    "calibrate_check_wall_s": 2,
    "greybox_joint_wall_s": 2,
    "identify_joint_wall_s": 2,
}

#: Bare ``mj_step``'s real-time factor on one core (simulated s per CPU s, the measure of
#: :func:`probe_speed` and of the bench's ``physical_twin_bare_realtime_factor``) on the
#: two-core machine when the wall-time targets were set: the slowest it ran then
#: (docs/decisions.md#bench-machine-speed).
REFERENCE_REALTIME_FACTOR = 131.0
#: The wall-time figures, each with how it scales with the machine's speed: 1 for
#: seconds of the machine's work (slower machine, larger figure), -1 for a rate of it.
SPEED_BOUND = {
    "identification_wall_s": 1,
    "identification_greybox_wall_s": 1,
    "greybox_joint_wall_s": 1,
    "identify_joint_wall_s": 1,
    "rls_4095_ms": 1,
    "plan_50_points_ms": 1,
    "replay_command_sets_per_s": -1,
    "sweep_cluster_close_s": 1,
    "slider_step_ms": 1,
    "live_refused_connect_s": 1,
    "cli_help_s": 1,
    "calibrate_wall_s": 1,
    "calibrate_check_wall_s": 1,
}
#: Simulated seconds of each bare run of the speed probe.
PROBE_SIM_S = 30.0


@dataclass(frozen=True)
class SpeedProbe(Record):
    """The machine's speed as bare ``mj_step`` of the arm measured it.

    Attributes
    ----------
    one_core_realtime_factor
        Simulated seconds per CPU second of one process stepping alone.
    two_core_realtime_factor
        The same for each of two processes stepping at once (their mean).
    """

    one_core_realtime_factor: float
    two_core_realtime_factor: float

    @property
    def two_core_slowdown(self) -> float:
        """How much slower each of two processes at once steps than one alone."""
        return self.one_core_realtime_factor / self.two_core_realtime_factor

    derived = ("two_core_slowdown",)

    @staticmethod
    def faster(a: SpeedProbe, b: SpeedProbe) -> SpeedProbe:
        """Each factor the larger of ``a``'s and ``b``'s (a group's probes before and after:
        the speed least in favour of a miss's excuse)."""
        return SpeedProbe(
            max(a.one_core_realtime_factor, b.one_core_realtime_factor),
            max(a.two_core_realtime_factor, b.two_core_realtime_factor),
        )


@dataclass(frozen=True)
class MachineSample(Record):
    """The machine as one sample saw it.

    Attributes
    ----------
    load_1min
        The first field of ``/proc/loadavg`` (runnable tasks, 1-minute average).
    cpus
        Cores of the machine.
    others_busy_cores
        Cores other processes kept busy over the sample window (0..cpus).
    free_cores
        ``cpus - others_busy_cores``.
    """

    load_1min: float
    cpus: int
    others_busy_cores: float
    free_cores: float


def read_cpu_seconds(path: str = "/proc/stat") -> tuple[float, float]:
    """Busy and total CPU seconds of all cores since boot, from the ``cpu`` line.

    Parameters
    ----------
    path
        A file in ``/proc/stat``'s format.

    Returns
    -------
    tuple of float
        (busy, total) seconds: total less idle and iowait, and the sum of every field.
    """
    with open(path, encoding="ascii") as f:
        for line in f:
            if line.startswith("cpu "):
                ticks = [int(x) for x in line.split()[1:]]
                break
        else:
            raise ValueError(f"{path} has no 'cpu' line")
    hz = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    idle = ticks[3] + (ticks[4] if len(ticks) > 4 else 0)
    total = sum(ticks[:8])  # guest time is already inside user and nice
    return (total - idle) / hz, total / hz


def sample_machine(
    window_s: float = 0.5,
    *,
    stat_path: str = "/proc/stat",
    load_path: str = "/proc/loadavg",
    cpus: int | None = None,
    sleep: Callable[[float], None] = time.sleep,
) -> MachineSample:
    """How busy the other processes keep the machine, over ``window_s`` of this one's sleep.

    Parameters
    ----------
    window_s
        Sample window (s), > 0; this process sleeps through it.
    stat_path, load_path
        The ``/proc`` files to read (tests give fakes).
    cpus
        Cores of the machine; default ``os.cpu_count()``.
    sleep
        The sleep (tests give one that also advances the fake files).

    Returns
    -------
    MachineSample
    """
    if not window_s > 0:
        raise ValueError(f"window_s must be > 0, got {window_s}")
    cpus = int(cpus or os.cpu_count() or 1)
    busy0, total0 = read_cpu_seconds(stat_path)
    sleep(window_s)
    busy1, total1 = read_cpu_seconds(stat_path)
    span = total1 - total0
    share = (busy1 - busy0) / span if span > 0 else 0.0  # of all cores' time
    busy = min(float(cpus), max(0.0, share * cpus))
    with open(load_path, encoding="ascii") as f:
        load_1min = float(f.read().split()[0])  # /proc/loadavg: the 1-minute average first
    return MachineSample(load_1min, cpus, busy, cpus - busy)


@functools.cache
def bare_probe(sim_seconds: float = PROBE_SIM_S) -> Callable[[], float]:
    """One bare run of the arm for the speed probe: ``run() -> CPU s`` of
    ``sim_seconds`` of bare ``mj_step`` (:class:`twin.cost.BareReference`, from rest;
    the arm made once per process and length).

    Parameters
    ----------
    sim_seconds
        Simulated seconds per run, > 0.

    Returns
    -------
    callable
        ``run()``: the CPU seconds (this process's clock) of one run.
    """
    from twin.arm import Arm
    from twin.cost import BareReference

    if not sim_seconds > 0:
        raise ValueError(f"sim_seconds must be > 0, got {sim_seconds}")
    arm = Arm()
    bare, nsteps = BareReference.of_arm(arm), max(1, round(sim_seconds / arm.dt))
    return lambda: bare.seconds(nsteps, time.process_time)


def at_once(run: Callable[[], float], processes: int = 2) -> list[float]:
    """``run()`` in ``processes`` forked processes started together: each one's result.

    Parameters
    ----------
    run
        The work; returns a float (its CPU seconds).
    processes
        Processes at once, >= 1.

    Returns
    -------
    list of float
        Each process's ``run()``.
    """
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    barrier, results = ctx.Barrier(int(processes)), ctx.SimpleQueue()

    def child() -> None:
        try:
            barrier.wait(timeout=60.0)
            results.put(float(run()))
        except BaseException as exc:  # said to the parent, which waits for every result
            results.put(f"{type(exc).__name__}: {exc}")

    procs = [ctx.Process(target=child, daemon=True) for _ in range(int(processes))]
    for p in procs:
        p.start()
    out = [results.get() for _ in procs]
    for p in procs:
        p.join()
    failed = [x for x in out if isinstance(x, str)]
    if failed:
        raise RuntimeError(f"a speed probe's process failed: {failed[0]}")
    return out


def probe_speed(
    sim_seconds: float = PROBE_SIM_S, run: Callable[[], float] | None = None
) -> SpeedProbe:
    """The machine's speed now: bare ``mj_step`` alone, as two processes at once, and
    alone again (the one-core speed the mean of the two runs alone).

    Parameters
    ----------
    sim_seconds
        Simulated seconds each run steps (s), > 0.
    run
        One run, returning its CPU seconds (default :func:`bare_probe`; tests give fakes).

    Returns
    -------
    SpeedProbe
    """
    run = bare_probe(sim_seconds) if run is None else run
    before = run()
    pair = at_once(run, 2)
    alone = 0.5 * (before + run())  # on each side of the pair: the speed drifts meanwhile
    return SpeedProbe(sim_seconds / alone, sim_seconds / statistics.mean(pair))


def probed(probe: Callable[[], SpeedProbe], measure: Callable[[], object]) -> tuple:
    """``measure()`` between two probes of the machine's speed.

    Parameters
    ----------
    probe
        ``probe() -> SpeedProbe`` (:func:`probe_speed`).
    measure
        The measurement.

    Returns
    -------
    tuple
        ``(measure's result, the faster probe: SpeedProbe.faster)``.
    """
    before = probe()
    out = measure()
    return out, SpeedProbe.faster(before, probe())


def speed_figures(name: str, speed: SpeedProbe) -> dict:
    """The bench's figures of a probe around ``name`` (a group, or a figure measured
    alone): ``machine.<name>.one_core_realtime_factor`` and the rest of ``speed``.

    Parameters
    ----------
    name
        What was probed around.
    speed
        The probe.

    Returns
    -------
    dict
        Name -> value.
    """
    return {f"machine.{name}.{k}": v for k, v in speed.to_dict().items()}


def at_reference_speed(name: str, value: float, realtime_factor: float) -> float:
    """A wall-time figure as it would read at :data:`REFERENCE_REALTIME_FACTOR`.

    Parameters
    ----------
    name
        A figure of :data:`SPEED_BOUND`.
    value
        Its value as measured.
    realtime_factor
        The machine's one-core real-time factor when it was measured
        (:attr:`SpeedProbe.one_core_realtime_factor`).

    Returns
    -------
    float
        ``value`` times (``realtime_factor`` / reference) to the figure's power.
    """
    return float(value) * (realtime_factor / REFERENCE_REALTIME_FACTOR) ** SPEED_BOUND[name]


def _met(op: str, value: float, limit: float) -> bool:
    return float(value) <= limit if op == "<=" else float(value) >= limit


def _slow_machine(name: str, op: str, value, limit: float, speed: float | None) -> dict | None:
    """A miss's verdict on a machine slower than the reference, or None (not slower)."""
    if name not in SPEED_BOUND or speed is None or not speed < REFERENCE_REALTIME_FACTOR:
        return None
    scaled = at_reference_speed(name, value, speed)
    said = (
        f"bare MuJoCo ran at {speed:.0f}x real time, slower than the "
        f"{REFERENCE_REALTIME_FACTOR:g}x the targets were set at; {scaled:.4g} at that speed"
    )
    if _met(op, scaled, limit):
        return {"verdict": "not judged", "reason": said}
    return {"verdict": "missed", "reason": said + ", a miss there too"}


def judge(
    figures: dict,
    targets: dict,
    free_cores: dict[str, float],
    speeds: dict[str, float] | None = None,
) -> dict:
    """The verdict on each measured figure that has a target.

    Parameters
    ----------
    figures
        ``name: value`` as the bench measured them.
    targets
        ``name: (op, limit)``, op ``"<="`` or ``">="``.
    free_cores
        ``name: free cores`` the figure's group ran with (a missing name: judged).
    speeds
        ``name: one-core real-time factor`` of bare ``mj_step`` around the figure's
        group (:func:`probe_speed`; a missing name: judged at face value).

    Returns
    -------
    dict
        ``name: {"target": "<= 5", "verdict": "met" | "missed" | "not judged",
        "reason": str}`` (the reason empty unless not judged, or a wall-time figure's
        miss on a machine slower than the reference).
    """
    speeds = speeds or {}
    out = {}
    for name, (op, limit) in targets.items():
        value = figures.get(name)
        if isinstance(value, bool) or not isinstance(value, int | float):
            continue
        need = CORES_NEEDED.get(name, 1)
        free = free_cores.get(name, float(need))
        entry = {"target": f"{op} {limit:g}", "verdict": "", "reason": ""}
        if free + BUSY_SLACK < need:
            entry["verdict"] = "not judged"
            entry["reason"] = f"needs {need} free core(s), ran with {free:.1f}"
        elif _met(op, value, limit):
            entry["verdict"] = "met"
        else:
            entry["verdict"] = "missed"
            entry.update(_slow_machine(name, op, value, limit, speeds.get(name)) or {})
        out[name] = entry
    return out


def tally(verdicts: dict) -> str:
    """The bench's closing line: how many targets were met, missed and not judged.

    Parameters
    ----------
    verdicts
        :func:`judge`'s result.

    Returns
    -------
    str
        ``targets: N met, M missed, K not judged``.
    """
    counts = {v: 0 for v in ("met", "missed", "not judged")}
    for entry in verdicts.values():
        counts[entry["verdict"]] += 1
    return "targets: " + ", ".join(f"{n} {v}" for v, n in counts.items())
