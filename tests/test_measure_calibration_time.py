"""The calibration's time profile (tasrobot/measure_calibration_time.py) on a made-up run."""

import pytest

from tasrobot import measure_calibration_time as m
from tasrobot.bench.calibration import Stamp


def _timeline() -> dict:
    """Two workers: pid 7 runs a 4 s task from 0 s, pid 3 a 1 s and a 2 s one from 1 s."""
    stamps = [
        Stamp("a.long", "body", 7, 100.0, 104.0, 3.5, None, ()),
        Stamp("a.short", "elbow", 3, 101.0, 102.0, 1.0, None, ()),
        Stamp("a.mid", "elbow", 3, 102.0, 104.0, 1.5, None, ()),
    ]
    return dict(startup_s=2.0, span_s=4.0, main_cpu_s=0.5, worker_cpu_s=[4.0, 3.0], stamps=stamps)


def test_the_summary_gives_the_floor_and_each_workers_share():
    rows = dict(m.check_rows(_timeline()))
    assert rows["tasks' CPU in all (s)"] == pytest.approx(6.0)
    assert rows["floor: tasks' CPU over 2 workers (s)"] == pytest.approx(3.0)
    assert rows["longest task's CPU (s)"] == 3.5 and rows["tasks"] == 3
    # workers numbered by process id: pid 3 is worker 0, busy 3 of the 4 s
    assert rows["worker 0: tasks, busy wall share of the span"] == "2, 0.75"
    assert rows["worker 1: tasks, busy wall share of the span"] == "1, 1.00"
    assert rows["worker process 1: CPU over the run (s)"] == 3.0


def test_each_task_row_is_placed_after_the_first_start():
    rows = m.task_rows(_timeline()["stamps"])
    assert rows[1] == ["a.short", "elbow", 0, 1.0, 1.0, 1.0]
    assert rows[0][2:5] == [1, 0.0, 4.0]


def test_the_cpu_of_child_processes_is_counted_and_none_without_them():
    import subprocess
    import sys

    burn = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.6: pass\n"
    out, cpu = m.descendants_cpu_s(lambda: subprocess.run([sys.executable, "-c", burn]).returncode)
    assert out == 0 and cpu >= 0.3
    assert m.descendants_cpu_s(lambda: 5) == (5, 0.0)


def test_the_floor_rows_price_each_kind_at_bare_mujocos_cost():
    from tasrobot.bench.calibration import PhysicsFloor

    floor = PhysicsFloor({"a": (2, 10.0, 0.3), "b": (1, 30.0, 0.6)}, bare_cpu_per_s=0.01)
    rows = m.floor_rows(floor, workers=2)
    assert [r[0] for r in rows[:2]] == ["b", "a"]  # the longest simulated first
    assert rows[0][1:4] == [1, 30.0, 0.6] and rows[0][4:] == pytest.approx([0.3, 2.0])
    assert rows[2][0] == "all" and rows[2][1:3] == [3, 40.0]
    assert rows[2][3:] == pytest.approx([0.9, 0.4, 2.25])
    assert rows[3][4] == pytest.approx(0.2) and rows[4][4] == 0.01


def test_the_command_is_run_as_a_user_runs_it_and_its_walls_read(monkeypatch):
    import subprocess

    seen = []

    def fake(command, **kw):
        seen.append(command)
        return subprocess.CompletedProcess(command, 0, stdout='{"wall_s": 1.5}', stderr="")

    monkeypatch.setattr(subprocess, "run", fake)
    rows = m.command_rows(runs=2, workers=3)
    assert [r[0] for r in rows] == [1, 2] and all(r[3] == 1.5 and r[2] >= 0 for r in rows)
    assert seen[0][-5:] == ["calibrate", "--check", "--json", "--workers", "3"]
    assert seen[0][1:3] == ["-m", "tasrobot.cli"]


def test_the_commands_timeline_rows_give_its_first_task_and_its_own_cpu():
    timeline = {"first_task_s": 2.0, "last_task_s": 18.0, "exit_s": 18.5, "span_s": 16.0}
    timeline.update(tasks=43, tasks_cpu_s=30.0, command_cpu_s=1.5)
    rows = dict(m.command_timeline_rows(timeline, load=0.25))
    assert rows["load average at the start"] == 0.25 and rows["tasks"] == 43
    assert rows["first task's start after the command's (s)"] == 2.0
    assert rows["floor: tasks' CPU over 2 workers (s)"] == pytest.approx(15.0)
    assert rows["the command's process: CPU over the whole run (s)"] == 1.5
