"""The bench's machine readings and verdicts (tasrobot/bench/machine.py), on fake /proc files."""

import pytest

from tasrobot.bench import machine
from tasrobot.commands.bench import TARGETS


def _stat(path, busy: int, idle: int) -> None:
    # user nice system idle iowait irq softirq steal (ticks)
    path.write_text(f"cpu  {busy} 0 0 {idle} 0 0 0 0 0 0\ncpu0 1 0 0 1 0 0 0 0 0 0\n")


def _fake_machine(tmp_path, others_busy_share: float, load: str = "7.95 6.10 4.00 9/300 1"):
    """Fake /proc/stat and /proc/loadavg whose counters move by ``others_busy_share`` of
    all cores' time while the sample sleeps (2 cores, 100 ticks per core)."""
    stat, loadavg = tmp_path / "stat", tmp_path / "loadavg"
    _stat(stat, 1000, 1000)
    loadavg.write_text(load + "\n")
    total = 200
    busy = round(total * others_busy_share)

    def sleep(_s: float) -> None:
        _stat(stat, 1000 + busy, 1000 + total - busy)

    return dict(stat_path=str(stat), load_path=str(loadavg), cpus=2, sleep=sleep)


def test_a_busy_machine_reads_as_busy_and_an_idle_one_as_free(tmp_path):
    busy = machine.sample_machine(0.01, **_fake_machine(tmp_path, 0.9))
    assert busy.load_1min == pytest.approx(7.95)
    assert busy.others_busy_cores == pytest.approx(1.8) and busy.free_cores == pytest.approx(0.2)
    idle = machine.sample_machine(0.01, **_fake_machine(tmp_path, 0.0, "0.05 0.1 0.1 1/300 1"))
    assert idle.free_cores == pytest.approx(2.0) and idle.load_1min == pytest.approx(0.05)


def test_a_figure_without_its_cores_is_not_judged_and_with_them_it_is(tmp_path):
    """The verdict both ways: the same missed figures on a loaded and on an idle reading."""
    figures = {"sweep_speedup_2_workers": 1.2, "full_twin_cost_ratio": 1.9, "cli_help_s": 0.1}
    loaded = machine.sample_machine(0.01, **_fake_machine(tmp_path, 0.9)).free_cores
    free = {name: loaded for name in figures}
    v = machine.judge(figures, TARGETS, free)
    assert {n: e["verdict"] for n, e in v.items()} == dict.fromkeys(figures, "not judged")
    assert "needs 2 free core(s), ran with 0.2" in v["sweep_speedup_2_workers"]["reason"]
    assert machine.tally(v) == "targets: 0 met, 0 missed, 3 not judged"

    idle = machine.sample_machine(0.01, **_fake_machine(tmp_path, 0.05)).free_cores
    v = machine.judge(figures, TARGETS, {name: idle for name in figures})
    assert [v[n]["verdict"] for n in figures] == ["missed", "missed", "met"]
    assert all(e["reason"] == "" for e in v.values())
    assert machine.tally(v) == "targets: 1 met, 2 missed, 0 not judged"


def test_one_busy_core_leaves_the_one_core_figures_judged(tmp_path):
    half = machine.sample_machine(0.01, **_fake_machine(tmp_path, 0.5)).free_cores
    figures = {"sweep_speedup_2_workers": 1.9, "cli_help_s": 0.1}
    v = machine.judge(figures, TARGETS, dict.fromkeys(figures, half))
    assert v["sweep_speedup_2_workers"]["verdict"] == "not judged"
    assert v["cli_help_s"]["verdict"] == "met"


def test_bad_readings_are_refused(tmp_path):
    bad = tmp_path / "stat"
    bad.write_text("intr 1 2 3\n")
    with pytest.raises(ValueError, match="no 'cpu' line"):
        machine.read_cpu_seconds(str(bad))
    with pytest.raises(ValueError, match="window_s"):
        machine.sample_machine(0.0)


def test_the_real_proc_files_read():
    s = machine.sample_machine(0.05)
    assert s.cpus >= 1 and 0.0 <= s.free_cores <= s.cpus and s.load_1min >= 0.0


def test_the_greybox_and_identify_waits_need_both_cores(tmp_path):
    """The fit's rollouts run on a thread each: with one core taken its short targets are
    not judged, with both free they are (met and missed)."""
    figures = {"greybox_joint_wall_s": 9.0, "identify_joint_wall_s": 12.0}
    half = machine.sample_machine(0.01, **_fake_machine(tmp_path, 0.5)).free_cores
    v = machine.judge(figures, TARGETS, dict.fromkeys(figures, half))
    assert {e["verdict"] for e in v.values()} == {"not judged"}
    idle = machine.sample_machine(0.01, **_fake_machine(tmp_path, 0.05)).free_cores
    v = machine.judge(figures, TARGETS, dict.fromkeys(figures, idle))
    assert v["greybox_joint_wall_s"]["verdict"] == "missed"
    assert v["identify_joint_wall_s"]["verdict"] == "met"


def _probe(one: float, two: float) -> machine.SpeedProbe:
    return machine.SpeedProbe(one, two)


SLOW = 0.5 * machine.REFERENCE_REALTIME_FACTOR  # half the reference speed


def test_a_wall_time_missed_on_a_slow_machine_is_not_judged_with_the_speed_said():
    """Fires: a miss of the check's wall time on a machine at half the reference speed,
    met when scaled to it, is not judged; the reason names the speed and the scaled wall."""
    figures = {"calibrate_check_wall_s": 24.0}
    v = machine.judge(figures, TARGETS, {}, {"calibrate_check_wall_s": SLOW})
    entry = v["calibrate_check_wall_s"]
    assert entry["verdict"] == "not judged"
    assert f"{SLOW:.0f}x real time" in entry["reason"] and "12 at that speed" in entry["reason"]
    assert machine.at_reference_speed("calibrate_check_wall_s", 24.0, SLOW) == pytest.approx(12.0)
    assert machine.tally(v) == "targets: 0 met, 0 missed, 1 not judged"


def test_the_speed_excuses_nothing_else():
    """Silent: a met wall time on the slow machine stays met; a miss at (or above) the
    reference speed stays missed; a miss the scaled figure misses too stays missed, with
    the speed said; a ratio (not a wall time) missed on the slow machine stays missed."""
    ref = machine.REFERENCE_REALTIME_FACTOR
    figures = {"calibrate_check_wall_s": 14.0, "calibrate_wall_s": 61.0}
    v = machine.judge(figures, TARGETS, {}, dict.fromkeys(figures, SLOW))
    assert v["calibrate_check_wall_s"] == {"target": "<= 15", "verdict": "met", "reason": ""}
    assert v["calibrate_wall_s"]["verdict"] == "not judged"
    for speed in (ref, 1.5 * ref):
        v = machine.judge(
            {"calibrate_check_wall_s": 16.0}, TARGETS, {}, {"calibrate_check_wall_s": speed}
        )
        assert v["calibrate_check_wall_s"] == {"target": "<= 15", "verdict": "missed", "reason": ""}
    v = machine.judge(
        {"calibrate_check_wall_s": 40.0}, TARGETS, {}, {"calibrate_check_wall_s": SLOW}
    )
    assert v["calibrate_check_wall_s"]["verdict"] == "missed"
    assert "a miss there too" in v["calibrate_check_wall_s"]["reason"]
    v = machine.judge({"full_twin_cost_ratio": 1.9}, TARGETS, {}, {"full_twin_cost_ratio": SLOW})
    assert v["full_twin_cost_ratio"]["verdict"] == "missed"


def test_a_rate_scales_the_other_way():
    """A rate of the machine's work (command sets per second) reads higher at the faster
    reference speed; a time lower."""
    ref = machine.REFERENCE_REALTIME_FACTOR
    assert machine.at_reference_speed("replay_command_sets_per_s", 8000.0, SLOW) == pytest.approx(
        16000.0
    )
    assert machine.at_reference_speed("cli_help_s", 0.4, 2.0 * ref) == pytest.approx(0.8)
    v = machine.judge(
        {"replay_command_sets_per_s": 8000.0}, TARGETS, {}, {"replay_command_sets_per_s": SLOW}
    )
    assert v["replay_command_sets_per_s"]["verdict"] == "not judged"


def test_every_wall_time_figure_has_a_target_and_its_group_is_probed():
    from tasrobot.commands.bench import GROUPS, PROBED

    assert set(machine.SPEED_BOUND) <= set(TARGETS) and set(PROBED) <= set(GROUPS)
    assert set(machine.SPEED_BOUND.values()) == {1, -1}


def test_the_probe_times_one_process_alone_and_two_at_once():
    """With a fake run that reports its CPU seconds: alone on each side of two forked
    processes started together (each one's result comes back)."""
    import os

    here, alone = os.getpid(), iter([0.4, 0.6])
    probe = machine.probe_speed(40.0, run=lambda: next(alone) if os.getpid() == here else 0.8)
    assert probe.one_core_realtime_factor == pytest.approx(80.0)  # the mean of 0.4 and 0.6
    assert probe.two_core_realtime_factor == pytest.approx(50.0)
    assert probe.two_core_slowdown == pytest.approx(1.6)
    assert machine.at_once(lambda: 0.25, 2) == [0.25, 0.25]
    with pytest.raises(RuntimeError, match="probe's process failed: ZeroDivisionError"):
        machine.at_once(lambda: 1 / 0, 2)
    faster = machine.SpeedProbe.faster(_probe(80.0, 50.0), _probe(70.0, 60.0))
    assert faster == _probe(80.0, 60.0)


def test_the_real_probe_steps_bare_mujoco():
    run = machine.bare_probe(0.5)
    assert machine.bare_probe(0.5) is run  # the arm made once
    p = machine.probe_speed(0.5, run=run)
    assert p.one_core_realtime_factor > 1.0 and p.two_core_realtime_factor > 1.0
    with pytest.raises(ValueError, match="sim_seconds"):
        machine.bare_probe(0.0)


def test_the_bench_probes_around_a_wall_time_group_and_reports_the_scaled_figure(monkeypatch):
    """``tasrobot bench``'s group: sampled and probed before and after, the faster probe
    kept; each wall-time figure followed by itself at the reference speed, at its own
    probes' speed where its group probed around it alone; a group of ratios not probed."""
    from tasrobot.commands import bench

    sample = machine.MachineSample(0.1, 2, 0.0, 2.0)
    probes = iter([_probe(SLOW - 5.0, 40.0), _probe(SLOW, 30.0)])
    monkeypatch.setitem(bench.MEASURE, "cli", lambda: {"cli_help_s": 0.5})
    own = {
        "calibrate_check_wall_s": 20.0,
        **machine.speed_figures("calibrate_check_wall_s", _probe(2.0 * SLOW, 99.0)),
    }
    monkeypatch.setitem(bench.MEASURE, "calibration", lambda: own)
    monkeypatch.setitem(bench.MEASURE, "physical", lambda: {"physical_twin_cost_ratio": 1.1})
    figures, verdict = bench.measure(
        ["cli", "calibration", "physical"], sample=lambda: sample, probe=lambda: next(probes)
    )
    names = list(figures)
    assert names[names.index("cli_help_s") + 1] == "cli_help_s_at_reference_speed"
    assert figures["cli_help_s_at_reference_speed"] == pytest.approx(0.25)
    assert figures["machine.cli.one_core_realtime_factor"] == SLOW
    assert figures["machine.cli.two_core_realtime_factor"] == 40.0
    assert figures["calibrate_check_wall_s_at_reference_speed"] == pytest.approx(20.0)
    assert "machine.physical.one_core_realtime_factor" not in figures
    assert "machine.calibration.one_core_realtime_factor" not in figures
    assert verdict["cli_help_s"]["verdict"] == "not judged"
    assert verdict["calibrate_check_wall_s"]["verdict"] == "missed"  # at the reference speed
    assert verdict["physical_twin_cost_ratio"]["verdict"] == "met"
