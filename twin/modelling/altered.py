"""Altered copies of the arm's MJCF: another plant to identify or sweep (thesis §4.2, §4.7).

:class:`PlantChanges` is the one vocabulary of changes a user, a test or a sweep names:
factors on a DC joint's motor and link parameters (resistance, inductance, rotor
armature, damping, gear, link mass, dry friction, K, the pots' span), shifts and
additions (the pot's zero, a payload, a drive offset) and, optionally, no friction at
all, on one DC joint or on all three (:data:`ALL_JOINTS`, as a sweep's variants do). They
are applied through the MJCF's one editor (:mod:`twin.mjcf.editor`): :func:`altered_spec`
gives the edited ``MjSpec``, :func:`write_altered_model` writes the altered copy as one
self-contained MJCF file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco

from twin.mjcf.editor import Edit, edited_spec, write_edited
from twin.modelling.joint_parameters import DC_JOINTS

__all__ = ["ALL_JOINTS", "PlantChanges", "altered_spec", "write_altered_model"]

#: The ``joint`` of :class:`PlantChanges` that changes every DC joint at once.
ALL_JOINTS = "all"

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
#: Each shift or addition of :class:`PlantChanges` and the editor's quantity it sets.
_VALUES = {"pot_zero_rad": "pot_zero", "payload_kg": "payload", "drive_offset_v": "drive_offset"}
#: Quantities edited once, on the first joint changed: every link the joint moves (the
#: body joint's: all of them), the one span all pots share, the one payload.
_ONCE = ("link_mass", "pot_span", "payload")


@dataclass(frozen=True)
class PlantChanges:
    """Factors applied to DC joints' parameters in an MjSpec copy (1 = unchanged).

    ``joint`` is the DC joint changed, or :data:`ALL_JOINTS` for all three. ``damping``
    scales both the motor's and the joint's viscous damping; ``link_mass`` the mass and
    inertia of every body the joint moves (with :data:`ALL_JOINTS`, the body joint's: the
    column and everything it carries); ``coulomb`` and ``static`` the joint's LuGre
    Coulomb and static levels (the static one with the peak of its position-dependent
    profile, so the dead-space scales), another friction to test a method on;
    ``friction=False`` removes the LuGre friction of all DC motors (and the
    position-dependent static levels). ``motor_constant`` scales K; ``pot_span`` the pots'
    span (all three DC joints'); ``pot_zero_rad`` shifts the joint's range (rad, the pot's
    zero with it); ``payload_kg`` puts a mass in the gripper; ``drive_offset_v`` sets the
    joint's drive offset (V at the armature). All factors 1 and no shift leave the spec
    untouched, so it compiles bit for bit to the model of the file.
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
        if self.joint not in (*DC_JOINTS, ALL_JOINTS):
            raise ValueError(f"joint must be one of {(*DC_JOINTS, ALL_JOINTS)}, got {self.joint!r}")
        for name in (*self.FACTORS, *_VALUES):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"{name} must be a number, got {value!r}")
        self.edits()  # the editor checks every factor

    @property
    def joints(self) -> tuple[str, ...]:
        """The DC joints changed."""
        return DC_JOINTS if self.joint == ALL_JOINTS else (self.joint,)

    @property
    def nominal(self) -> bool:
        """True when nothing changes (the spec stays the file's, bit for bit)."""
        return not self.edits()

    def edits(self) -> list[Edit]:
        """The changes in the editor's vocabulary (:class:`twin.mjcf.editor.Edit`).

        Returns
        -------
        list of Edit
            One per quantity and joint whose factor is not 1 (`_ONCE`'s on the first
            joint only), one per shift or addition that is not 0, then, without friction,
            its removal on every DC joint.
        """
        joints = self.joints
        out = []
        for name, quantities in _QUANTITIES.items():
            factor = getattr(self, name)
            if factor != 1.0:
                on = joints[:1] if name in _ONCE else joints
                out += [Edit(q, j, scale=factor) for q in quantities for j in on]
        for name, quantity in _VALUES.items():
            value = getattr(self, name)
            if value != 0.0:
                on = joints[:1] if quantity in _ONCE else joints
                out += [Edit(quantity, j, value=value) for j in on]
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
