"""Tests of tasrobot.bench.trajectory: the figures are computed from the calls they time
(the targets are ``make bench``'s to check, on a quiet machine)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import tasrobot.bench.trajectory as bench
from tasrobot.bench.trajectory import plan_50_points_ms, replay_command_sets_per_s


def test_plan_50_points_ms_is_a_measured_positive_time() -> None:
    ms = plan_50_points_ms(repeats=5)
    assert np.isfinite(ms) and ms > 0.0


def test_command_generation_streams_the_bench_job() -> None:
    """The generator sent command sets over the stretched segments: a positive rate."""
    rate = replay_command_sets_per_s(seconds=0.3)
    assert np.isfinite(rate) and rate > 0.0


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="repeats"):
        plan_50_points_ms(repeats=0)
    with pytest.raises(ValueError, match="seconds"):
        replay_command_sets_per_s(seconds=0)


def test_replay_cost_ratio_is_the_median_of_the_pairs_ratios(monkeypatch):
    """Each pair's ratio is the replay's wall time over bare MuJoCo's for the same
    simulated time; the figure is their median (clocks faked: 3, 1, 2 s of replay
    against 0.5 s of bare stepping)."""
    import twin.cost

    replay_walls = iter([3.0, 1.0, 2.0])
    clock = SimpleNamespace(now=0.0, starts=0)
    steps = []

    def perf_counter():
        clock.starts += 1
        if clock.starts % 2 == 0:
            clock.now += next(replay_walls)
        return clock.now

    class Bare:
        def __init__(self, twin):
            self.twin = twin

        def seconds(self, n):
            steps.append((n, round(self.twin.time / self.twin.dt)))
            return 0.5

    monkeypatch.setattr(bench, "time", SimpleNamespace(perf_counter=perf_counter))
    monkeypatch.setattr(twin.cost, "BareReference", Bare)
    assert bench.replay_cost_ratio(cycles=1, repeats=3) == pytest.approx(4.0, abs=1e-12)
    assert len(steps) == 3 and all(n == m and n > 0 for n, m in steps)  # the replay's steps
    with pytest.raises(ValueError, match="repeats"):
        bench.replay_cost_ratio(repeats=0)
