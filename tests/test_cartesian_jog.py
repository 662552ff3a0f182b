"""controllers.trajectory.cartesian_jog: straight jogs of the gripper, checked against the
MJCF's own forward kinematics (MuJoCo on the scene, not the jog's arm model)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.trajectory.cartesian_jog import MAX_STRAY_M, CartesianJog

#: body ±135°, shoulder and elbow ±45° (the MJCF's ranges)
RANGES = [
    (-0.75 * math.pi, 0.75 * math.pi),
    (-math.pi / 4, math.pi / 4),
    (-math.pi / 4, math.pi / 4),
]
START = [0.0, 0.0, 0.0, 1.0471975511965976, 1.5707963267948966]
DT, SPEED, STEP = 0.01, 0.02, 0.005


@pytest.fixture(scope="module")
def jog():
    return CartesianJog(RANGES)


def _run(jog, axis, direction, presses=None, speed=SPEED, limit=4000):
    """Jog, pressing again whenever the jog is idle; the poses and the stop notice."""
    pose, poses, n = list(START), [list(START)], 0
    jog.stop()
    for _ in range(limit):
        if not jog.moving:
            if presses is not None and n == presses:
                return poses, None
            jog.push(pose, axis, direction, STEP)
            n += 1
        step = jog.move(pose, DT, speed)
        pose[:3] = list(step.angles)
        poses.append(list(pose))
        if step.stopped:
            return poses, step.stopped
    raise AssertionError("the jog neither ended nor stopped")


@pytest.mark.parametrize(("axis", "direction"), [(0, 1), (1, -1), (2, 1), (2, -1)])
def test_a_jog_moves_the_gripper_straight_along_its_axis(jog, gripper_fk, axis, direction):
    poses, stopped = _run(jog, axis, direction, presses=4)
    assert stopped is None
    path = np.array([gripper_fk(p) for p in poses])
    moved = path - path[0]
    want = np.zeros(3)
    want[axis] = direction * 4 * STEP
    assert np.allclose(moved[-1], want, atol=2e-5)  # 20 mm, to 20 µm
    off_axis = np.delete(moved, axis, axis=1)
    assert np.abs(off_axis).max() < 1e-5  # straight to 10 µm
    along = direction * moved[:, axis]
    assert np.all(np.diff(along) > -1e-7)  # never back
    speed = np.diff(along) / DT
    assert speed.max() < SPEED * 1.01


@pytest.mark.parametrize(
    ("axis", "direction", "reason"),
    [(0, -1, "the elbow is at its lower limit (-x)"), (2, 1, "near a singular pose (+z)")],
)
def test_a_jog_stops_at_the_reach_with_a_notice_and_never_a_nan(
    jog, gripper_fk, axis, direction, reason
):
    poses, stopped = _run(jog, axis, direction, speed=0.04)
    assert stopped == f"Cartesian jog stopped: {reason}"
    last = np.array(poses[-1])
    assert np.all(np.isfinite(last))
    assert all(lo <= a <= hi for a, (lo, hi) in zip(last[:3], RANGES, strict=True))
    assert poses[-1] == poses[-2]  # the refused step is not taken
    path = np.array([gripper_fk(p) for p in poses])
    assert np.abs(np.delete(path - path[0], axis, axis=1)).max() < MAX_STRAY_M
    assert not jog.moving
    step = jog.move(poses[-1], DT, 0.04)  # idle: nothing moves
    assert step.stopped is None and np.array_equal(step.angles, last[:3])


def test_a_step_the_joints_cannot_follow_stops_out_of_reach(jog):
    jog.stop()
    jog.push(START, 0, -1, 0.05)
    step = jog.move(START, DT, 5.0)  # 50 mm in one update: far off the linearisation
    assert step.stopped == "Cartesian jog stopped: out of reach (-x)"
    assert np.array_equal(step.angles, START[:3]) and not jog.moving


def test_a_held_key_runs_at_most_one_jog_ahead(jog):
    jog.stop()
    for _ in range(10):
        jog.push(START, 2, 1, STEP)
    assert jog.goal[2] - jog.point[2] == pytest.approx(STEP)
    with pytest.raises(ValueError, match="damping_m"):
        CartesianJog(RANGES, jog.dynamics, damping_m=0.0)
