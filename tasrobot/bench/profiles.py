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
  (:func:`tasrobot.bench.identification.identify_bench`) stage by stage, timed by the
  moves of its display (:func:`timeline_rows`, no profiler): each stage's thread, wall
  and thread-CPU seconds, and the longest wait without a move (the display's stages,
  counts and grey-box evaluations);
* ``tasrobot calibrate --check``'s experiments (`calibration.plan`) one by one, in CPU
  seconds: what a worker spends on each task.
"""

from __future__ import annotations

import cProfile
import pstats
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

__all__ = [
    "profile_rows",
    "scenario_ratios",
    "calibration_rows",
    "greybox_rows",
    "Mark",
    "MarkClock",
    "timeline_rows",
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
    from calibration import plan as plans
    from calibration.check import check_plan

    rows = []
    calls = [call for part in check_plan(joints, None) for call in part.calls]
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


class Mark(NamedTuple):
    """One move of the display during a run: ``kind`` ``stage`` (``name`` starts),
    ``count`` (the progress count moved) or ``evaluation`` (a grey-box evaluation); the
    wall seconds since the run started and the calling thread's name and CPU seconds."""

    wall_s: float
    thread: str
    thread_cpu_s: float
    kind: str
    name: str = ""


class MarkClock:
    """Collects :class:`Mark` s: :meth:`stage`, :meth:`count` and :meth:`evaluation` are
    ``identify_joint``'s ``stage``, ``progress`` and ``greybox_progress``."""

    def __init__(self) -> None:
        self.t0 = time.perf_counter()
        self.marks: list[Mark] = []

    def mark(self, kind: str, name: str = "") -> None:
        """A mark now, on the calling thread."""
        wall, thread = time.perf_counter() - self.t0, threading.current_thread().name
        self.marks.append(Mark(wall, thread, time.thread_time(), kind, name))

    def stage(self, name: str) -> None:
        """``stage(name)``: a stage starts."""
        self.mark("stage", name)

    def count(self, _done: float, _total: float) -> None:
        """``progress(done, total)``: the count moved."""
        self.mark("count")

    def evaluation(self, _it: object) -> None:
        """``greybox_progress(iteration)``: a grey-box evaluation ended."""
        self.mark("evaluation")


def timeline_rows(marks: list[Mark]) -> list[list]:
    """Each stage's thread, start, wall and thread-CPU seconds, then the longest wait
    between two moves of the display.

    A stage runs from its mark to the next stage mark of its thread (an ``end`` stage
    closes the last one and gives no row), or else to its thread's last mark.

    Parameters
    ----------
    marks : list of Mark
        In the order they were made.

    Returns
    -------
    list of list
        ``[stage, thread, start_s, wall_s, cpu_s]`` rows by start; the last
        ``["longest wait without a display move (in STAGE)", "-", start_s, wall_s, "-"]``.
    """
    rows = []
    for thread in dict.fromkeys(m.thread for m in marks):
        own = [m for m in marks if m.thread == thread]
        starts = [i for i, m in enumerate(own) if m.kind == "stage"]
        for i, j in zip(starts, [*starts[1:], len(own) - 1], strict=True):
            first, last = own[i], own[j]
            if first.name != "end":
                wall, cpu = last.wall_s - first.wall_s, last.thread_cpu_s - first.thread_cpu_s
                rows.append([first.name, thread, first.wall_s, wall, cpu])
    rows.sort(key=lambda r: r[2])
    times = sorted(m.wall_s for m in marks)
    gaps = [(b - a, a) for a, b in zip(times, times[1:], strict=False)] or [(0.0, 0.0)]
    gap, at = max(gaps)
    during = [r[0] for r in rows if r[1] == marks[0].thread and r[2] <= at]
    label = f"longest wait without a display move (in {during[-1] if during else '-'})"
    return [*rows, [label, "-", at, gap, "-"]]


def identify_rows(joint: str = "body") -> list[list]:
    """The default ``tasrobot identify --joint JOINT`` stage by stage, as its display
    moves (:func:`timeline_rows`), and the whole run's wall and process CPU seconds.

    Parameters
    ----------
    joint
        ``body``, ``shoulder`` or ``elbow``: whose run is timed.

    Returns
    -------
    list of list
        :func:`timeline_rows`'s rows and ``["whole run", "process", 0, wall_s, cpu_s]``
        (on the stages' clock; the CPU seconds are the process's).
    """
    from tasrobot.bench.identification import identify_bench

    clock = MarkClock()
    bench = identify_bench(
        joint, progress=clock.count, stage=clock.stage, evaluation=clock.evaluation
    )
    clock.stage("end")
    whole = ["whole run", "process", 0.0, clock.marks[-1].wall_s, bench["identify_joint_cpu_s"]]
    return [*timeline_rows(clock.marks), whole]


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
            "The command's default run on a fresh twin, timed as its display moves (no "
            "profiler): each stage's thread, start and wall seconds, and the CPU seconds "
            "of its thread (a grey-box's rollout threads are not its thread's; the last "
            "row is the whole process's); the validation run has a thread of its own "
            "beside the analysis. Then the longest wait without a move of the display, "
            "and where it fell.",
            ["stage", "thread", "start_s", "wall_s", "cpu_s"],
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
