"""Tests of twin.cost: the figures are consistent with each other and with MuJoCo."""

import mujoco
import numpy as np
import pytest

from twin.arm import Arm
from twin.cost import bare_mujoco_seconds, bench_full_twin, bench_physical_twin


def test_figures_are_self_consistent():
    b = bench_physical_twin(sim_seconds=0.5, repeats=7, chunk_steps=2)
    assert b.sim_seconds == pytest.approx(0.5, abs=0.002)
    assert b.realtime_factor == pytest.approx(b.sim_seconds / b.cpu_s)
    assert b.bare_realtime_factor == pytest.approx(b.sim_seconds / b.bare_cpu_s)
    assert b.pair_spread_pct >= 0.0
    # a measured ratio of two measured times (its target is `tasrobot bench`'s to check)
    assert np.isfinite(b.cost_ratio) and b.cost_ratio > 0
    assert set(b.to_dict()) >= {"cost_ratio", "realtime_factor", "bare_realtime_factor"}


def test_bare_timing_steps_the_model():
    arm = Arm()
    data = mujoco.MjData(arm.model)
    assert bare_mujoco_seconds(arm.model, data, 100) > 0.0
    assert data.time == pytest.approx(100 * arm.dt)


def test_bad_arguments():
    with pytest.raises(ValueError, match="sim_seconds"):
        bench_physical_twin(sim_seconds=0.0)
    with pytest.raises(ValueError, match="chunk_steps"):
        bench_physical_twin(chunk_steps=0)


def test_bare_reference_steps_a_copy_of_the_twins_state_from_its_start():
    from twin.cost import BareReference
    from twin.system import Twin

    twin = Twin()
    reference = BareReference(twin)
    before = twin.arm.snapshot()
    assert reference.seconds(200) > 0
    assert reference._data.time == pytest.approx(200 * twin.dt)  # 200 steps, not more
    assert reference.seconds(100) > 0
    assert reference._data.time == pytest.approx(100 * twin.dt)  # from the start again
    readings = iter([2.0, 2.75])  # the clock given is the one read, before and after
    assert reference.seconds(50, lambda: next(readings)) == 0.75
    assert reference._data.time == pytest.approx(50 * twin.dt)  # on any clock
    np.testing.assert_array_equal(twin.arm.snapshot().state, before.state)


def test_bench_full_twin_reports_its_figures():
    d = bench_full_twin(4.0, repeats=1)
    assert set(d) >= {"cost_ratio", "realtime_factor", "bare_cpu_s", "analog_rate_hz"}
    assert d["cost_ratio"] == pytest.approx(d["cpu_s"] / d["bare_cpu_s"])
    assert d["pair_spread_pct"] == 0.0  # one repeat
    assert d["wrist_steps"] == 80  # the scenario's wrist move ran
    assert d["cost_ratio"] > 0 and d["realtime_factor"] > 0


def test_paired_cost_is_the_median_of_the_repeats_ratios():
    """Each repeat's own ratio on the clock given, their median, the medians of the times
    and the ratios' spread (3/1, 2/0.5, 4/2: 3, 4, 2 -> median 3, spread 2/3)."""
    from twin.cost import paired_cost

    times = iter([(3.0, 1.0), (2.0, 0.5), (4.0, 2.0)])
    seen = []

    def trial(clock):
        seen.append(clock)
        return next(times)

    def clock():
        return 0.0

    cost = paired_cost(trial, 3, clock)
    assert seen == [clock] * 3
    assert (cost.twin_cpu_s, cost.bare_cpu_s, cost.repeats) == (3.0, 1.0, 3)
    assert cost.cost_ratio == pytest.approx(3.0, abs=1e-12)
    assert cost.pair_spread_pct == pytest.approx(100.0 * 2.0 / 3.0, abs=1e-9)
    same = paired_cost(lambda c: (1.5, 1.0), 2)
    assert same.pair_spread_pct == 0.0 and same.cost_ratio == 1.5
    with pytest.raises(ValueError, match="repeats"):
        paired_cost(trial, 0)
    with pytest.raises(ValueError, match="no time"):
        paired_cost(lambda c: (1.0, 0.0), 1)


def test_the_physical_twin_is_timed_between_two_bare_runs_on_the_clock_given():
    """Every run reads the clock twice: with a clock that ticks once a reading, each run
    lasts one tick, and the figures are paired_cost's of those."""
    import itertools

    ticks = itertools.count()
    b = bench_physical_twin(sim_seconds=0.02, repeats=3, chunk_steps=2, clock=lambda: next(ticks))
    assert (b.cpu_s, b.bare_cpu_s, b.cost_ratio) == (1, 1, 1)
    assert b.pair_spread_pct == 0.0 and next(ticks) == 3 * 6


def test_the_bare_reference_of_an_arm_starts_where_the_arm_stands():
    from twin.cost import BareReference

    arm = Arm()
    arm.set_armature_voltages(1.0, 1.0, 1.0)
    arm.step(50)
    reference = BareReference.of_arm(arm)
    np.testing.assert_array_equal(reference._start.qpos, arm.data.qpos)
    assert reference.seconds(10) > 0 and reference._data.time == pytest.approx(
        arm.data.time + 10 * arm.dt
    )
