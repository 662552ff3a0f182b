"""Teach arm (§2.4; wrist pot conversions of the LEARN and SELFADJ listings)."""

import math

import pytest

from twin.teach_arm import TeachArm

WRIST_STEP_RAD = math.radians(0.6)  # the shipped model's step (checked below)
MODEL = dict(step_rad=WRIST_STEP_RAD, pot_span_v=20.0, reference_codes=(100, 150))

RANGES = [
    (-math.radians(135), math.radians(135)),
    (-math.pi / 4, math.pi / 4),
    (-math.pi / 4, math.pi / 4),
]


def _arm():
    return TeachArm(RANGES, (0.0, 0.0), **MODEL)


def _learn_codes(wppot_code, wrpot_code):
    wp = max(0, round((wppot_code + 1242) / 10.23724))
    wr = max(0, round((wrpot_code + 1856) / 8.06333))
    return wp, wr


def test_dc_pots_have_the_arm_scale():
    t = _arm()
    t.set_pose([math.radians(135), 0.0, -math.pi / 4, 0.0, 0.0])
    assert t.pot_voltage(0) == pytest.approx(10.0, abs=1e-12)
    assert t.pot_voltage(1) == pytest.approx(0.0, abs=1e-12)
    assert t.pot_voltage(2) == pytest.approx(-10.0, abs=1e-12)
    t.set_pose([math.radians(27), 0.0, 0.0, 0.0, 0.0])
    assert t.pot_voltage(0) == pytest.approx(20.0 / 270 * 27, abs=1e-12)  # 0.07407 V/°


@pytest.mark.parametrize(("pitch", "roll"), [(0, 0), (100, 150), (242, 300), (17, 449)])
def test_wrist_pots_read_back_through_the_learn_conversion(pitch, roll):
    t = _arm()
    t.set_pose([0.0, 0.0, 0.0, pitch * WRIST_STEP_RAD, roll * WRIST_STEP_RAD])
    codes = [math.floor(t.pot_voltage(i) * 204.8 + 0.5) for i in (3, 4)]
    assert _learn_codes(*codes) == (pitch, roll)


def test_default_pose_is_mid_range_and_wrist_reference():
    t = TeachArm(RANGES, (0.1, 0.2), **MODEL)
    assert t.pose_rad[:3] == [0.0, 0.0, 0.0]
    assert t.pose_rad[3] == pytest.approx(0.1 + 100 * WRIST_STEP_RAD)
    assert t.pose_rad[4] == pytest.approx(0.2 + 150 * WRIST_STEP_RAD)


def test_switches():
    t = _arm()
    assert t.switch_bits() == 0
    t.set_switches(grip=True)
    assert t.switch_bits() == 1
    t.set_switches(mem=True)
    assert t.switch_bits() == 3
    t.set_switches(grip=False)
    assert t.switch_bits() == 2


def test_bad_input():
    t = _arm()
    with pytest.raises(ValueError, match="pose_rad"):
        t.set_pose([0.0] * 4)
    with pytest.raises(ValueError, match=r"pose_rad\[1\]"):
        t.set_pose([0.0, 1.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="pot index"):
        t.pot_voltage(5)
    with pytest.raises(ValueError, match="high > low"):
        TeachArm([(1.0, 0.0)] * 3, (0.0, 0.0), **MODEL)
    with pytest.raises(ValueError, match="step_rad"):
        TeachArm(RANGES, (0.0, 0.0), **{**MODEL, "step_rad": 0.0})


def test_the_twins_teach_arm_takes_the_models_constants():
    """Step angle, pot span and the reference pose come from the MJCF through Arm."""
    from twin.system import Twin

    twin = Twin()
    arm, teach = twin.arm, twin.teach_arm
    assert teach.step_rad == arm.step_angle_rad == pytest.approx(WRIST_STEP_RAD, rel=1e-15)
    assert arm.wrist_reference_codes() == MODEL["reference_codes"]
    assert arm.pot_span_v == MODEL["pot_span_v"]
    ref = arm.keyframe_angles("wrist_reference")
    assert twin.wrist_codes_of(ref[3], ref[4]) == arm.wrist_reference_codes()
    assert arm.wrist_angle("roll", arm.wrist_code("roll", ref[4])) == pytest.approx(ref[4])
    with pytest.raises(ValueError, match="joint must be one of"):
        arm.wrist_code("elbow", 0.0)
