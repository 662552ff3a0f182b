"""The host's arm model against the twin's own lookups and finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from thesis import DC_JOINTS
from twin.arm import Arm
from twin.dynamics import ArmDynamics, damped_joint_rates, resolved_rate_step


@pytest.fixture(scope="module")
def dyn():
    return ArmDynamics()


def test_gravity_voltages_are_the_arms_disturbance_voltages(dyn):
    arm = Arm()
    q = np.array([0.3, 0.2, -0.4])
    arm.set_joint_angles(dict(zip(DC_JOINTS, q, strict=True)))
    wanted = [-arm.gravity_voltage(j) for j in DC_JOINTS]
    assert np.allclose(dyn.gravity_voltages(q), wanted, atol=1e-9)
    assert np.allclose(np.diag(dyn.inertia(q)), [arm.joint_inertia(j) for j in DC_JOINTS])


def test_jacobian_is_the_gradient_of_the_gripper_position(dyn):
    q = np.array([0.2, -0.3, 0.5])
    eps = 1e-6
    fd = np.column_stack(
        [
            (dyn.gripper_position(q + eps * e) - dyn.gripper_position(q - eps * e)) / (2 * eps)
            for e in np.eye(3)
        ]
    )
    assert np.allclose(dyn.jacobian(q), fd, atol=1e-8)


def test_voltages_add_inertia_and_back_emf_by_the_motor_law(dyn):
    q, qd, qdd = np.array([0.1, 0.2, 0.1]), np.array([0.5, -0.2, 0.3]), np.array([1.0, 0.0, 0.0])
    rest = dyn.voltages(q, np.zeros(3), np.zeros(3))
    moving = dyn.voltages(q, np.zeros(3), qdd)
    m = dyn.inertia(q)
    per_volt = np.array([mc.stall_torque_nm_per_v for mc in dyn.motors])
    assert np.allclose(moving - rest, m @ qdd / per_volt, rtol=1e-6)
    emf = np.array([mc.back_emf_v_per_rad_s for mc in dyn.motors])
    with_rate = dyn.voltages(q, qd, np.zeros(3))
    torque_rate = (with_rate - emf * qd - rest) * per_volt  # Coriolis, damping
    assert np.all(np.abs(torque_rate) < 1.0)


def test_pot_law_round_trips(dyn):
    v = np.array([1.0, -2.0, 3.0])
    assert np.allclose(dyn.pots_of_angles(dyn.angles_of_pots(v)), v)


def test_damped_least_squares_is_the_inverse_away_from_singularity():
    j = np.array([[1.0, 0.2, 0.0], [0.0, 1.0, 0.3], [0.1, 0.0, 1.0]])
    x = np.array([0.1, -0.2, 0.05])
    assert np.allclose(damped_joint_rates(j, x, 0.0), np.linalg.solve(j, x))
    singular = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    assert np.all(np.isfinite(damped_joint_rates(singular, x, 0.01)))


def test_a_resolved_rate_step_solves_the_jacobian_without_damping():
    j = np.array([[0.3, 0.1, 0.0], [0.0, 0.2, 0.1], [0.05, 0.0, 0.25]])
    q, here, target = np.array([0.1, 0.2, 0.3]), np.array([0.4, 0.0, 0.3]), np.zeros(3)
    target = here + np.array([1e-3, -2e-3, 5e-4])
    v = np.array([0.01, 0.0, -0.02])
    got = resolved_rate_step(q, here, j, target, v, 0.01, 5.0, 0.0)
    assert np.allclose(got, q + 0.01 * np.linalg.solve(j, v + 5.0 * (target - here)))


def test_the_wrist_pose_moves_the_gripper_and_its_jacobian(dyn):
    q, wrist = np.array([0.2, -0.3, 0.5]), np.array([0.4, 1.0])
    assert not np.allclose(dyn.gripper_position(q, wrist), dyn.gripper_position(q))
    eps = 1e-6
    fd = np.column_stack(
        [
            (dyn.gripper_position(q + eps * e, wrist) - dyn.gripper_position(q - eps * e, wrist))
            / (2 * eps)
            for e in np.eye(3)
        ]
    )
    assert np.allclose(dyn.jacobian(q, wrist), fd, atol=1e-8)
