"""Tests of tasrobot.bench.sweep: the speed-up and overhead figures are measured, not assumed."""

import pytest

from tasrobot.bench.sweep import bench_sweep


def test_bench_sweep_times_one_worker_then_two():
    figures = bench_sweep(runs=2, joint="elbow")
    one, two = figures["sweep_wall_1_worker_s"], figures["sweep_wall_2_workers_s"]
    assert one > 0 and two > 0
    assert figures["sweep_speedup_2_workers"] == pytest.approx(one / two)
    # the engine cannot cost less than nothing: the wall time covers the runs per worker
    assert figures["sweep_overhead_1_worker_pct"] > 0


def test_bench_sweep_refuses_a_run_count_it_has_no_rotations_for():
    with pytest.raises(ValueError, match="runs must be in 2..16"):
        bench_sweep(runs=17)
