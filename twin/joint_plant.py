"""The grey-box's one-joint plant compiled: its Python side (thesis §4.2, §4.7).

`twin._joint_plant` (C, ``twin/_joint_plant.c``, built at install by ``setup.py``) steps
the single-hinge ``dcmotor`` model of `twin.modelling.single_joint.JointPlant` through a
record in one call: the drive held per sample and delayed, the static-friction levels of
twin-side addition 3 set from the angle on their grid, and each physics step ``mj_step``'s
own arithmetic for that model written out, bit for bit
(docs/decisions.md#greybox-compiled-plant). This module loads it, refuses a missing build or
one made from another source than the ``_joint_plant.c`` beside it (one clear line naming
the rebuild, not a silent fall-back to the slower MuJoCo path), and reads the constants
the C steps with from the compiled mjModel and its mass matrix, so the model's numbers
keep their one home.

``TASROBOT_GREYBOX=mujoco`` in the environment selects the reference: every rollout by
MuJoCo's own ``mj_step`` (`twin.modelling.single_joint.JointPlant`'s MuJoCo path).
"""

from __future__ import annotations

import functools
from pathlib import Path
from types import ModuleType

import mujoco
import numpy as np

from twin import compiled

__all__ = [
    "CONSTANTS",
    "PROFILE",
    "REFERENCE_ENV",
    "SOURCE",
    "JointPlantBuildError",
    "compiled_module",
    "constants",
    "rollout",
]

#: The C source the compiled module is built from.
SOURCE = Path(__file__).with_name("_joint_plant.c")
#: Environment variable: ``mujoco`` selects MuJoCo's ``mj_step`` for every rollout
#: (`twin.compiled.environment_selects`).
REFERENCE_ENV = "TASROBOT_GREYBOX"
#: The constants the C steps with, in its order (SI; the drive offset's torque last, N·m).
CONSTANTS = (
    "timestep_s",
    "mass_kg_m2",
    "damping_nms_per_rad",
    "gear",
    "resistance_ohm",
    "motor_constant_nm_per_a",
    "electrical_time_constant_s",
    "bristle_stiffness",
    "bristle_damping",
    "coulomb_nm",
    "static_nm",
    "stribeck_rad_per_s",
    "applied_torque_nm",
)
#: The static-friction profile's fields, in the C's order: the record's start angle (rad),
#: the update interval (physics steps), the tight spot's centre, half-width and flank
#: (rad), its peak level and the base level (armature V; only their ratio is used).
PROFILE = ("start_rad", "every_steps", "centre_rad", "half_rad", "flank_rad", "peak", "base")


class JointPlantBuildError(RuntimeError):
    """The compiled one-joint plant is missing or was built from another source."""


@functools.cache
def compiled_module() -> ModuleType:
    """The built `twin._joint_plant`, checked against `SOURCE`.

    Returns
    -------
    module
        `twin._joint_plant`.

    Raises
    ------
    JointPlantBuildError
        Not built, or built from a source whose SHA-256 differs from `SOURCE`'s.
    """
    module = compiled.checked_module("twin._joint_plant", SOURCE, JointPlantBuildError)
    if module.CONSTANTS != len(CONSTANTS) or module.PROFILE != len(PROFILE):
        raise JointPlantBuildError(f"twin._joint_plant takes other constants: {compiled.REBUILD}")
    return module


def constants(model: mujoco.MjModel, torque_nm: float) -> tuple[float, ...]:
    """The C's constants (`CONSTANTS`) of a one-joint ``dcmotor`` model.

    Parameters
    ----------
    model
        The compiled model of `twin.modelling.single_joint.JointPlant.build` (one hinge,
        one ``dcmotor`` actuator with a current state).
    torque_nm
        The constant ``qfrc_applied`` of the drive offset (N·m).

    Returns
    -------
    tuple of float
        The timestep (s), the joint's mass matrix at rest (kg·m², MuJoCo's own, armature
        included), damping, gear, the ``dcmotor``'s resistance, motor constant, electrical
        time constant, bristle stiffness and damping, Coulomb and static levels and
        Stribeck velocity (MuJoCo's units), and ``torque_nm``.
    """
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    gain, dyn = model.actuator_gainprm[0], model.actuator_dynprm[0]
    bias = model.actuator_biasprm[0]
    return tuple(
        float(c)
        for c in (
            model.opt.timestep,
            data.M[0],
            model.dof_damping[0],
            model.actuator_gear[0, 0],
            gain[0],
            gain[1],
            dyn[0],
            dyn[5],
            dyn[6],
            bias[3],
            bias[4],
            bias[5],
            torque_nm,
        )
    )


def rollout(
    consts: tuple[float, ...],
    volts: np.ndarray,
    per: int,
    delay: int,
    profile: tuple[float, ...] | None = None,
) -> np.ndarray | None:
    """The joint's angle at every sample instant of a record, stepped in C.

    Parameters
    ----------
    consts
        `constants` of the model.
    volts
        Armature voltage per sample (V), held ``per`` physics steps.
    per
        Physics steps per sample (at least 1).
    delay
        Physics steps from a sample instant to its voltage acting (the first ``delay``
        steps are driven with 0 V).
    profile
        The static-friction profile (`PROFILE`), or None for the model's own levels.

    Returns
    -------
    numpy.ndarray or None
        Angles (rad from the start; 0 at the first sample), or None where ``mj_step``
        would have reset the simulation (a state not finite or beyond ``mjMAXVAL``).
    """
    volts = np.ascontiguousarray(volts, dtype=float)
    out = np.empty_like(volts)
    status = compiled_module().rollout(
        consts, volts, int(per), int(delay), out, None if profile is None else tuple(profile)
    )
    return None if status else out
