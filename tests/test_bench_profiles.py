"""The profiles topic (tasrobot/bench/profiles.py): rows that name where the time went."""

import math

import pytest

from tasrobot.bench import profiles


def _busy(n: int = 20000) -> float:
    return sum(math.sqrt(k) for k in range(n))


def test_a_profile_names_the_busy_function_first():
    rows = profiles.profile_rows(lambda: [_busy() for _ in range(5)], top=3)
    assert len(rows) == 3
    label, calls, own, share = rows[0]
    assert "sqrt" in label or "_busy" in label or "genexpr" in label
    assert calls >= 1 and own > 0 and 0 < share <= 100
    assert [r[2] for r in rows] == sorted((r[2] for r in rows), reverse=True)
    assert any("tests/test_bench_profiles.py" in r[0] for r in profiles.profile_rows(_busy))


def test_the_topic_is_registered():
    from tasrobot.measurements import TOPICS

    assert [t.measure for t in TOPICS if t.name == "profiles"] == [profiles.sections]


@pytest.mark.slow
def test_the_twin_costs_at_least_the_bare_physics():
    rows = profiles.scenario_ratios()
    assert [r[0] for r in rows] == list(profiles.SCENARIOS)
    for _, simulated, twin_cpu, bare_cpu, ratio in rows:
        assert simulated > 0 and bare_cpu > 0 and ratio == pytest.approx(twin_cpu / bare_cpu)
        assert ratio > 0.9


def test_stage_rows_name_each_stage_with_its_calls_and_cumulative_time():
    import cProfile
    import pstats
    import time

    def stage() -> None:
        _busy()
        _busy()

    profiler = cProfile.Profile(time.process_time)
    profiler.runcall(stage)
    rows = profiles.stage_rows(pstats.Stats(profiler), ("stage", "_busy", "absent"))
    assert [r[0].rsplit("(", 1)[1] for r in rows] == ["stage)", "_busy)"]
    (_, stage_calls, stage_s), (_, busy_calls, busy_s) = rows
    assert stage_calls == 1 and busy_calls == 2
    assert 0 < busy_s <= stage_s
