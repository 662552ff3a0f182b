"""The arm's rigid-body model for host control laws: inverse dynamics, gravity, Jacobian (§8.2b).

The digital laws of :mod:`controllers.digital` need what a 1987 designer would have
derived from the arm's drawings: the joint torques a motion needs (computed torque), the
gravity torques (independent-joint control with gravity compensation) and the gripper's
Cartesian velocity per joint rate (resolved rate). Here they come from the MJCF, compiled
on its own (:class:`ArmDynamics` never touches a running twin's state: it is the host's
model of the arm, so a law tuned on the nominal MJCF meets an altered plant honestly).

Equations (SI inside; pot volts at the boundary, the host's own unit):

* angles from pots, the pot law of :class:`twin.arm.Arm`: ``q = mid + v_pot / K_pot``
  (``K_pot`` = pot span over the joint range, V/rad; ``mid`` the range's centre);
* inverse dynamics, MuJoCo's ``mj_inverse`` (Lagrange's equations of ch. 4's opening,
  with coupling, centripetal and Coriolis terms the thesis neglected):
  ``τ = M(q) q̈ + c(q, q̇) + g(q) − τ_passive``, the wrist, spool and jaws held;
* the DC motor of eqs 4.1-2, 4.1-3 with the inductance's transient neglected
  (``L di/dt`` ≈ 0 at the laws' rates): ``v_a = R τ / (N K_t) + K_v N q̇``, read from the
  compiled ``dcmotor`` (``gainprm`` = R, K; gear N; K_t = K_v = K);
* the gripper centre's position (site ``grip_centre``) and its 3×3 translational
  Jacobian with respect to the three DC joints (``mj_jacSite``), the wrist at its home
  pose or at the pitch and roll given;
* one sample of closed-loop resolved rate (Whitney 1969; Siciliano, Sciavicco, Villani &
  Oriolo, *Robotics*, 2009, §3.7), shared by the resolved-rate law and the pendant's
  Cartesian jog: ``q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ (ṗ + Kc (p − f(q)))``, ``q ← q + T q̇``
  (damped least squares: λ keeps the rates bounded at a singular pose).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from thesis import DC_JOINTS

__all__ = [
    "ArmDynamics",
    "MotorConstants",
    "GRIP_SITE",
    "damped_joint_rates",
    "resolved_rate_step",
]

#: The site the resolved-rate law moves in straight lines.
GRIP_SITE = "grip_centre"


@dataclass(frozen=True)
class MotorConstants:
    """One DC joint's motor as the MJCF declares it."""

    resistance_ohm: float
    torque_constant_nm_per_a: float  #: K_t = K_v (V·s/rad)
    gear: float

    @property
    def stall_torque_nm_per_v(self) -> float:
        """Joint torque per armature volt at stall, N·K_t/R (N·m/V)."""
        return self.gear * self.torque_constant_nm_per_a / self.resistance_ohm

    @property
    def back_emf_v_per_rad_s(self) -> float:
        """Armature volts per joint rad/s of back e.m.f., K_v·N (V·s/rad)."""
        return self.torque_constant_nm_per_a * self.gear


class ArmDynamics:
    """The MJCF's rigid-body model of the arm, for host-side laws.

    Parameters
    ----------
    model_path
        MJCF scene (default ``models/scene.xml``).
    """

    def __init__(self, model_path: str | Path | None = None):
        from twin.mjcf.paths import scene_path

        path = Path(model_path) if model_path is not None else scene_path()
        self.model = mujoco.MjModel.from_xml_path(str(path))
        self.data = mujoco.MjData(self.model)
        m = self.model
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in DC_JOINTS]
        self._qadr = [int(m.jnt_qposadr[i]) for i in jid]
        wid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in ("pitch", "roll")]
        self._wrist_adr = [int(m.jnt_qposadr[i]) for i in wid]
        self._vadr = [int(m.jnt_dofadr[i]) for i in jid]
        lo, hi = m.jnt_range[jid, 0], m.jnt_range[jid, 1]
        span = float(m.numeric_data[m.numeric_adr[_numeric_id(m, "pot_span_v")]])
        self._mid = (lo + hi) / 2.0
        self._pot_gain = span / (hi - lo)
        key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
        self._qpos0 = m.key_qpos[key].copy()
        self._site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, GRIP_SITE)
        self.motors = tuple(_motor(m, name) for name in DC_JOINTS)

    def pot_v_per_rad(self) -> np.ndarray:
        """The three DC pots' gains (V/rad)."""
        return self._pot_gain.copy()

    def angles_of_pots(self, pots_v: Sequence[float]) -> np.ndarray:
        """Joint angles of pot voltages.

        Parameters
        ----------
        pots_v
            Body, shoulder, elbow pot voltages (V).

        Returns
        -------
        numpy.ndarray
            Angles (rad).
        """
        return self._mid + np.asarray(pots_v, dtype=float) / self._pot_gain

    def pots_of_angles(self, angles_rad: Sequence[float]) -> np.ndarray:
        """Pot voltages of joint angles (the inverse of :meth:`angles_of_pots`).

        Parameters
        ----------
        angles_rad
            Body, shoulder, elbow angles (rad).

        Returns
        -------
        numpy.ndarray
            Volts.
        """
        return (np.asarray(angles_rad, dtype=float) - self._mid) * self._pot_gain

    def _pose(
        self,
        q: Sequence[float],
        qd: Sequence[float] | None = None,
        wrist: Sequence[float] | None = None,
    ) -> None:
        d = self.data
        d.qpos[:] = self._qpos0
        d.qvel[:] = 0.0
        d.qacc[:] = 0.0
        for i, adr in enumerate(self._qadr):
            d.qpos[adr] = q[i]
        if wrist is not None:
            for i, adr in enumerate(self._wrist_adr):
                d.qpos[adr] = wrist[i]
        if qd is not None:
            for i, adr in enumerate(self._vadr):
                d.qvel[adr] = qd[i]

    def torques(self, q: Sequence[float], qd: Sequence[float], qdd: Sequence[float]) -> np.ndarray:
        """Joint torques of a motion (inverse dynamics), wrist and gripper held.

        Parameters
        ----------
        q, qd, qdd
            Body, shoulder, elbow angles (rad), rates (rad/s), accelerations (rad/s²).

        Returns
        -------
        numpy.ndarray
            Torques on the three DC joints (N·m).
        """
        m, d = self.model, self.data
        self._pose(q, qd)
        for i, adr in enumerate(self._vadr):
            d.qacc[adr] = qdd[i]
        mujoco.mj_inverse(m, d)
        return np.array([d.qfrc_inverse[a] + d.qfrc_passive[a] for a in self._vadr])

    def voltages(self, q: Sequence[float], qd: Sequence[float], qdd: Sequence[float]) -> np.ndarray:
        """Armature voltages that produce a motion (inverse dynamics through the motor).

        Parameters
        ----------
        q, qd, qdd
            The motion, as :meth:`torques` takes it (rad, rad/s, rad/s²).

        Returns
        -------
        numpy.ndarray
            Armature volts, ``R τ/(N K_t) + K_v N q̇`` per joint.
        """
        tau = self.torques(q, qd, qdd)
        return np.array(
            [
                t / mc.stall_torque_nm_per_v + mc.back_emf_v_per_rad_s * w
                for t, mc, w in zip(tau, self.motors, qd, strict=True)
            ]
        )

    def gravity_voltages(self, q: Sequence[float]) -> np.ndarray:
        """Armature voltages that hold the arm still against gravity at ``q``.

        Parameters
        ----------
        q
            Body, shoulder, elbow angles (rad).

        Returns
        -------
        numpy.ndarray
            Volts (the negative of :meth:`twin.arm.Arm.gravity_voltage`'s disturbance).
        """
        zero = (0.0, 0.0, 0.0)
        return self.voltages(q, zero, zero)

    def inertia(self, q: Sequence[float]) -> np.ndarray:
        """The DC joints' 3×3 block of the joint-space inertia matrix at ``q`` (kg·m²)."""
        m, d = self.model, self.data
        self._pose(q)
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        return full[np.ix_(self._vadr, self._vadr)]

    def gripper_position(
        self, q: Sequence[float], wrist: Sequence[float] | None = None
    ) -> np.ndarray:
        """The gripper centre's world position.

        Parameters
        ----------
        q
            Body, shoulder, elbow angles (rad).
        wrist
            Pitch and roll angles (rad); ``None``: the home keyframe's.

        Returns
        -------
        numpy.ndarray
            x, y, z (m).
        """
        self._pose(q, wrist=wrist)
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self._site].copy()

    def jacobian(self, q: Sequence[float], wrist: Sequence[float] | None = None) -> np.ndarray:
        """∂(gripper centre position)/∂(body, shoulder, elbow).

        Parameters
        ----------
        q, wrist
            The pose, as :meth:`gripper_position` takes it (rad).

        Returns
        -------
        numpy.ndarray
            3×3 (m/rad), a column per DC joint.
        """
        m, d = self.model, self.data
        self._pose(q, wrist=wrist)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        jacp = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jacp, None, self._site)
        return jacp[:, self._vadr]


def damped_joint_rates(jacobian: np.ndarray, xdot: np.ndarray, damping: float) -> np.ndarray:
    """Joint rates giving the Cartesian velocity ``xdot``, damped least squares.

    Parameters
    ----------
    jacobian
        3×3 (m/rad).
    xdot
        Cartesian velocity (m/s).
    damping
        λ (m), >= 0.

    Returns
    -------
    numpy.ndarray
        ``Jᵀ (J Jᵀ + λ² I)⁻¹ ẋ`` (rad/s).
    """
    j = np.asarray(jacobian, dtype=float)
    return j.T @ np.linalg.solve(j @ j.T + damping**2 * np.eye(j.shape[0]), xdot)


def resolved_rate_step(
    q: np.ndarray,
    position: np.ndarray,
    jacobian: np.ndarray,
    target: np.ndarray,
    velocity: np.ndarray,
    period_s: float,
    gain_per_s: float,
    damping_m: float,
) -> np.ndarray:
    """One sample of closed-loop resolved rate: the joint angles after it.

    Parameters
    ----------
    q
        Joint angles now (rad).
    position, jacobian
        ``f(q)`` (m) and ``J(q)`` (m/rad) at ``q``.
    target, velocity
        The path's point (m) and velocity (m/s) at the sample's time.
    period_s
        T (s).
    gain_per_s
        The drift correction Kc (1/s).
    damping_m
        λ (m).

    Returns
    -------
    numpy.ndarray
        ``q + T Jᵀ (J Jᵀ + λ² I)⁻¹ (ṗ + Kc (p − f(q)))`` (rad).
    """
    xdot = np.asarray(velocity, dtype=float) + gain_per_s * (np.asarray(target) - position)
    return np.asarray(q, dtype=float) + period_s * damped_joint_rates(jacobian, xdot, damping_m)


def _numeric_id(m: mujoco.MjModel, name: str) -> int:
    i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if i < 0:
        raise ValueError(f"the MJCF has no numeric {name!r}")
    return i


def _motor(m: mujoco.MjModel, name: str) -> MotorConstants:
    aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
    return MotorConstants(
        resistance_ohm=float(m.actuator_gainprm[aid, 0]),
        torque_constant_nm_per_a=float(m.actuator_gainprm[aid, 1]),
        gear=float(m.actuator_gear[aid, 0]),
    )
