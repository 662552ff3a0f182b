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


def test_replay_cost_ratio_is_the_median_of_replays_between_bare_runs(monkeypatch):
    """Each repeat times the replay between two bare runs for the replay's physics steps,
    all on one clock; the figure is the median of the replays' times over the bare runs'
    means (clock faked: 3, 1, 2 s of replay against bare runs of 0.5 and 1.5, 0.25 and
    0.25, 1 and 1 s: ratios 3, 4, 2)."""
    import twin.cost

    replay_times = iter([3.0, 1.0, 2.0])
    bare_times = iter([0.5, 1.5, 0.25, 0.25, 1.0, 1.0])
    clock = SimpleNamespace(now=0.0, reads=0)
    steps = []

    def process_time():
        clock.reads += 1
        if clock.reads % 2 == 0:
            clock.now += next(replay_times)
        return clock.now

    class Bare:
        def __init__(self, twin):
            self.twin = twin

        def seconds(self, n, on_clock):
            assert on_clock is process_time  # the replay's clock
            steps.append(n)
            return next(bare_times)

    monkeypatch.setattr(twin.cost, "BareReference", Bare)
    out = bench.replay_cost_ratio(cycles=1, repeats=3, clock=process_time)
    assert out["replay_cost_ratio"] == pytest.approx(3.0, abs=1e-12)
    assert (out["replay_twin_cpu_s"], out["replay_bare_cpu_s"]) == (2.0, 1.0)
    assert out["replay_cost_pair_spread_pct"] == pytest.approx(100.0 * 2.0 / 3.0, abs=1e-9)
    # before and after each replay, the replay's physics steps (every repeat the same)
    assert len(steps) == 6 and len(set(steps)) == 1 and steps[0] > 0
    with pytest.raises(ValueError, match="repeats"):
        bench.replay_cost_ratio(repeats=0)
