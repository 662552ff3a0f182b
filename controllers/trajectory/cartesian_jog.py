"""Cartesian jogging: the gripper centre along x, y or z through the arm's Jacobian (§8.2b).

§8.2(b) lists resolved-rate motion among the controllers the thesis left for later; on
the pendant it moves the teach arm's gripper centre along a world axis while LEARN makes
the manipulator follow (§7.2b), so a straight approach can be taught without composing
it from joint jogs. A press moves the commanded point ``speed × 0.25 s`` along the axis
(as a joint jog moves a joint; never more than one jog ahead of the commanded point), at
the jog speed; each update integrates the three DC joints by one sample of closed-loop
resolved rate, :func:`twin.dynamics.resolved_rate_step` (the one the resolved-rate law
of :mod:`controllers.digital.resolved_rate` runs)::

    q ← q + T Jᵀ (J Jᵀ + λ² I)⁻¹ (ṗ + Kc (p − f(q)))

with ``p`` the commanded point at the update's start and ``ṗ`` its advance over the
update divided by T (so the gripper arrives with the point and stops there, not one
update ahead of it), and ``f`` and ``J`` the gripper centre's position and Jacobian at
the teach arm's wrist pose (:class:`twin.dynamics.ArmDynamics`, the nominal MJCF). The
wrist is not moved.

A jog stops where it is, the step refused and the reason kept as a notice (never a NaN;
docs/decisions.md#pendant-cartesian-jog):

- a DC joint would leave its range (the edge of the reach in joint space);
- the Jacobian's smallest singular value falls below λ (near a singular pose the damping
  outweighs the motion it asks for);
- the gripper would stray more than :data:`MAX_STRAY_M` from the commanded point (the
  line leaves what the joints can follow).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from thesis import DC_JOINTS
from twin.dynamics import ArmDynamics, resolved_rate_step

__all__ = ["AXES", "CartesianJog", "JogStep", "MAX_STRAY_M"]

#: The world axes a Cartesian jog moves along.
AXES = ("x", "y", "z")
#: Farthest the gripper may stray from the commanded point before the jog stops (m).
MAX_STRAY_M = 0.002
#: Below this distance the commanded point has reached its goal (m).
_ARRIVED_M = 1e-9


class JogStep(NamedTuple):
    """One update of a Cartesian jog."""

    angles: np.ndarray  #: body, shoulder, elbow after the update (rad)
    stopped: str | None  #: why the jog stopped at this update, or ``None``


class CartesianJog:
    """The commanded gripper point and the joint updates that follow it.

    Parameters
    ----------
    ranges_rad
        ``(low, high)`` of body, shoulder and elbow (rad).
    dynamics
        The arm model giving ``f`` and ``J`` (default: the nominal MJCF's).
    gain_per_s
        The drift correction Kc (1/s); ``None``: 1/T at each update, so the whole
        distance from the line is corrected at once (a Newton step onto it).
    damping_m
        λ of the damped least squares (m); also the singular-value floor.
    """

    def __init__(
        self,
        ranges_rad: Sequence[tuple[float, float]],
        dynamics: ArmDynamics | None = None,
        *,
        gain_per_s: float | None = None,
        damping_m: float = 0.01,
    ):
        if len(ranges_rad) != 3:
            raise ValueError("ranges_rad must give 3 (low, high) pairs")
        if not ((gain_per_s is None or gain_per_s >= 0) and damping_m > 0):
            raise ValueError("gain_per_s must be >= 0 (or None) and damping_m > 0")
        self.ranges = np.array(ranges_rad, dtype=float)
        self.dynamics = dynamics if dynamics is not None else ArmDynamics()
        self.kc, self.damping = gain_per_s, float(damping_m)
        self.point: np.ndarray | None = None  # the commanded point (m); None: idle
        self.goal: np.ndarray | None = None

    def position(self, pose: Sequence[float]) -> np.ndarray:
        """The gripper centre of a five-angle pose (rad), x, y, z (m)."""
        return self.dynamics.gripper_position(pose[:3], pose[3:5])

    @property
    def moving(self) -> bool:
        """Whether a commanded point is still on its way to the goal."""
        return self.point is not None

    def push(self, pose: Sequence[float], axis: int, direction: int, step_m: float) -> None:
        """A jog press: the goal ``step_m`` further along ``axis`` (0 x, 1 y, 2 z).

        Parameters
        ----------
        pose
            The five joint angles now (rad); an idle jog starts from their gripper point.
        axis, direction
            The axis and its sense (+1 or -1).
        step_m
            One jog's length (m).
        """
        if self.point is None:
            self.point = self.position(pose)
            self.goal = self.point.copy()
        here = self.point[axis]
        want = self.goal[axis] + direction * step_m
        self.goal[axis] = min(max(want, here - step_m), here + step_m)

    def stop(self) -> None:
        """End the jog where it is."""
        self.point = self.goal = None

    def move(self, pose: Sequence[float], dt: float, speed_m_s: float) -> JogStep:
        """Advance the commanded point by ``speed_m_s × dt`` and follow it with the joints.

        Parameters
        ----------
        pose
            The five joint angles now (rad).
        dt
            Time since the last update (s).
        speed_m_s
            The jog speed (m/s).

        Returns
        -------
        JogStep
            The DC joint angles to take (unchanged when idle or stopped) and why it stopped.
        """
        q, wrist = np.asarray(pose[:3], dtype=float), pose[3:5]
        if self.point is None or dt <= 0:
            return JogStep(q, None)
        gap = self.goal - self.point
        dist = float(np.linalg.norm(gap))
        ahead = self.point + (gap / dist * min(dist, speed_m_s * dt) if dist > 0 else 0.0)
        velocity = (ahead - self.point) / dt
        dyn = self.dynamics
        new = resolved_rate_step(
            q,
            dyn.gripper_position(q, wrist),
            dyn.jacobian(q, wrist),
            self.point,
            velocity,
            dt,
            1.0 / dt if self.kc is None else self.kc,
            self.damping,
        )
        why = self._blocked(new, wrist, ahead, velocity)
        if why is not None:
            self.stop()
            return JogStep(q, why)
        self.point = ahead
        if float(np.linalg.norm(self.goal - ahead)) <= _ARRIVED_M:
            self.stop()
        return JogStep(new, None)

    def _blocked(self, q: np.ndarray, wrist, target: np.ndarray, velocity: np.ndarray):
        """Why the joint angles ``q`` cannot be taken (or ``None``)."""
        where = _direction(velocity)
        if not np.all(np.isfinite(q)):
            return f"Cartesian jog stopped: no joint rates for {where} here"
        for name, a, (lo, hi) in zip(DC_JOINTS, q, self.ranges, strict=True):
            if not lo <= a <= hi:
                end = "upper" if a > hi else "lower"
                return f"Cartesian jog stopped: the {name} is at its {end} limit ({where})"
        jac = self.dynamics.jacobian(q, wrist)
        if np.linalg.svd(jac, compute_uv=False)[-1] < self.damping:
            return f"Cartesian jog stopped: near a singular pose ({where})"
        stray = float(np.linalg.norm(self.dynamics.gripper_position(q, wrist) - target))
        if stray > MAX_STRAY_M:
            return f"Cartesian jog stopped: out of reach ({where})"
        return None


def _direction(velocity: np.ndarray) -> str:
    """``+x``, ``-z``, ... for the largest component of a velocity."""
    k = int(np.argmax(np.abs(velocity)))
    return f"{'+' if velocity[k] >= 0 else '-'}{AXES[k]}"
