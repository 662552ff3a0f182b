"""Resolved-rate motion: the gripper along a straight line through the arm's Jacobian (§8.2b).

Whitney's resolved motion rate control (1969; Paul 1981, the thesis's ref. [1], ch. 7),
with the drift of integrating joint rates corrected in closed loop on the commanded pose
(closed-loop inverse kinematics, Siciliano, Sciavicco, Villani & Oriolo, *Robotics*,
2009, §3.7)::

    p(t) = x0 + s(t)(x1 − x0),  s(t) = min(1, t v / |x1 − x0|)         the straight line
    ẋ_cmd = ṗ(t) + Kc (p(t) − f(q_ref))
    q̇_ref = Jᵀ (J Jᵀ + λ² I)⁻¹ ẋ_cmd                 damped least squares (λ: near
                                                       singular poses stay bounded)
    q_ref ← q_ref + T q̇_ref,   written with POSITN (the analog servos track it)

The sample is :func:`twin.dynamics.resolved_rate_step` (the pendant's Cartesian jog runs
the same one). ``f`` and ``J`` are the gripper centre's position and Jacobian
(:meth:`twin.dynamics.ArmDynamics.gripper_position`, :meth:`~twin.dynamics.ArmDynamics.jacobian`).
It is a motion law: the joint loops stay the lag networks of ch. 5 (the host writes
references, as GO does, docs/decisions.md#digital-seat), so it needs no Lab Master DAC and
moves all three DC joints at once.
"""

from __future__ import annotations

import numpy as np

from controllers.digital.law import Arithmetic, Law
from twin.dynamics import ArmDynamics, resolved_rate_step

__all__ = ["ResolvedRateLaw"]


class ResolvedRateLaw(Law):
    """Straight-line gripper moves by resolved rate.

    Parameters
    ----------
    period_s
        Sample period (s).
    arm
        The arm's model: its ``gripper_position`` ``f(q) -> x`` (m) and ``jacobian``
        ``J(q)`` (m/rad) of the three DC joint angles, and its pot law both ways,
        ``angles_of_pots`` and ``pots_of_angles`` (V ↔ rad).
    speed_m_s
        The line's speed v (m/s).
    gain_per_s
        The drift correction Kc (1/s).
    damping_m
        λ of the damped least squares (m).
    """

    name = "resolved_rate"
    writes_references = True

    def __init__(
        self,
        period_s: float,
        arm: ArmDynamics,
        *,
        speed_m_s: float = 0.05,
        gain_per_s: float = 5.0,
        damping_m: float = 0.01,
    ):
        super().__init__(("body", "shoulder", "elbow"), period_s)
        if not (speed_m_s > 0 and gain_per_s >= 0 and damping_m >= 0):
            raise ValueError("speed_m_s must be > 0, gain_per_s and damping_m >= 0")
        self.arm = arm
        self.speed, self.kc, self.damping = speed_m_s, gain_per_s, damping_m
        self.q_ref = np.zeros(3)
        self.start = np.zeros(3)
        self.goal = np.zeros(3)
        self.t = 0.0

    def reset(self, pots_v: np.ndarray, references_v: np.ndarray) -> None:
        """Start at the pose of the pots, with a line to the references' pose."""
        self.q_ref = self.arm.angles_of_pots(np.asarray(pots_v, dtype=float))
        self._plan(np.asarray(references_v, dtype=float))

    def _plan(self, references_v: np.ndarray) -> None:
        """A new line from the commanded pose to the pose of ``references_v``."""
        self.planned_for = references_v.copy()
        self.start = self.arm.gripper_position(self.q_ref)
        self.goal = self.arm.gripper_position(self.arm.angles_of_pots(references_v))
        self.t = 0.0

    def path(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The line's point and velocity at ``t`` s after the start (m, m/s)."""
        span = self.goal - self.start
        length = float(np.linalg.norm(span))
        if length == 0.0:
            return self.goal.copy(), np.zeros(3)
        s = min(1.0, t * self.speed / length)
        velocity = span / length * self.speed if s < 1.0 else np.zeros(3)
        return self.start + s * span, velocity

    def update(self, references_v: np.ndarray, pots_v: np.ndarray) -> np.ndarray:
        """One sample: the joint references (V) to write with POSITN (a changed
        ``references_v`` starts a new line from where the command is: a jog)."""
        refs = np.asarray(references_v, dtype=float)
        if not np.array_equal(refs, self.planned_for):
            self._plan(refs)
        self.t += self.period_s
        p, pdot = self.path(self.t)
        q, arm = self.q_ref, self.arm
        self.q_ref = resolved_rate_step(
            q,
            arm.gripper_position(q),
            arm.jacobian(q),
            p,
            pdot,
            self.period_s,
            self.kc,
            self.damping,
        )
        return arm.pots_of_angles(self.q_ref)

    def arithmetic(self) -> Arithmetic:
        """The line (12), the correction (9), J Jᵀ + λ²I (30), a 3×3 solve (~30), Jᵀ·
        (15), the integration (6); the position and Jacobian: a forward-kinematics pass
        of three links priced as a Newton-Euler pass."""
        from controllers.digital.independent import NEWTON_EULER_FLOPS

        return Arithmetic(additions=50, multiplications=52, library_flops=NEWTON_EULER_FLOPS)
