"""A DC joint's true linear model, by finite differences of the MJCF (thesis §4.2, §4.7).

:func:`linear_model_fd` gives the joint's linear model ``k/(s(T3 s+1)(T4 s+1))`` computed
independently of any estimator: ``mujoco.mjd_transitionFD`` on the frictionless copy at a
given pose (the experiment's is in its record: a heavy arm sags on its servos), the other
joints held (their inertia made huge, as their servos hold them during §4.5's experiment),
with a 10 µs timestep so the finite-difference transition is the continuous model to O(dt).
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
import scipy.linalg

import thesis
from twin.mjcf.editor import Edit, edited_spec, write_edited
from twin.modelling.joint_parameters import DC_JOINTS, place_joints

__all__ = ["LinearPlant", "linear_model_fd"]


@dataclass(frozen=True)
class LinearPlant:
    """``k/(s(T3 s+1)(T4 s+1))`` pot V per DAC V, from finite differences of the MJCF.

    ``poles`` are the continuous non-zero poles (1/s); T3/T4 are None when they are complex.
    """

    k: float
    T3: float | None
    T4: float | None
    poles: tuple[complex, ...] = field(repr=False)
    identification_gain: float = thesis.IDENTIFICATION_GAIN


def linear_model_fd(
    model_path: str | Path | None,
    joint: str,
    *,
    identification_gain: float | None = None,
    joint_angles_rad: Sequence[float] | None = None,
) -> LinearPlant:
    """The joint's linear model from ``mjd_transitionFD`` on the frictionless copy.

    At the pose ``joint_angles_rad`` (body..roll, rad; default ``home``), fixture on —
    give the experiment's pose (a record's ``twin_parameters["joint_angles_rad"]``) for
    the truth of that experiment: a heavy arm sags on its servos, and the body's inertia
    moves with the reach (docs/decisions.md#identification-pose). The other joints are
    held by giving them a huge armature; timestep 10 µs, so ``A_d = exp(A_c·dt)`` and
    ``A_c = logm(A_d)/dt``; the velocity constant from the steady state of the (velocity,
    current) subsystem.

    Parameters
    ----------
    model_path : path or None
        The MJCF (None: ``models/scene.xml``).
    joint : str
        ``body``, ``shoulder`` or ``elbow``.
    identification_gain : float, optional
        G_id (default the analog board's, thesis/).
    joint_angles_rad : sequence of float, optional
        The pose, rad (body..roll).

    Returns
    -------
    LinearPlant
        k (pot V/s per DAC V), T3 ≤ T4 (s; None if complex) and the poles (1/s).
    """
    from twin.analog_board import DEFAULT_IDENTIFICATION_GAIN
    from twin.arm import Arm

    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    g_id = DEFAULT_IDENTIFICATION_GAIN if identification_gain is None else identification_gain
    spec = edited_spec([Edit("friction", j, value=0.0) for j in DC_JOINTS], model_path)
    with tempfile.TemporaryDirectory() as tmp:
        path = write_edited(spec, Path(tmp) / "frictionless.xml")
        arm = Arm(path, fixture=joint)
        if joint_angles_rad is not None:
            place_joints(arm, joint_angles_rad)
        # the MJCF's physics at the arm's pose and fixture, without the twin's drive-delay
        # buffer (mjd_transitionFD does not take delays)
        m, d = arm.bare_copy()
    aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, joint)
    jid = int(m.actuator_trnid[aid, 0])
    dof = int(m.jnt_dofadr[jid])
    others = [i for i in range(m.nv) if i != dof]
    m.dof_armature[others] += 1e6
    m.opt.timestep = 1e-5
    d.ctrl[:] = 0.0
    d.qvel[:] = 0.0
    d.act[:] = 0.0
    mujoco.mj_forward(m, d)
    nx = 2 * m.nv + m.na
    a_d = np.zeros((nx, nx))
    b_d = np.zeros((nx, m.nu))
    mujoco.mjd_transitionFD(m, d, 1e-7, True, a_d, b_d, None, None)
    cur = 2 * m.nv + int(m.actuator_actadr[aid])
    idx = [dof, m.nv + dof, cur]
    a_c = np.real(scipy.linalg.logm(a_d[np.ix_(idx, idx)])) / m.opt.timestep
    b_c = b_d[idx, aid] / m.opt.timestep
    sub = a_c[1:, 1:]
    vel_per_volt = float(-np.linalg.solve(sub, b_c[1:])[0])
    poles = np.linalg.eigvals(sub)
    k = g_id * arm.pot_v_per_rad(DC_JOINTS.index(joint)) * vel_per_volt
    if np.all(np.abs(poles.imag) < 1e-9 * np.abs(poles.real).max()):
        t3, t4 = sorted(float(t) for t in -1.0 / poles.real)
        return LinearPlant(float(k), t3, t4, tuple(poles), g_id)
    return LinearPlant(float(k), None, None, tuple(poles), g_id)
