"""controllers.trajectory.pendant: the keyboard as the teach arm, with LEARN running on a twin
(§7.2b)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.trajectory.jobfile import read_recording
from controllers.trajectory.operator import LabAssistant
from controllers.trajectory.pendant import JOG_S, SPEEDS_DEG_S, SPEEDS_MM_S, KeyboardTeachArm
from controllers.trajectory.programs import MAX_SETS, WARN_SETS, Console, learn, opfile
from twin.mjcf.code_ranges import model_codes
from twin.system import Twin


def _teaching(twin: Twin) -> KeyboardTeachArm:
    op = KeyboardTeachArm(twin).attach()
    op.start()
    return op


def test_a_jog_moves_speed_times_a_quarter_second_at_that_speed():
    twin = Twin()
    op = _teaching(twin)
    start = op.pose[1]
    op.press("3")  # 10 deg/s
    op.press("w")
    twin.advance(0.1)
    moved = math.degrees(op.pose[1] - start)
    assert moved == pytest.approx(10.0 * 0.1, abs=10.0 * 0.011)  # moving at 10 deg/s
    twin.advance(1.0)
    assert math.degrees(op.pose[1] - start) == pytest.approx(10.0 * JOG_S, abs=1e-9)
    assert math.degrees(twin.teach_arm.pose_rad[1] - start) == pytest.approx(2.5, abs=1e-9)


def test_presses_never_run_more_than_one_jog_ahead_and_stop_at_the_range():
    twin = Twin()
    op = _teaching(twin)
    op.press("4")
    start = op.pose[0]
    for _ in range(10):  # a burst of auto-repeat with no time between
        op.press("q")
    assert math.degrees(op.target[0] - start) == pytest.approx(SPEEDS_DEG_S[3] * JOG_S)
    lo, hi = op.ranges[2]
    for _ in range(200):
        op.press("e")
        twin.advance(0.3)
    assert op.pose[2] == pytest.approx(hi)
    twin.teach_arm.set_pose(op.pose)  # still a valid teach-arm pose


def test_keys_before_teaching_and_unknown_keys_give_a_hint():
    twin = Twin()
    op = KeyboardTeachArm(twin).attach()
    assert "SELFADJ" in op.press("q")
    assert op.press("2") is None  # the speed can be chosen at any time
    op.start()
    hint = op.press("x")
    assert "'x' does nothing" in hint and "MEM" in hint
    assert op.press("q") is None


def _learn_with_keys(tmp_path, script, answers=None, name="K.DAT"):
    """Run LEARN with ``script`` = [(seconds after teaching starts, key)], then ESC."""
    twin = Twin()
    keys = list(script)
    started: list[float] = []

    def poll(t: float) -> None:
        if not op.teaching:
            return
        if not started:
            started.append(t)
        while keys and t - started[0] >= keys[0][0]:
            op.press(keys.pop(0)[1])
        if not keys and op.esc_presses == 0 and t - started[0] > script[-1][0] + 2.0:
            op.esc()

    op = KeyboardTeachArm(twin, poll=poll).attach()
    console = Console(answers or {"end_point": "ignore"}, on_pause=LabAssistant(twin, op).on_pause)
    path = opfile(name, tmp_path, consent=lambda _p: True)
    result = learn(twin.host, path, console, progress=lambda n, _m: op.sets_recorded(n))
    return result, console, op


def test_mem_and_grip_record_the_sets_learn_is_meant_to_record(tmp_path):
    script = [(0.2, "q"), (0.6, "m"), (1.5, "w"), (1.9, "m"), (2.8, "o"), (4.0, "m"), (5.0, "o")]
    result, _, op = _learn_with_keys(tmp_path, script)
    sets = read_recording(tmp_path / "K.DAT").sets
    assert result.status == "done" and result.n_taught == 5
    np.testing.assert_array_equal(sets, result.sets)
    jog = SPEEDS_DEG_S[1] * JOG_S  # the default speed, one jog
    assert sets[0, 0] == pytest.approx(jog * model_codes().codes_per_deg[0], abs=1)
    assert sets[1, 1] == pytest.approx(jog * model_codes().codes_per_deg[1], abs=1)
    # GRIP with the gripper closed opens it and records the opening; MEM keeps it; GRIP
    # again closes it and records 0 (§7.2b)
    assert sets[2, 5] > 0 and sets[3, 5] == sets[2, 5] and sets[4, 5] == 0
    assert not op.gripper_open


def test_the_45_set_warning_and_the_50_set_end(tmp_path):
    script = [(0.1 + 0.25 * i, "m") for i in range(MAX_SETS + 10)]
    result, console, _ = _learn_with_keys(tmp_path, script, answers={"keep_full": "yes"})
    assert result.status == "full" and result.n_taught == MAX_SETS
    assert result.warnings == ["WARNING: ONLY 5 MORE MEMORIES LEFT."]
    said = console.transcript
    assert said.index(result.warnings[0]) < said.index("MEMORY FULL! LEARN PROCESS TERMINATED.")
    assert WARN_SETS == 45


def _gripper_of_codes(fk, codes, wrist) -> np.ndarray:
    """The MJCF's gripper centre (MuJoCo itself) at a recorded set's DC codes."""
    per_deg = np.array(model_codes().codes_per_deg)
    return fk([*np.radians(np.asarray(codes[:3]) / per_deg), *wrist])


def test_c_switches_to_cartesian_jogging_and_back():
    twin = Twin()
    op = _teaching(twin)
    assert "Cartesian jogging" in op.press("c") and op.state().cartesian
    op.press("4")
    assert op.state().speed_mm_s == SPEEDS_MM_S[3]
    before = np.array(op.state().gripper_mm)
    op.press("e")  # +z, one jog: 0.25 s at 40 mm/s
    twin.advance(0.5)
    moved = np.array(op.state().gripper_mm) - before
    assert moved == pytest.approx([0.0, 0.0, SPEEDS_MM_S[3] * JOG_S], abs=0.01)
    assert op.state().notice == ""
    assert "joint jogging" in op.press("c") and not op.state().cartesian
    start = op.pose[2]
    op.press("e")  # the elbow again
    twin.advance(0.5)
    assert math.degrees(op.pose[2] - start) == pytest.approx(SPEEDS_DEG_S[3] * JOG_S)


def test_a_cartesian_jog_into_the_reach_stops_with_a_notice():
    twin = Twin()
    op = _teaching(twin)
    op.press("c")
    op.press("4")
    for _ in range(16):  # -x, 160 mm: beyond the reach
        op.press("a")
        twin.advance(0.26)
    s = op.state()
    assert s.notice == "Cartesian jog stopped: the elbow is at its lower limit (-x)"
    assert all(math.isfinite(a) for a in s.angles_deg)
    op.press("e")  # a new jog clears it
    assert op.state().notice == ""


def test_a_cartesian_session_records_sets_on_a_straight_line_that_replay(tmp_path, gripper_fk):
    from controllers.trajectory.replay import compile_recording, replay

    script = [(0.2, "m"), (0.3, "c"), (0.4, "4"), (0.5, "q"), (0.8, "q"), (2.0, "m")]
    script += [(2.2, "e"), (2.5, "e"), (3.8, "m")]
    result, _, op = _learn_with_keys(tmp_path, script)
    assert result.status == "done" and result.n_taught == 3
    sets = read_recording(tmp_path / "K.DAT").sets
    wrist = op.pose[3:]
    a, b, c = (_gripper_of_codes(gripper_fk, s, wrist) for s in sets)
    jog = SPEEDS_MM_S[3] * JOG_S / 1000.0  # m
    # two +x jogs, then two +z: each within half a millimetre (a pot code of the
    # shoulder moves the gripper about 0.2 mm)
    assert b - a == pytest.approx([2 * jog, 0.0, 0.0], abs=5e-4)
    assert c - b == pytest.approx([0.0, 0.0, 2 * jog], abs=5e-4)
    _, _, job_path = compile_recording(tmp_path / "K.DAT")
    replayed, _ = replay(job_path, cycles=1)
    assert max(replayed.summary.goal_error_deg) < 1.0, replayed.summary.goal_error_deg
