"""Benchmarks of trajectory planning and replay for ``tasrobot bench`` (§6.5, §7.2d).

* :func:`plan_50_points_ms` - wall time to plan one 50-point section (SPLINE, SORT and
  RENEW of SMOOTH: alpha, the tridiagonal elimination, the coefficients, the Table
  6.4-1 maxima, the time scale), best of ``repeats``. Target <= 5 ms.
* :func:`replay_command_sets_per_s` - GO's command generation (the inner loop
  :func:`controllers.trajectory.programs.stream_segment`: read the clock, evaluate three segment
  polynomials, send POSITN) against a host that only keeps the clock, so the figure is
  the generator's own rate in joint-command sets per wall second (the Python loop: a
  host other than the twin's door runs it; on the twin the loop runs compiled,
  docs/decisions.md#compiled-host-loop). Target >= 10,000 (the
  8088/8087 managed about 1,800/s, §6.5).
* :func:`replay_cost_ratio` - the same replay against bare MuJoCo for the same simulated
  time, in CPU time: the median of repeats, each replay between two bare runs. Target
  <= 1.8.
* :func:`replay_realtime_factor` - a full GO replay of a job on the twin (boards,
  physics, host costs): simulated seconds per wall second, beside bare MuJoCo's
  ``mj_step`` on the same model for the same simulated time, and the command sets per
  wall second the replay reached on the twin.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from controllers.trajectory.compiler import smooth_sets, trim_sets
from controllers.trajectory.programs import Console, go, prepare_segments, stream_segment
from controllers.trajectory.spline import plan_section
from twin.mjcf.code_ranges import model_codes

__all__ = [
    "plan_50_points_ms",
    "replay_command_sets_per_s",
    "replay_realtime_factor",
    "replay_cost_ratio",
    "bench_trajectory",
    "BENCH_SETS",
]

#: A small cyclic pick-and-place task (codes; body, shoulder, elbow, pitch, roll, gripper).
BENCH_SETS = np.array(
    [
        [0, 0, 0, 100, 150, 0],
        [303, 364, -364, 100, 150, 0],
        [607, 728, -728, 106, 150, 0],
        [834, 1001, -1001, 110, 154, 480],
        [834, 1183, -1001, 110, 154, 0],
        [455, 546, -455, 104, 154, 0],
        [152, 182, -137, 100, 150, 0],
        [0, 0, 0, 100, 150, 0],
    ]
)


def _points_50(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    pts = np.clip(np.cumsum(rng.uniform(-300, 300, (50, 3)), axis=0), -2047, 2047)
    start = list(model_codes().reference_codes)  # a walk from the ALIGN reference
    wrist = np.clip(np.cumsum(rng.integers(-10, 11, (50, 2)), axis=0) + start, 0, 300)
    return pts, wrist


def plan_50_points_ms(repeats: int = 20) -> float:
    """Best wall time (ms) to plan a random 50-point section with wrist points."""
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    pts, wrist = _points_50()
    plan_section(pts, wrist)  # warm-up
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        plan_section(pts, wrist)
        best = min(best, time.perf_counter() - t0)
    return 1000.0 * best


class _ClockHost:
    """A host with only GO's inner-loop routines; its clock runs on the wall clock."""

    def __init__(self) -> None:
        self.sent = 0
        self._t0 = time.perf_counter()

    def timrr(self, timer: int = 0) -> float:
        return float(int((time.perf_counter() - self._t0) * 1000.0))

    def positn(self, cmdp) -> None:
        self.sent += 1

    def esc(self) -> bool:
        return False


def replay_command_sets_per_s(seconds: float = 1.0) -> float:
    """Command sets per wall second of GO's generator, streaming the bench job's segments."""
    if not seconds > 0:
        raise ValueError(f"seconds must be > 0, got {seconds}")
    sets, rep = trim_sets(BENCH_SETS)
    job, _ = smooth_sets(sets, cyclic=rep.cyclic, source="BENCH")
    segs = [seg for sec in job.sections for seg in prepare_segments(sec)]
    total_ms = sum(t for _, t in segs)
    scale = 1000.0 * seconds / total_ms  # stretch the segments to last ``seconds``
    segs = [(p, t * scale) for p, t in segs]
    host = _ClockHost()
    t0 = time.perf_counter()
    n = 0
    for polys, tout in segs:
        host._t0 = time.perf_counter()
        sent, _ = stream_segment(host, polys, tout)
        n += sent
    return n / (time.perf_counter() - t0)


def replay_realtime_factor(cycles: int = 2) -> dict:
    """Replay the bench job ``cycles`` times on a twin; real-time factors and command rate."""
    from twin.cost import BareReference
    from twin.system import Twin

    sets, rep = trim_sets(BENCH_SETS)
    job, _ = smooth_sets(sets, cyclic=rep.cyclic, source="BENCH")
    twin = Twin()
    reference = BareReference(twin)
    t0 = time.perf_counter()
    result = go(twin.host, job, Console(), cycles=cycles, dwell_s=0.0)
    wall = time.perf_counter() - t0
    sim = twin.time
    bare = reference.seconds(round(sim / twin.dt))
    return {
        "replay_sim_s": sim,
        "replay_wall_s": wall,
        "replay_realtime_factor": sim / wall,
        "bare_mujoco_realtime_factor": sim / bare,
        "replay_twin_command_sets_per_s": result.n_commands / wall,
    }


def replay_cost_ratio(
    cycles: int = 2, repeats: int = 7, clock: Callable[[], float] = time.process_time
) -> dict:
    """The GO replay's CPU time over bare ``mj_step``'s for the same simulated time.

    Each repeat replays the bench job ``cycles`` times on a fresh twin between two runs
    of bare MuJoCo on the same model from the same start for the same physics steps, all
    on this process's CPU clock; the figure is the median of the repeats' ratios
    (:func:`twin.cost.paired_cost`). An untimed replay first counts the steps. Target
    <= 1.8.

    Parameters
    ----------
    cycles
        Cycles of the bench job per replay, >= 1.
    repeats
        Repeats, >= 1.
    clock
        The clock both sides are timed on (default this process's CPU time).

    Returns
    -------
    dict
        ``replay_cost_ratio``, ``replay_twin_cpu_s`` and ``replay_bare_cpu_s`` (s, the
        median of each) and ``replay_cost_pair_spread_pct`` (the spread of the repeats'
        own ratios, %).
    """
    from twin.cost import BareReference, paired_cost, sandwiched
    from twin.system import Twin

    if repeats < 1 or cycles < 1:
        raise ValueError(f"cycles and repeats must be >= 1, got {cycles}, {repeats}")
    sets, rep = trim_sets(BENCH_SETS)
    job, _ = smooth_sets(sets, cyclic=rep.cyclic, source="BENCH")

    warm = Twin()  # an untimed replay first: its physics steps, every repeat's too
    go(warm.host, job, Console(), cycles=cycles, dwell_s=0.0)
    nsteps = round(warm.time / warm.dt)

    def trial(clock: Callable[[], float]) -> tuple[float, float]:
        twin = Twin()
        bare = BareReference(twin)
        return sandwiched(
            bare, nsteps, lambda: go(twin.host, job, Console(), cycles=cycles, dwell_s=0.0), clock
        )

    cost = paired_cost(trial, repeats, clock)
    return {
        "replay_cost_ratio": cost.cost_ratio,
        "replay_twin_cpu_s": cost.twin_cpu_s,
        "replay_bare_cpu_s": cost.bare_cpu_s,
        "replay_cost_pair_spread_pct": cost.pair_spread_pct,
    }


def bench_trajectory(progress: Callable[[int, int], None] | None = None) -> dict:
    """All figures of this module as one dict (for ``tasrobot bench``)."""
    out = {"plan_50_points_ms": plan_50_points_ms()}
    if progress is not None:
        progress(1, 4)
    out["replay_command_sets_per_s"] = replay_command_sets_per_s()
    if progress is not None:
        progress(2, 4)
    out.update(replay_realtime_factor())
    if progress is not None:
        progress(3, 4)
    out.update(replay_cost_ratio())
    if progress is not None:
        progress(4, 4)
    return out
