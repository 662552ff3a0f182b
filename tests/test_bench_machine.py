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
