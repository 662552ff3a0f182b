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


def test_the_timeline_spans_each_stage_on_its_thread_and_finds_the_longest_wait():
    M = profiles.Mark
    marks = [
        M(0.0, "main", 0.0, "stage", "experiment"),
        M(1.0, "main", 0.9, "count"),
        M(2.0, "main", 1.8, "stage", "estimation"),
        M(2.1, "side", 5.0, "stage", "validation run"),
        M(2.5, "side", 5.3, "count"),
        M(4.0, "side", 6.5, "count"),
        M(3.0, "main", 2.6, "stage", "grey-box"),
        M(7.5, "main", 6.0, "evaluation"),
        M(8.0, "main", 6.4, "stage", "end"),
    ]
    rows = profiles.timeline_rows(marks)
    expected = [
        ["experiment", "main", 0.0, 2.0, 1.8],
        ["estimation", "main", 2.0, 1.0, 0.8],
        ["validation run", "side", 2.1, 1.9, 1.5],
        ["grey-box", "main", 3.0, 5.0, 3.8],
    ]
    for row, want in zip(rows, expected, strict=False):
        assert row[:2] == want[:2] and row[2:] == pytest.approx(want[2:])
    # 4.0 -> 7.5: the validation run had ended, the grey-box's first evaluation not yet
    label, thread, start, wall, cpu = rows[-1]
    assert label.endswith("(in grey-box)") and (thread, cpu) == ("-", "-")
    assert (start, wall) == pytest.approx((4.0, 3.5)) and len(rows) == len(expected) + 1


def test_the_mark_clock_stamps_each_call_with_its_thread():
    import threading

    clock = profiles.MarkClock()
    clock.stage("a")
    side = threading.Thread(target=clock.count, args=(1, 2), name="side")
    side.start()
    side.join()
    clock.evaluation(None)
    kinds = [(m.kind, m.name, m.thread) for m in clock.marks]
    main = threading.current_thread().name
    assert kinds == [("stage", "a", main), ("count", "", "side"), ("evaluation", "", main)]
    assert clock.marks[0].wall_s <= clock.marks[2].wall_s


@pytest.mark.slow
def test_identify_stage_by_stage_on_a_short_record(monkeypatch):
    """The command's default run (shortened): every stage once, the validation run on a
    thread of its own starting before the grey-box ends, and the whole run last."""
    from identification import experiment

    real = experiment.thesis_settings
    monkeypatch.setattr(
        experiment,
        "thesis_settings",
        lambda joint, **kw: real(joint, **{**kw, "samples": 240, "settle_s": 0.5}),
    )
    rows = profiles.identify_rows("body")
    names = [r[0] for r in rows]
    assert names[0] == "experiment" and names[-1] == "whole run"
    assert names[-2].startswith("longest wait without a display move (in ")
    want = {"estimation", "step test", "residual tests", "grey-box", "fresh validation"}
    assert want <= set(names) and "validation run" in names
    stage = {r[0]: r for r in rows}
    validation, greybox = stage["validation run"], stage["grey-box"]
    assert validation[1] != stage["experiment"][1]  # its own thread
    assert validation[2] < greybox[2] + greybox[3]
    assert all(r[3] >= 0 for r in rows) and rows[-1][3] >= max(r[2] + r[3] for r in rows[:-2])
