"""The host's arm model against the twin's own lookups and finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from thesis import DC_JOINTS
from twin.arm import Arm
from twin.dynamics import ArmDynamics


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
