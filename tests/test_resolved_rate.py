"""Resolved rate: the discrete system by hand, and straight lines on the arm's model."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import dlsim

from controllers.digital.resolved_rate import ResolvedRateLaw


class _IdentityArm:
    """An arm whose pots, joint angles and gripper position are one vector: J = I."""

    def gripper_position(self, q):
        return np.asarray(q, dtype=float)

    def jacobian(self, q):
        return np.eye(3)

    angles_of_pots = pots_of_angles = gripper_position


def _identity_law(t, speed, kc):
    return ResolvedRateLaw(t, _IdentityArm(), speed_m_s=speed, gain_per_s=kc, damping_m=0.0)


def test_identity_kinematics_follow_the_discrete_system_scipy_simulates():
    t, speed, kc = 0.01, 0.5, 5.0
    law = _identity_law(t, speed, kc)
    law.reset(np.zeros(3), np.zeros(3))
    goal = np.array([1.0, 0.0, 0.0])
    refs = np.array([law.update(goal, np.zeros(3))[0] for _ in range(400)])
    times = t * np.arange(1, 401)
    p = np.minimum(1.0, times * speed)
    pdot = np.where(times * speed < 1.0, speed, 0.0)
    # q_k = (1 - T Kc) q_{k-1} + T (pdot_k + Kc p_k)
    _, q = dlsim(([1.0, 0.0], [1.0, -(1 - t * kc)], t), t * (pdot + kc * p))
    assert np.allclose(refs, q[:, 0], atol=1e-12)
    assert refs[-1] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.slow
def test_a_move_on_the_arm_model_keeps_the_gripper_on_the_line():
    from twin.dynamics import ArmDynamics

    arm = ArmDynamics()
    law = ResolvedRateLaw(0.05, arm, speed_m_s=0.1)
    law.reset(np.zeros(3), np.zeros(3))
    goal = np.array([3.0, 2.0, -1.0])
    a, b = (
        arm.gripper_position(arm.angles_of_pots(np.zeros(3))),
        arm.gripper_position(arm.angles_of_pots(goal)),
    )
    u = (b - a) / np.linalg.norm(b - a)
    worst = 0.0
    for _ in range(150):
        x = arm.gripper_position(arm.angles_of_pots(law.update(goal, np.zeros(3))))
        worst = max(worst, np.linalg.norm((x - a) - u * ((x - a) @ u)))
    assert worst < 2e-3
    assert np.allclose(law.update(goal, np.zeros(3)), goal, atol=1e-3)
