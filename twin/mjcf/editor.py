"""The MJCF's one editor: named changes to the DC joints' physics on an MjSpec (§4.2, §5.4).

Every altered copy of the arm — a plant to identify (``twin.modelling.altered``), a sweep's
variant (``twin.modelling.variants``) — is the scene's ``mujoco.MjSpec`` with a tuple of
:class:`Edit` applied by :func:`apply`. One vocabulary of quantities, each a number of the
MJCF of one DC joint (body, shoulder, elbow):

``resistance``, ``inductance``
    The ``dcmotor``'s armature resistance R (Ω, ``gainprm[0]``) and inductance L (H, held
    as the electrical time constant ``dynprm[0]`` = L/R): a joint's two are applied
    together, so changing R keeps L.
``motor_constant``
    The torque constant K (N·m/A, ``gainprm[1]``).
``armature``, ``motor_damping``, ``joint_damping``, ``gear``
    The rotor armature, the motor-side damping, the joint's own damping, the gear ratio.
``link_mass``
    Mass of every geom the joint moves (its body and all below it; a geom without a mass
    has its density changed instead).
``coulomb``, ``static``
    The LuGre Coulomb and static levels (``biasprm[3:5]``, N·m motor side); ``static``
    also sets the peak of ``static_profile_<joint>`` (the tight spot of ``twin.arm``'s
    addition 3), never below the new static level.
``friction``
    Only ``value=0``: no LuGre dry friction at all (no bristle state, no tight spot).
``pot_span``
    The pots' span ``pot_span_v`` (V over the joint range; one number for all three DC
    joints, so the gain of each pot changes).
``pot_zero``
    The joint's range shifted by ``value`` rad (the pot reads 0 V mid-range, so its zero
    moves by that angle).
``payload``
    A point mass of ``value`` kg held in the gripper (a sphere on the wrist's roll link);
    the joint named is the one the payload is for.
``drive_offset``
    The joint's entry of ``drive_offset_v`` (V at the armature, :mod:`twin.drive_offset`),
    the numeric created with zeros when the MJCF has none.

An :class:`Edit` sets a quantity to ``value`` (when given) and then multiplies it by
``scale``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

import thesis
from twin.mjcf.paths import scene_path

__all__ = ["DC_JOINTS", "QUANTITIES", "Edit", "apply", "edited_spec", "write_edited"]

DC_JOINTS = thesis.DC_JOINTS
_PEAK = 3  # index of the peak in static_profile_<joint> (centre, half-width, flank, peak)


@dataclass(frozen=True)
class Edit:
    """One change: ``joint``'s ``quantity`` set to ``value`` (if given), then × ``scale``."""

    quantity: str
    joint: str
    scale: float = 1.0
    value: float | None = None

    def __post_init__(self) -> None:
        if self.quantity not in QUANTITIES:
            raise ValueError(f"unknown MJCF quantity {self.quantity!r}; one of {QUANTITIES}")
        if self.joint not in DC_JOINTS:
            raise ValueError(f"joint must be one of {DC_JOINTS}, got {self.joint!r}")
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"{self.quantity} factor must be > 0, got {self.scale!r}")
        if self.quantity == "friction" and (self.value != 0.0 or self.scale != 1.0):
            raise ValueError("friction can only be removed (value=0)")

    def __call__(self, x: float) -> float:
        """The quantity's new value from its present ``x``."""
        return (x if self.value is None else float(self.value)) * self.scale


def _set_actuator(attr: str) -> Callable[[mujoco.MjSpec, Edit], None]:
    def edit(spec: mujoco.MjSpec, e: Edit) -> None:
        a = spec.actuator(e.joint)
        setattr(a, attr, e(getattr(a, attr)))

    return edit


def _set_vector(attr: str, index: int) -> Callable[[mujoco.MjSpec, Edit], None]:
    def edit(spec: mujoco.MjSpec, e: Edit) -> None:
        a = spec.actuator(e.joint)
        v = np.array(getattr(a, attr), dtype=float)
        v[index] = e(v[index])
        setattr(a, attr, v)

    return edit


def _joint_damping(spec: mujoco.MjSpec, e: Edit) -> None:
    j = spec.joint(e.joint)
    j.damping = np.asarray(j.damping, dtype=float) * e.scale if e.value is None else e.value


def _link_mass(spec: mujoco.MjSpec, e: Edit) -> None:
    todo = [spec.joint(e.joint).parent]
    while todo:
        body = todo.pop()
        todo.extend(body.bodies)
        for g in body.geoms:
            if math.isfinite(g.mass):
                g.mass = e(g.mass)
            else:
                g.density = e(g.density)


def _static(spec: mujoco.MjSpec, e: Edit) -> None:
    _set_vector("biasprm", 4)(spec, e)
    num = spec.numeric(f"static_profile_{e.joint}")
    if num is not None:
        data = np.array(num.data, dtype=float)
        data[_PEAK] = max(e(data[_PEAK]), float(spec.actuator(e.joint).biasprm[4]))
        num.data = data


def _no_friction(spec: mujoco.MjSpec, e: Edit) -> None:
    a = spec.actuator(e.joint)
    bias = np.array(a.biasprm, dtype=float)
    bias[3] = bias[4] = 0.0
    a.biasprm = bias
    dyn = np.array(a.dynprm, dtype=float)
    dyn[5] = dyn[6] = 0.0
    a.dynprm = dyn
    a.actdim = 1  # no bristle state without LuGre
    num = spec.numeric(f"static_profile_{e.joint}")
    if num is not None:
        data = np.array(num.data, dtype=float)
        data[_PEAK] = 0.0
        num.data = data


def _pot_span(spec: mujoco.MjSpec, e: Edit) -> None:
    num = spec.numeric("pot_span_v")
    num.data = np.array([e(float(num.data[0]))])


def _pot_zero(spec: mujoco.MjSpec, e: Edit) -> None:
    j = spec.joint(e.joint)
    shift = math.degrees(e(0.0)) if spec.compiler.degree else e(0.0)
    j.range = np.asarray(j.range, dtype=float) + shift


def _payload(spec: mujoco.MjSpec, e: Edit) -> None:
    body = spec.body("wrist_roll")
    body.add_geom(
        name=f"payload_{e.joint}",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.015, 0, 0],
        pos=[0.045, 0, 0],
        mass=e(0.0),
        contype=0,
        conaffinity=0,
    )


def _drive_offset(spec: mujoco.MjSpec, e: Edit) -> None:
    num = spec.numeric("drive_offset_v")
    if num is None:
        num = spec.add_numeric(name="drive_offset_v", data=np.zeros(len(DC_JOINTS)))
    data = np.array(num.data, dtype=float)
    i = DC_JOINTS.index(e.joint)
    data[i] = e(data[i])
    num.data = data


_EDITORS: dict[str, Callable[[mujoco.MjSpec, Edit], None]] = {
    "motor_constant": _set_vector("gainprm", 1),
    "armature": _set_actuator("armature"),
    "motor_damping": _set_actuator("damping"),
    "joint_damping": _joint_damping,
    "gear": _set_vector("gear", 0),
    "link_mass": _link_mass,
    "coulomb": _set_vector("biasprm", 3),
    "static": _static,
    "friction": _no_friction,
    "pot_span": _pot_span,
    "pot_zero": _pot_zero,
    "payload": _payload,
    "drive_offset": _drive_offset,
}
#: Every quantity an :class:`Edit` may name (the module docstring says what each is).
QUANTITIES = ("resistance", "inductance", *_EDITORS)


def _electrics(spec: mujoco.MjSpec, joint: str, r: Edit | None, ind: Edit | None) -> None:
    """R and L of ``joint``'s dcmotor, L kept when only R changes (``dynprm[0]`` = L/R)."""
    a = spec.actuator(joint)
    gain = np.array(a.gainprm, dtype=float)
    dyn = np.array(a.dynprm, dtype=float)
    inductance = dyn[0] * gain[0]
    if ind is not None:
        inductance = ind(inductance)
    if r is not None:
        gain[0] = r(gain[0])
    dyn[0] = inductance / gain[0]
    a.gainprm, a.dynprm = gain, dyn


def apply(spec: mujoco.MjSpec, edits: Iterable[Edit]) -> mujoco.MjSpec:
    """Apply ``edits`` to ``spec`` in place (each joint's R and L first, together; then the
    rest in order, friction removals last); returns ``spec``.

    Parameters
    ----------
    spec : mujoco.MjSpec
        An MjSpec of the arm (or of the scene holding it).
    edits : iterable of Edit
        The changes.

    Returns
    -------
    mujoco.MjSpec
        ``spec``, edited.
    """
    edits = list(edits)
    for joint in DC_JOINTS:
        electric = {e.quantity: e for e in edits if e.joint == joint}
        r, ind = electric.get("resistance"), electric.get("inductance")
        if r is not None or ind is not None:
            _electrics(spec, joint, r, ind)
    rest = [e for e in edits if e.quantity in _EDITORS]
    for e in sorted(rest, key=lambda e: e.quantity == "friction"):
        _EDITORS[e.quantity](spec, e)
    return spec


def edited_spec(edits: Iterable[Edit], base: str | Path | None = None) -> mujoco.MjSpec:
    """The MjSpec of ``base`` (default ``models/scene.xml``) with ``edits`` applied.

    Parameters
    ----------
    edits : iterable of Edit
        The changes.
    base : path, optional
        The MJCF to start from.

    Returns
    -------
    mujoco.MjSpec
        A fresh, edited spec (not compiled).
    """
    spec = mujoco.MjSpec.from_file(str(base if base is not None else scene_path()))
    return apply(spec, edits)


def write_edited(spec: mujoco.MjSpec, out_path: str | Path) -> Path:
    """Compile ``spec`` and write it as one self-contained MJCF file at ``out_path``.

    Parameters
    ----------
    spec : mujoco.MjSpec
        The (edited) spec.
    out_path : path
        Where to write.

    Returns
    -------
    Path
        ``out_path``.
    """
    spec.compile()  # to_xml writes the compiled spec
    out = Path(out_path)
    out.write_text(spec.to_xml())
    return out
