"""Tests of tasrobot.bench.trajectory: the figures exist and meet the issue's targets."""

from __future__ import annotations

import pytest

from tasrobot.bench.trajectory import plan_50_points_ms, replay_command_sets_per_s


def test_plan_50_points_within_5_ms() -> None:
    ms = plan_50_points_ms(repeats=5)
    assert 0.0 < ms <= 5.0


def test_command_generation_at_least_10000_per_s() -> None:
    assert replay_command_sets_per_s(seconds=0.3) >= 10_000


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="repeats"):
        plan_50_points_ms(repeats=0)
    with pytest.raises(ValueError, match="seconds"):
        replay_command_sets_per_s(seconds=0)


def test_replay_cost_ratio_is_a_measured_ratio_above_one():
    from tasrobot.bench.trajectory import replay_cost_ratio

    # the replay runs the same physics as bare MuJoCo plus the boards and GO: it costs more
    ratio = replay_cost_ratio(cycles=1, repeats=1)
    assert 1.0 < ratio < 50.0
    with pytest.raises(ValueError, match="repeats"):
        replay_cost_ratio(repeats=0)
