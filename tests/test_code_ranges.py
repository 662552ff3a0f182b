"""Tests of the data-set code ranges derived from the MJCF (:mod:`twin.mjcf.code_ranges`)."""

from __future__ import annotations

import math

import mujoco

from twin.labmaster import CODES_PER_VOLT
from twin.mjcf.code_ranges import code_ranges
from twin.mjcf.paths import scene_path


def test_ranges_follow_the_model() -> None:
    r = code_ranges()
    m = mujoco.MjModel.from_xml_path(str(scene_path()))
    step = m.numeric("wrist_step_rad").data[0]
    for joint, expected in (("pitch", 242), ("roll", 450)):  # 145.2 deg, 270 deg / 0.6 deg
        lo, hi = m.joint(joint).range
        assert r.of(joint) == (0, math.floor((hi - lo) / step + 1e-9)) == (0, expected)
    for joint in ("body", "shoulder", "elbow"):
        # the pot's ±10 V over the joint range is the ADC's full scale
        assert m.numeric("pot_span_v").data[0] / 2 * CODES_PER_VOLT == 2048
        assert r.of(joint) == (-2048, 2047)
    assert r.gripper == (0, 2047)


def test_check_names_the_field_and_its_range() -> None:
    r = code_ranges()
    assert r.check("pitch", 242) is None and r.check("roll", 0) is None
    assert r.check("pitch", 243) == "pitch code 243 is outside the joint's range 0..242"
    assert "gripper code -1" in r.check("gripper", -1)
