"""Tests of tasrobot.bench.sweep: the speed-up and overhead figures are computed from the
two sweeps it runs (one worker, then two, each in a fresh folder), not assumed.

The sweeps themselves are faked here: timing two embedded clusters is ``make bench``'s
job (``tasrobot bench --only sweep``); the engine's runs are tested in test_sweep_engine.
"""

from types import SimpleNamespace

import pytest

import tasrobot.bench.sweep as bench
from tasrobot.bench.sweep import bench_sweep


def _fake_sweeps(monkeypatch, walls: dict[int, float], failed: int = 0) -> list:
    calls = []

    def run_sweep(spec, out, *, workers):
        calls.append((spec, out, workers))
        row = SimpleNamespace(error="boom" if failed else None)
        return SimpleNamespace(
            wall_s=walls[workers], overhead_pct=10.0 * workers, n_failed=failed, rows=[row]
        )

    monkeypatch.setattr(bench, "run_sweep", run_sweep)
    return calls


def test_bench_sweep_times_one_worker_then_two(monkeypatch):
    calls = _fake_sweeps(monkeypatch, {1: 6.0, 2: 4.0})
    seen = []
    figures = bench_sweep(runs=3, joint="elbow", progress=lambda d, t: seen.append((d, t)))
    assert [w for _, _, w in calls] == [1, 2] and calls[0][1] != calls[1][1]
    spec = calls[0][0]
    assert spec.n_runs == 3 and {r.param("joint") for r in spec.rows()} == {"elbow"}
    assert figures["sweep_runs"] == 3
    assert figures["sweep_wall_1_worker_s"] == 6.0 and figures["sweep_wall_2_workers_s"] == 4.0
    assert figures["sweep_speedup_2_workers"] == pytest.approx(1.5, abs=1e-12)
    assert figures["sweep_overhead_pct"] == 20.0 and figures["sweep_overhead_1_worker_pct"] == 10.0
    assert seen == [(1, 2), (2, 2)]


def test_a_failed_bench_run_is_an_error_not_a_figure(monkeypatch):
    _fake_sweeps(monkeypatch, {1: 1.0, 2: 1.0}, failed=1)
    with pytest.raises(RuntimeError, match="bench runs failed: boom"):
        bench_sweep(runs=2)


def test_bench_sweep_refuses_a_run_count_it_has_no_rotations_for():
    with pytest.raises(ValueError, match="runs must be in 2..16"):
        bench_sweep(runs=17)


def test_cluster_close_s_times_the_close_of_the_engines_cluster(monkeypatch):
    """The figure is the close's own time on the engine's embedded cluster (faked here:
    a clock that the close advances by 1.25 s)."""
    import sweep.engine

    clock = SimpleNamespace(now=100.0)
    done = []

    class Cluster:
        def close(self):
            clock.now += 1.25
            done.append("cluster")

    class Client:
        def run(self, fn):
            return {"worker": fn()}

        def close(self):
            done.append("client")

    started = []
    monkeypatch.setattr(
        sweep.engine, "_client", lambda n, s: started.append((n, s)) or (Client(), Cluster())
    )
    monkeypatch.setattr(bench, "time", SimpleNamespace(perf_counter=lambda: clock.now))
    assert bench.cluster_close_s() == pytest.approx(1.25, abs=1e-12)
    assert started == [(1, None)] and done == ["client", "cluster"]
