"""The calibration's bench figures (tasrobot/bench/calibration.py)."""

import numpy as np
import pytest

from calibration import check
from tasrobot.bench.calibration import bench_calibration


def test_both_waits_are_the_commands_run_as_a_user_runs_them(monkeypatch):
    """Each wait is ``tasrobot calibrate`` in a process of its own on the workers asked
    for, timed from its start to its exit; its figures counted from its document."""
    import json
    import subprocess
    import sys
    import time

    seen = []

    def fake(command, **kw):
        seen.append(command)
        time.sleep(0.05)
        figures = [{}] * (3 if "--check" in command else 1)
        return subprocess.CompletedProcess(command, 0, json.dumps({"figures": figures}), "")

    monkeypatch.setattr(subprocess, "run", fake)
    out = bench_calibration(workers=3)
    head = [sys.executable, "-m", "tasrobot.cli", "calibrate"]
    check = head + ["--check", "--json", "--workers", "3"]
    assert seen == [check] * 3 + [head + ["--json", "--workers", "3"]]
    assert out["calibrate_check_figures"] == 3 and out["calibrate_figures"] == 1
    assert 0.05 <= out["calibrate_check_wall_s"] < 5 and 0.05 <= out["calibrate_wall_s"] < 5
    assert len(out["calibrate_check_wall_runs_s"]) == 3


def test_the_checks_wait_is_the_median_of_its_runs(monkeypatch):
    """The check's figure is its middle run, not its first or its best; the spread says
    how far the runs were apart."""
    from tasrobot.bench import calibration as bench

    walls = iter([14.0, 19.0, 12.0, 40.0])
    monkeypatch.setattr(bench, "command_wall", lambda argv: (next(walls), {"figures": [{}] * 2}))
    out = bench.bench_calibration(check_runs=3)
    assert out["calibrate_check_wall_s"] == 14.0
    assert out["calibrate_check_wall_runs_s"] == [14.0, 19.0, 12.0]
    assert out["calibrate_check_spread_pct"] == pytest.approx(100.0 * 7.0 / 14.0)
    assert out["calibrate_wall_s"] == 40.0
    with pytest.raises(ValueError, match="check_runs must be >= 1"):
        bench.bench_calibration(check_runs=0)


def test_each_wait_is_probed_around_its_own_runs(monkeypatch):
    """With a probe: the machine's speed before and after the check's runs, and before
    and after the calibration's, the faster of each pair beside its figure."""
    from tasrobot.bench import calibration as bench
    from tasrobot.bench.machine import SpeedProbe

    events = []
    speeds = iter([SpeedProbe(80.0, 70.0), SpeedProbe(90.0, 60.0), SpeedProbe(50.0, 40.0)])

    def probe():
        events.append("probe")
        return next(speeds, SpeedProbe(55.0, 45.0))

    def wall(argv):
        events.append("check" if "--check" in argv else "calibrate")
        return 10.0, {"figures": []}

    monkeypatch.setattr(bench, "command_wall", wall)
    out = bench.bench_calibration(check_runs=2, probe=probe)
    assert events == ["probe", "check", "check", "probe", "probe", "calibrate", "probe"]
    assert out["machine.calibrate_check_wall_s.one_core_realtime_factor"] == 90.0
    assert out["machine.calibrate_check_wall_s.two_core_realtime_factor"] == 70.0
    assert out["machine.calibrate_wall_s.one_core_realtime_factor"] == 55.0
    assert "machine.calibrate_wall_s.one_core_realtime_factor" not in bench.bench_calibration(
        check_runs=1
    )


@pytest.mark.slow
def test_the_check_on_two_workers_is_the_check_on_one():
    """`tasrobot calibrate --check`'s figures, bit for bit, however many workers ran them."""
    import json

    def figures(workers):  # as JSON text: a NaN figure equals itself there
        return json.dumps([f.to_dict() for f in check.check(("elbow",), workers=workers).figures])

    assert figures(2) == figures(1)


def test_a_timed_call_stamps_its_run_and_unwraps_a_stamped_argument():
    """What `check_timeline` runs on the workers: the result with its CPU and wall, a
    shared record's stamp passed on as an input (the value to the function itself)."""
    import operator
    import os
    from dataclasses import replace

    from calibration.plan import Task
    from tasrobot.bench.calibration import Timed

    first = Timed(operator.sub)(1.0, 3.0)
    assert first.value == -2.0 and first.pid == os.getpid() and first.start <= first.end
    assert first.name == "_operator.sub" and first.shown == "3.0" and first.cpu_s >= 0
    second = Timed(operator.add)(first, 5.0)
    assert second.value == 3.0 and second.shown == "3.0, 5.0"
    assert second.inputs == (replace(first, value=None),)  # the input's value stays there
    assert Timed(operator.add) == Timed(operator.add) != Timed(operator.neg)
    assert hash(Timed(operator.add)) == hash(Timed(operator.add))
    named = Timed(Task("operator:neg"))(2.0)  # a named task: its function's name
    assert named.value == -2.0 and named.name == "_operator.neg"


def test_simulated_time_counts_advances_and_bare_steps_once_and_is_removed_after():
    """`_SimulatedTime`: a twin's advance counts its seconds (the steps inside it not
    again), an arm stepped alone its steps, a bench drive its timesteps (a ramp that
    moves the joint to its timestep, one that does not its whole count); the classes
    are restored after the block."""
    from calibration import measured
    from tasrobot.bench.calibration import _SimulatedTime
    from twin.arm import Arm
    from twin.system import Twin

    advance, step = Twin.advance, Arm.step
    drives = (Arm.ramp_until_moved, Arm.record_pot)
    with _SimulatedTime() as sim:
        twin = measured.fresh_twin(None)
        twin.advance(0.05)
        assert sim.take() == pytest.approx(0.05, abs=twin.arm.dt)
        arm = measured._arm(None)
        arm.step(20)
        assert sim.take() == pytest.approx(20 * arm.dt)
        assert sim.take() == 0.0
        snap = arm.snapshot()
        moved = arm.ramp_until_moved(0, 1, 0.5, 40, 1e-4)  # the drive's steps, counted
        assert moved is not None and sim.take() == pytest.approx(moved * arm.dt)
        arm.restore(snap)  # the clock turned back: the count alone
        assert arm.ramp_until_moved(0, 1, 1e-6, 7, 1.0) is None
        assert sim.take() == pytest.approx(7 * arm.dt)
        t, y = np.zeros(12), np.zeros(12)
        assert arm.record_pot(0, t, y, arm.time, 100.0) == 11
        assert sim.take() == pytest.approx(11 * arm.dt)
    assert Twin.advance is advance and Arm.step is step
    assert (Arm.ramp_until_moved, Arm.record_pot) == drives


def test_bare_stepping_costs_some_cpu_per_simulated_second():
    from tasrobot.bench.calibration import bare_cpu_per_s

    per = bare_cpu_per_s(simulated_s=0.2, repeats=1)
    assert 0.0 < per < 1.0


def test_the_commands_timeline_is_read_from_a_process_of_its_own(monkeypatch):
    """The child is started with this process's start time and the workers asked for;
    its last line is the timeline."""
    import subprocess
    import sys
    import time

    from tasrobot.bench.calibration import command_timeline

    seen = []

    def fake(command, **kw):
        seen.append(command)
        return subprocess.CompletedProcess(command, 0, 'noise\n{"first_task_s": 1.5}\n', "")

    monkeypatch.setattr(subprocess, "run", fake)
    before = time.time()
    assert command_timeline(3) == {"first_task_s": 1.5}
    (command,) = seen
    assert command[:2] == [sys.executable, "-c"] and command[2].endswith(", 3)")
    started = float(command[2].split("_stamped_check(")[1].split(",")[0])
    assert before <= started <= time.time()
