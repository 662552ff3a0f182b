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
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass

from records import Record

__all__ = [
    "BUSY_SLACK",
    "CORES_NEEDED",
    "MachineSample",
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


def judge(figures: dict, targets: dict, free_cores: dict[str, float]) -> dict:
    """The verdict on each measured figure that has a target.

    Parameters
    ----------
    figures
        ``name: value`` as the bench measured them.
    targets
        ``name: (op, limit)``, op ``"<="`` or ``">="``.
    free_cores
        ``name: free cores`` the figure's group ran with (a missing name: judged).

    Returns
    -------
    dict
        ``name: {"target": "<= 5", "verdict": "met" | "missed" | "not judged",
        "reason": str}`` (the reason empty unless not judged).
    """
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
        else:
            ok = float(value) <= limit if op == "<=" else float(value) >= limit
            entry["verdict"] = "met" if ok else "missed"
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
