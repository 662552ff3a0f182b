"""``tasrobot bench``: the performance figures ``make bench`` prints.

One ``name: value`` line per figure (``--json``: one object). Each cost is measured in
the same run as its reference (bare ``mujoco.mj_step`` on the same model), so the ratios
do not depend on how fast this machine is today. The targets:

- ``physical_twin_cost_ratio`` <= 1.25 (the arm over bare MuJoCo);
- ``full_twin_cost_ratio`` <= 1.15 (boards and physics over bare MuJoCo);
- ``identification_wall_s`` <= 30 (the three-joint §4.7 identification);
- ``identification_cost_ratio`` <= 1.2 (that identification's wall time over bare MuJoCo's
  for the simulated time of its experiments, measured in the same run);
- ``identification_greybox_wall_s`` <= 30 (``identify``'s grey-box stage on the body's
  §4.7 record, every start it runs, on one free core) and
  ``greybox_joint_wall_s`` <= 5 (the same stage on two);
- ``identify_joint_wall_s`` <= 15 (the default ``tasrobot identify --joint body``: the
  experiments, the black-box, the grey-box and the validation; two free cores);
- ``rls_4095_ms`` <= 50;
- ``plan_50_points_ms`` <= 5;
- ``replay_command_sets_per_s`` >= 10,000;
- ``replay_cost_ratio`` <= 1.8 (a GO replay over bare MuJoCo, same simulated time);
- ``sweep_speedup_2_workers`` >= 1.7 and ``sweep_overhead_pct`` <= 5 (16 identification
  runs on Dask, two workers against one; needs two free cores);
- ``sweep_cluster_close_s`` <= 5 (closing the engine's embedded cluster);
- ``slider_step_ms`` <= 500 (one 8 s elbow step on the §5.4 loop model, a slider's redraw);
- ``live_refused_connect_s`` <= 10 (``--connect`` to a port nobody listens on: refused
  before the run);
- ``cli_help_s`` <= 0.3 (``tasrobot --help``, a fresh interpreter each time);
- ``realtime_abs_error_pct`` <= 2 (``--realtime 1`` over 30 s simulated: how far the
  wall time is from 30 s; this group takes 30 s of wall time by design);
- ``calibrate_wall_s`` <= 60 and ``calibrate_check_wall_s`` <= 15 (``tasrobot calibrate``
  and ``--check`` on two workers).

The machine (:mod:`tasrobot.bench.machine`): before and after each group the bench
samples the load and the cores other processes keep busy, and prints them with the
group's figures (``machine.<group>.*``). A figure whose group ran with fewer free cores
than it needs is "not judged", with the reason, instead of failing; the closing line
counts the targets met, missed and not judged. The exit code is 1 only when a judged
target is missed.

Around each group of wall-time figures (`PROBED`; the calibration's two waits each
apart) the bench also probes the machine's speed
(:func:`tasrobot.bench.machine.probe_speed`: bare ``mj_step`` of the arm alone and
as two processes at once, ``machine.<group>.one_core_realtime_factor`` and
``.two_core_realtime_factor``) and reports each wall-time figure scaled to the speed the
targets were set at beside it (``<name>_at_reference_speed``). A wall-time figure that
misses its target on a machine slower than that speed, and meets it scaled, is not
judged, the reason naming the speed (docs/decisions.md#bench-machine-speed).
"""

from __future__ import annotations

import math
import sys
from typing import NamedTuple

from tasrobot.output import print_json, progress_enabled

TARGETS = {
    "physical_twin_cost_ratio": ("<=", 1.25),
    "full_twin_cost_ratio": ("<=", 1.15),
    "identification_wall_s": ("<=", 30.0),
    "identification_cost_ratio": ("<=", 1.2),
    "identification_greybox_wall_s": ("<=", 30.0),
    "greybox_joint_wall_s": ("<=", 5.0),
    "identify_joint_wall_s": ("<=", 15.0),
    "rls_4095_ms": ("<=", 50.0),
    "plan_50_points_ms": ("<=", 5.0),
    "replay_command_sets_per_s": (">=", 10_000.0),
    "realtime_abs_error_pct": ("<=", 2.0),
    "replay_cost_ratio": ("<=", 1.8),
    "sweep_speedup_2_workers": (">=", 1.7),
    "sweep_overhead_pct": ("<=", 5.0),
    "sweep_cluster_close_s": ("<=", 5.0),
    "slider_step_ms": ("<=", 500.0),
    "live_refused_connect_s": ("<=", 10.0),
    "cli_help_s": ("<=", 0.3),
    "calibrate_wall_s": ("<=", 60.0),
    "calibrate_check_wall_s": ("<=", 15.0),
}

GROUPS = (
    "physical", "full", "identification", "trajectory", "sweep", "interactive", "cli",
    "realtime", "calibration",
)  # fmt: skip

#: The groups that measure wall-time figures (`tasrobot.bench.machine.SPEED_BOUND`): the
#: machine's speed is probed before and after each. The calibration group probes around
#: each of its two waits itself (:func:`tasrobot.bench.calibration.bench_calibration`).
PROBED = ("identification", "trajectory", "sweep", "interactive", "cli")


#: The command's line in ``tasrobot --help``.
HELP = "measure the twin's cost against bare MuJoCo and the workbench's speed"


def add_arguments(p) -> None:
    p.add_argument(
        "--only",
        default=",".join(GROUPS),
        help=f"comma-separated subset of {','.join(GROUPS)} (default: all)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")


def merge_figures(prefix: str, d: dict, out: dict) -> None:
    """Add the scalar figures of ``d`` to ``out``, each name starting with ``prefix``.

    Parameters
    ----------
    prefix
        What each name starts with (added where a key does not already start with it).
    d
        The figures, nested dicts flattened to ``outer.inner`` names.
    out
        Where the figures go (name → bool, number, string or None); other values are
        left out.
    """
    for key, value in d.items():
        name = key if key.startswith(prefix) else prefix + key
        if isinstance(value, dict):
            merge_figures(name + ".", value, out)
        elif isinstance(value, bool | int | float | str) or value is None:
            out[name] = value


def cli_help_seconds(repeats: int = 5) -> float:
    """Median wall time (s) of ``tasrobot --help`` in a fresh interpreter."""
    import statistics
    import subprocess
    import time
    from pathlib import Path

    script = Path(sys.executable).with_name("tasrobot")
    cmd = [str(script)] if script.is_file() else [sys.executable, "-m", "tasrobot.cli"]
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([*cmd, "--help"], capture_output=True, check=True)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _physical() -> dict:
    from twin.cost import bench_physical_twin

    return _flat("physical_twin_", bench_physical_twin().to_dict())


def _full() -> dict:
    from twin.cost import bench_full_twin

    return _flat("full_twin_", bench_full_twin())


def _identification() -> dict:
    from tasrobot.bench.identification import run_bench

    return _flat("", run_bench())


def _trajectory() -> dict:
    from tasrobot.bench.trajectory import bench_trajectory

    b = bench_trajectory()
    return {
        **_flat("", {k: v for k, v in b.items() if "mujoco" not in k}),
        **_flat("replay_", {k: v for k, v in b.items() if "mujoco" in k}),
    }


def _sweep() -> dict:
    from tasrobot.bench.sweep import bench_sweep, cluster_close_s

    return {**_flat("", bench_sweep()), "sweep_cluster_close_s": cluster_close_s()}


def _interactive() -> dict:
    from tasrobot.bench.interactive import bench_interactive

    return _flat("", bench_interactive())


def _cli() -> dict:
    return {"cli_help_s": cli_help_seconds()}


def _realtime() -> dict:
    from viz.live import bench_realtime

    return _flat("realtime_", bench_realtime())


def _calibration() -> dict:
    from tasrobot.bench.calibration import bench_calibration
    from tasrobot.bench.machine import probe_speed

    return _flat("", bench_calibration(probe=probe_speed))


#: Each group's measurement, in ``GROUPS`` order: a function returning its flat figures.
MEASURE = {
    "physical": _physical,
    "full": _full,
    "identification": _identification,
    "trajectory": _trajectory,
    "sweep": _sweep,
    "interactive": _interactive,
    "cli": _cli,
    "realtime": _realtime,
    "calibration": _calibration,
}


def _flat(prefix: str, d: dict) -> dict:
    out: dict = {}
    merge_figures(prefix, d, out)
    return out


def verdicts(
    figures: dict,
    free_cores: dict[str, float] | None = None,
    speeds: dict[str, float] | None = None,
) -> dict:
    """Each measured figure that has a target: ``{"target", "verdict", "reason"}``
    (:func:`tasrobot.bench.machine.judge`; ``free_cores`` and ``speeds`` per figure,
    default all judged at face value)."""
    from tasrobot.bench.machine import judge

    return judge(figures, TARGETS, free_cores or {}, speeds)


def _print_lines(figures: dict, verdict: dict) -> None:
    for name, value in figures.items():
        if isinstance(value, float):
            text = f"{value:.6g}" if math.isfinite(value) else str(value)
        else:
            text = str(value)
        mark = ""
        if name in verdict:
            v = verdict[name]
            said = {"met": "met", "missed": "NOT met"}.get(v["verdict"], "not judged")
            reason = f": {v['reason']}" if v["reason"] else ""
            mark = f"   (target {v['target']}: {said}{reason})"
        sys.stdout.write(f"{name}: {text}{mark}\n")


class Measured(NamedTuple):
    """One group's figures, and what the machine gave it: the fewer free cores of its
    two samples, and the one-core speed each wall-time figure was measured at (by name;
    a figure not probed is absent)."""

    figures: dict
    free_cores: float
    speeds: dict[str, float]


def _with_scaled(figures: dict, speeds: dict[str, float]) -> dict:
    """``figures`` with each probed wall-time figure followed by itself at the reference
    speed."""
    from tasrobot.bench.machine import at_reference_speed

    out = {}
    for name, value in figures.items():
        out[name] = value
        if name in speeds:
            out[f"{name}_at_reference_speed"] = at_reference_speed(name, value, speeds[name])
    return out


def _speeds(figures: dict, group_speed: float | None) -> dict[str, float]:
    """The one-core speed of each wall-time figure of ``figures``: its own probes'
    (``machine.<name>.one_core_realtime_factor``, where its group probed around it
    alone), else its group's."""
    from tasrobot.bench.machine import SPEED_BOUND

    out = {}
    for name in (n for n in figures if n in SPEED_BOUND):
        speed = figures.get(f"machine.{name}.one_core_realtime_factor", group_speed)
        if isinstance(figures[name], int | float) and speed is not None:
            out[name] = speed
    return out


def measure_group(group: str, sample, probe=None) -> Measured:
    """One group's figures with the machine sampled before and after, and its speed
    probed before and after when it is one of `PROBED`.

    Parameters
    ----------
    group
        One of `GROUPS`.
    sample
        ``sample() -> MachineSample`` (:func:`tasrobot.bench.machine.sample_machine`).
    probe
        ``probe() -> SpeedProbe`` (:func:`tasrobot.bench.machine.probe_speed`), or None:
        no probe.

    Returns
    -------
    Measured
        The group's figures, ``machine.<group>.*`` first, each probed wall-time figure
        followed by the same scaled to the reference speed.
    """
    from tasrobot.bench.machine import probed, speed_figures

    before = sample()
    if probe is not None and group in PROBED:
        figures, speed = probed(probe, MEASURE[group])
    else:
        figures, speed = MEASURE[group](), None
    after = sample()
    free = min(before.free_cores, after.free_cores)
    machine = {
        f"machine.{group}.load_1min": max(before.load_1min, after.load_1min),
        f"machine.{group}.cpus": before.cpus,
        f"machine.{group}.free_cores": round(free, 2),
    }
    if speed is not None:
        machine.update(speed_figures(group, speed))
    figures = {**machine, **figures}
    speeds = _speeds(figures, None if speed is None else speed.one_core_realtime_factor)
    return Measured(_with_scaled(figures, speeds), free, speeds)


def measure(groups, sample=None, probe=None, done=None) -> tuple[dict, dict]:
    """The figures of ``groups`` (in `GROUPS` order) and their verdicts.

    Parameters
    ----------
    groups
        Names of `GROUPS`.
    sample, probe
        As :func:`measure_group` (defaults: the machine's own
        :func:`~tasrobot.bench.machine.sample_machine` and
        :func:`~tasrobot.bench.machine.probe_speed`).
    done
        ``done()`` after each group (a progress bar's update), or None.

    Returns
    -------
    tuple of dict
        ``(figures, verdicts)``: name -> value, and :func:`verdicts`'s.
    """
    from tasrobot.bench.machine import probe_speed, sample_machine

    figures: dict = {}
    free_cores: dict[str, float] = {}
    speeds: dict[str, float] = {}
    for group in (g for g in GROUPS if g in groups):
        measured = measure_group(group, sample or sample_machine, probe or probe_speed)
        figures.update(measured.figures)
        free_cores.update(dict.fromkeys(measured.figures, measured.free_cores))
        speeds.update(measured.speeds)
        if done is not None:
            done()
    return figures, verdicts(figures, free_cores, speeds)


def run(args) -> int:
    from tasrobot.progress import Progress

    groups = [g.strip() for g in args.only.split(",") if g.strip()]
    bad = [g for g in groups if g not in GROUPS]
    if bad or not groups:
        raise ValueError(f"--only must be a comma-separated subset of {GROUPS}, got {args.only!r}")
    from tasrobot.bench.machine import tally

    with Progress(len(groups), "bench", enabled=progress_enabled(args)) as bar:
        figures, verdict = measure(groups, done=bar.update)
    closing = tally(verdict)
    if args.json:
        print_json({"figures": figures, "targets": verdict, "summary": closing})
    else:
        _print_lines(figures, verdict)
        sys.stdout.write(closing + "\n")
    return 1 if any(v["verdict"] == "missed" for v in verdict.values()) else 0
