"""Altered copies of the arm's MJCF: another plant to identify (thesis §4.2, §4.7).

:class:`PlantChanges` names factors on one DC joint's motor and link parameters
(resistance, inductance, rotor armature, damping, gear, link mass, dry friction) and,
optionally, no friction at all: how a user or a test makes a different plant to identify.
They are applied through the MJCF's one editor (:mod:`twin.mjcf.editor`);
:func:`write_altered_model` writes the altered copy as one self-contained MJCF file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco

from twin.mjcf.editor import Edit, edited_spec, write_edited
from twin.modelling.joint_parameters import DC_JOINTS

__all__ = ["PlantChanges", "altered_spec", "write_altered_model"]

#: Each factor of :class:`PlantChanges` and the editor's quantities it scales.
_QUANTITIES: dict[str, tuple[str, ...]] = {
    "resistance": ("resistance",),
    "inductance": ("inductance",),
    "armature": ("armature",),
    "damping": ("motor_damping", "joint_damping"),
    "gear": ("gear",),
    "link_mass": ("link_mass",),
    "coulomb": ("coulomb",),
    "static": ("static",),
    "motor_constant": ("motor_constant",),
    "pot_span": ("pot_span",),
}


@dataclass(frozen=True)
class PlantChanges:
    """Factors applied to one joint's parameters in an MjSpec copy (1 = unchanged).

    ``damping`` scales both the motor's and the joint's viscous damping; ``link_mass``
    the mass and inertia of every body the joint moves; ``coulomb`` and ``static`` the
    joint's LuGre Coulomb and static levels (the static one with the peak of its
    position-dependent profile), another friction to test a method on;
    ``friction=False`` removes the LuGre friction of all DC motors (and the
    position-dependent static levels). ``motor_constant`` scales K; ``pot_span`` the pots'
    span (all three DC joints'); ``pot_zero_rad`` shifts the joint's range (rad, the pot's
    zero with it); ``payload_kg`` puts a mass in the gripper; ``drive_offset_v`` sets the
    joint's drive offset (V at the armature).
    """

    joint: str = "body"
    resistance: float = 1.0
    inductance: float = 1.0
    armature: float = 1.0
    damping: float = 1.0
    gear: float = 1.0
    link_mass: float = 1.0
    coulomb: float = 1.0
    static: float = 1.0
    friction: bool = True
    motor_constant: float = 1.0
    pot_span: float = 1.0
    pot_zero_rad: float = 0.0
    payload_kg: float = 0.0
    drive_offset_v: float = 0.0

    FACTORS = tuple(_QUANTITIES)

    def __post_init__(self) -> None:
        self.edits()  # the editor checks the joint and every factor

    def edits(self) -> list[Edit]:
        """The changes in the editor's vocabulary (:class:`twin.mjcf.editor.Edit`).

        Returns
        -------
        list of Edit
            One per quantity (a factor of 1 included: R and L are always recomputed),
            then, without friction, its removal on every DC joint.
        """
        out = [
            Edit(quantity, self.joint, scale=getattr(self, name))
            for name, quantities in _QUANTITIES.items()
            for quantity in quantities
        ]
        values = {"pot_zero": self.pot_zero_rad, "payload": self.payload_kg}
        values["drive_offset"] = self.drive_offset_v
        out += [Edit(q, self.joint, value=v) for q, v in values.items() if v != 0.0]
        if not self.friction:
            out += [Edit("friction", j, value=0.0) for j in DC_JOINTS]
        return out


def altered_spec(changes: PlantChanges, base: str | Path | None = None) -> mujoco.MjSpec:
    """The MjSpec of ``base`` (default ``models/scene.xml``) with ``changes`` applied.

    Parameters
    ----------
    changes : PlantChanges
        The factors.
    base : path, optional
        The MJCF to start from.

    Returns
    -------
    mujoco.MjSpec
        The edited spec (not compiled).
    """
    return edited_spec(changes.edits(), base)


def write_altered_model(
    changes: PlantChanges, out_path: str | Path, base: str | Path | None = None
) -> Path:
    """Write the altered MJCF (one self-contained file) to ``out_path``.

    Parameters
    ----------
    changes : PlantChanges
        The factors.
    out_path : path
        Where to write.
    base : path, optional
        The MJCF to start from (default ``models/scene.xml``).

    Returns
    -------
    Path
        ``out_path``.
    """
    return write_edited(altered_spec(changes, base), out_path)
