"""Tests of tasrobot.demo.exercise: the whole twin exercised through the host's door only."""

import math

import pytest

from tasrobot.demo.exercise import run_exercise
from twin.system import Twin


@pytest.fixture(scope="module")
def exercised():
    twin = Twin()
    done = []
    result = run_exercise(twin, progress=done.append)
    return twin, result, done


def test_every_stage_happens_in_order(exercised):
    twin, result, done = exercised
    labels = [e.label for e in result.events]
    assert labels[0].startswith("servo loops closed")
    assert [lbl.split()[0] for lbl in labels[1:4]] == ["body", "shoulder", "elbow"]
    assert any(lbl.startswith("wrist to") for lbl in labels)
    assert labels.index("gripper open") < labels.index("gripper closed")
    times = [e.t_s for e in result.events]
    assert times == sorted(times)
    assert done[-1] == pytest.approx(1.0)


def test_arm_returns_and_wrist_back_at_its_codes(exercised):
    twin, result, _ = exercised
    # within 1° of the start (the §5.4 tolerance) on every DC joint
    for code, span_deg in zip(result.final_pot_codes, (270.0, 90.0, 90.0), strict=True):
        assert abs(code) / 2048.0 * span_deg / 2.0 <= 1.0
    pitch, roll = twin.digital.counters
    assert (pitch, roll) == twin.wrist_codes_of(*twin.arm.joint_angles()[3:5])


def test_string_coupling_without_damage(exercised):
    twin, result, _ = exercised
    before, after = result.jaw_opening_rad
    assert before > math.radians(2.0)  # the gripper was really open
    assert abs(after - before) > math.radians(0.5)  # the string moved the jaws
    assert result.gripper_pot_codes[0] == result.gripper_pot_codes[1]  # motor held still
    assert not result.damaged
    assert twin.arm.jaw_opening < math.radians(1.0)  # closed at the end


def test_bad_arguments():
    twin = Twin()
    with pytest.raises(ValueError, match="step_volts"):
        run_exercise(twin, step_volts=(12.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="gripper_open_code"):
        run_exercise(twin, gripper_open_code=0)
    with pytest.raises(ValueError, match="elbow_move_volts"):
        run_exercise(twin, elbow_move_volts=5.0)
