"""Where the waits go: profiles of the twin, the identification and the calibration.

The ``profiles`` topic of ``make measurements`` (``docs/measurements/profiles.md``), so
that whoever speeds the workbench up next starts from numbers:

* the same-run ratios of the twin's scenarios against bare ``mj_step`` on the same model
  for the same simulated time, in CPU seconds of this process (``time.process_time``:
  on a loaded machine a wall time measures the other jobs too): the full twin's servo
  scenario (:func:`twin.cost.bench_full_twin`'s), the bench's GO replay
  (:mod:`tasrobot.bench.trajectory`) and one joint's §4.7 experiment
  (:func:`identification.experiment.run_experiment`, the thesis's settings);
* each scenario under ``cProfile``: the functions with the most own CPU time, the physics
  (``mj_step``) among them. cProfile charges its own cost to every Python call, so the
  Python functions' shares are upper bounds;
* the grey-box stage of ``identify`` on the body's §4.7 record
  (:func:`tasrobot.bench.identification.greybox_bench`): its evaluations and rollouts,
  the simulated seconds they stepped and its CPU seconds against bare ``mj_step`` of the
  one-joint model for the same steps (the physics floor) and against the compiled
  rollout's own cost for them (``twin.joint_plant``, what the fit steps with);
* the default ``tasrobot identify --joint body``
  (:func:`tasrobot.bench.identification.identify_bench`) stage by stage: each stage's
  calls and CPU seconds (cProfile's cumulative time on the CPU clock of the whole
  process, so a stage's rollout threads count to it);
* ``tasrobot calibrate --check``'s experiments (`calibration.plan`) one by one, in CPU
  seconds: what a worker spends on each task.
"""

from __future__ import annotations

import cProfile
import pstats
import time
from collections.abc import Callable
from pathlib import Path

__all__ = [
    "profile_rows",
    "scenario_ratios",
    "calibration_rows",
    "greybox_rows",
    "stage_rows",
    "identify_rows",
    "sections",
]

ROOT = Path(__file__).resolve().parents[2]
#: Functions listed per scenario profile.
TOP = 12


def _cpu(fn: Callable[[], object]) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def _full(seconds: float = 5.0):
    """The full twin's servo scenario (as :func:`twin.cost.bench_full_twin`): run, bare."""
    from twin.cost import BareReference
    from twin.labmaster import CODES_PER_VOLT
    from twin.system import Twin

    twin = Twin()
    twin.host.stport()
    reference = BareReference(twin)
    code = round(2.0 * CODES_PER_VOLT)
    p, r = twin.unit.digital.counters

    def run() -> None:
        twin.host.positn([code, code, code])
        twin.host.wrist([p + 40, r + 40])
        twin.advance(seconds)

    return twin, reference, run


def _replay(cycles: int = 2):
    """The bench's GO replay of its pick-and-place job on a fresh twin: run, bare."""
    from controllers.trajectory.compiler import smooth_sets, trim_sets
    from controllers.trajectory.programs import Console, go
    from tasrobot.bench.trajectory import BENCH_SETS
    from twin.cost import BareReference
    from twin.system import Twin

    sets, rep = trim_sets(BENCH_SETS)
    job, _ = smooth_sets(sets, cyclic=rep.cyclic, source="BENCH")
    twin = Twin()
    reference = BareReference(twin)
    return twin, reference, lambda: go(twin.host, job, Console(), cycles=cycles, dwell_s=0.0)


def _identification(joint: str = "elbow"):
    """One joint's §4.7 experiment at the thesis's settings on a fresh twin: run, bare."""
    from identification.experiment import run_experiment, thesis_settings
    from twin.cost import BareReference
    from twin.system import Twin

    twin = Twin()
    reference = BareReference(twin)
    return twin, reference, lambda: run_experiment(twin, thesis_settings(joint))


#: The profiled scenarios: name -> a builder returning (twin, bare reference, run).
SCENARIOS = {
    "full twin (servo steps and a wrist move, 5 s)": _full,
    "GO replay (bench job, 2 cycles)": _replay,
    "§4.7 experiment (elbow, thesis settings)": _identification,
}


def scenario_ratios() -> list[list]:
    """Per scenario: simulated s, twin CPU s, bare CPU s and their ratio (same run).

    Returns
    -------
    list of list
        ``[scenario, simulated_s, twin_cpu_s, bare_cpu_s, ratio]`` rows.
    """
    rows = []
    for name, build in SCENARIOS.items():
        twin, reference, run = build()
        t_start, n_start = twin.time, twin.physics_time
        twin_cpu = _cpu(run)
        n_bare = round((twin.physics_time - n_start) / twin.dt)
        bare_cpu = reference.seconds(n_bare, time.process_time)
        rows.append([name, twin.time - t_start, twin_cpu, bare_cpu, twin_cpu / bare_cpu])
    return rows


def _label(func: tuple[str, int, str]) -> str:
    path, line, name = func
    if path == "~":
        return name  # a built-in (mujoco's mj_step shows as one)
    try:
        path = str(Path(path).resolve().relative_to(ROOT))
    except ValueError:
        path = Path(path).name
    return f"{path}:{line}({name})"


def profile_rows(run: Callable[[], object], top: int = TOP) -> list[list]:
    """The ``top`` functions by own CPU time of ``run()`` under cProfile.

    Parameters
    ----------
    run
        The scenario.
    top
        Rows kept.

    Returns
    -------
    list of list
        ``[function, calls, own_cpu_s, share_pct]`` rows (share of the profile's total).
    """
    profiler = cProfile.Profile(time.process_time)
    profiler.runcall(run)
    stats = pstats.Stats(profiler)
    entries = [(f, v[1], v[2]) for f, v in stats.stats.items()]  # (func, calls, tottime)
    total = sum(t for _, _, t in entries) or 1.0
    entries.sort(key=lambda e: -e[2])
    return [[_label(f), calls, t, 100.0 * t / total] for f, calls, t in entries[:top]]


def calibration_rows(joints: tuple[str, ...] = ("elbow",)) -> list[list]:
    """``tasrobot calibrate --check``'s experiments on ``joints``, each timed alone.

    Parameters
    ----------
    joints
        DC joints whose experiments are timed (the whole-arm ones run for these).

    Returns
    -------
    list of list
        ``[function, arguments, cpu_s]`` rows, in the check's order.
    """
    from calibration import fit
    from calibration import plan as plans

    rows = []
    calls = [call for part in fit._check_plan(joints, None) for call in part.calls]
    t0 = time.process_time()
    for fn, args, _, _ in plans.serial_runs(calls):
        # a call on a shared record: the record's arguments; the model (None) left out
        plain = args[0].args if args and isinstance(args[0], plans.Of) else args
        shown = ", ".join(str(a) for a in plain[1:])
        rows.append([f"{fn.__module__}.{fn.__name__}", shown, time.process_time() - t0])
        t0 = time.process_time()
    return rows


def greybox_rows() -> list[list]:
    """The grey-box stage of ``identify`` on the body's §4.7 record: its counts and CPU
    against bare physics of the same steps, and the compiled rollout's own cost.

    Returns
    -------
    list of list
        ``[quantity, value]`` rows (seconds are CPU seconds of this process, the rollout
        threads included).
    """
    from tasrobot.bench.identification import greybox_bench

    g = greybox_bench()
    cpu, bare = g["identification_greybox_cpu_s"], g["identification_greybox_bare_cpu_s"]
    compiled = g["identification_greybox_compiled_cpu_s"]
    return [
        ["evaluations of the kept fit", g["identification_greybox_evaluations"]],
        [
            "rollouts of every start it ran (an accepted point: itself and one forward difference "
            "per fitted parameter; a rejected one: itself and one)",
            g["identification_greybox_rollouts"],
        ],
        ["simulated s per rollout", g["identification_greybox_simulated_s"]],
        ["simulated s stepped", g["identification_greybox_rollout_simulated_s"]],
        ["fit CPU s", cpu],
        ["bare mj_step CPU s for the same steps", bare],
        ["fit over bare", cpu / bare],
        ["physics floor on two cores, s", g["identification_greybox_floor_wall_s"]],
        ["compiled rollout CPU s for the same steps", compiled],
        ["compiled rollout over bare mj_step", compiled / bare],
        ["fit over its compiled rollouts", cpu / compiled],
    ]


def stage_rows(stats: pstats.Stats, names: tuple[str, ...]) -> list[list]:
    """The calls and cumulative seconds of the functions named ``names`` in ``stats``.

    Parameters
    ----------
    stats
        A profile.
    names
        Function names (a name defined in several modules gives a row each).

    Returns
    -------
    list of list
        ``[function, calls, cumulative_s]`` rows, in the order of ``names``.
    """
    rows = []
    for name in names:
        for func, (_cc, calls, _tt, cumulative, _callers) in stats.stats.items():
            if func[2] == name:
                rows.append([_label(func), calls, cumulative])
    return rows


#: The stages of ``identify`` profiled by :func:`identify_rows`.
IDENTIFY_STAGES = (
    "identify_joint", "run_experiment", "_step_test_k", "fit_models", "assess_blackbox",
    "fit_greybox", "fresh_validation", "greybox_second_order",
)  # fmt: skip


def identify_rows(joint: str = "body") -> list[list]:
    """The default ``tasrobot identify --joint JOINT`` stage by stage, CPU seconds.

    Parameters
    ----------
    joint
        ``body``, ``shoulder`` or ``elbow``: whose run is profiled.

    Returns
    -------
    list of list
        :func:`stage_rows` of :data:`IDENTIFY_STAGES`.
    """
    from tasrobot.bench.identification import identify_bench

    profiler = cProfile.Profile(time.process_time)
    profiler.runcall(identify_bench, joint)
    return stage_rows(pstats.Stats(profiler), IDENTIFY_STAGES)


def sections() -> list:
    """The topic's sections (for :data:`tasrobot.measurements.TOPICS`)."""
    from tasrobot.measurements import Section

    out = [
        Section(
            "Same-run ratios in CPU time",
            "Each scenario on a fresh twin, then bare `mj_step` on the same model from the "
            "same state for the same physics steps; CPU seconds of this process.",
            ["scenario", "simulated_s", "twin_cpu_s", "bare_cpu_s", "ratio"],
            scenario_ratios(),
        )
    ]
    for name, build in SCENARIOS.items():
        out.append(
            Section(
                f"Profile: {name}",
                "Own CPU time per function under cProfile (its per-call cost inflates the "
                "Python functions); `mj_step` is the physics.",
                ["function", "calls", "own_cpu_s", "share_pct"],
                profile_rows(build()[2]),
            )
        )
    out.append(
        Section(
            "Grey-box fit: the body at the thesis's settings",
            "`identify`'s grey-box stage as `make bench` times it (from the model's "
            "values, then the black-box start until it reaches the first fit's "
            "intervals); CPU seconds of this process (rollout threads included) against "
            "bare `mj_step` of the one-joint model for the same steps, measured in the "
            "same run; the floor on two cores is half the bare CPU seconds.",
            ["quantity", "value"],
            greybox_rows(),
        )
    )
    out.append(
        Section(
            "identify --joint body, stage by stage",
            "The command's default run on a fresh twin under cProfile: calls and "
            "cumulative CPU seconds of the process per stage (`run_experiment` counts "
            "both records).",
            ["stage", "calls", "cpu_s"],
            identify_rows(),
        )
    )
    out.append(
        Section(
            "Calibration check: the elbow's experiments",
            "Each task of `tasrobot calibrate --check --joint elbow` (`calibration.plan`) "
            "run alone here, CPU seconds: the longest bounds the check's wall time on "
            "any number of workers.",
            ["task", "arguments", "cpu_s"],
            calibration_rows(),
        )
    )
    return out
