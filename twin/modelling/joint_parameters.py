"""A DC joint's physical parameters, read from the compiled MJCF (thesis §4.2, §4.5, §4.7).

:class:`JointParameters` and :func:`joint_parameters`: the joint's parameters at the
experiment's pose (motor electrics, gear, inertia, damping, dry friction, pot gain) plus the
analog board's identification path (gain and saturation), read from a compiled MJCF; saved
in every experiment record as a JSON dict (``to_dict``). :func:`model_joint_parameters`
reads them from an MJCF file on a fresh twin; :func:`static_level_v` is the joint's static
friction level along a path, as ``twin/arm.py`` sets it (addition 3).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import numpy as np

import thesis
from files import read_text
from records import Record
from twin.mjcf.numerics import numeric_values
from twin.mjcf.paths import model_files

__all__ = [
    "DC_JOINTS",
    "DCMotor",
    "JointParameters",
    "joint_parameters",
    "model_joint_parameters",
    "check_model_file",
    "place_joints",
    "static_level_v",
]

DC_JOINTS = thesis.DC_JOINTS


@dataclass(frozen=True)
class DCMotor:
    """A DC joint's physical parameters in eq. 4.2-1 (SI; inertia and damping about the joint)."""

    resistance_ohm: float
    inductance_h: float
    motor_constant_nm_per_a: float
    gear: float
    inertia_kg_m2: float
    damping_nms_per_rad: float


@dataclass(frozen=True)
class JointParameters(DCMotor, Record):
    """The joint's physical parameters at the experiment's pose (SI, joint side).

    The motor's (:class:`DCMotor`, eq. 4.2-1) and the rest of the joint's.
    ``inertia_kg_m2`` is the total inertia about the joint (link at the pose plus the rotor
    armature × gear²); ``damping_nms_per_rad`` the total viscous damping (joint plus motor
    × gear²). ``coulomb_v`` and ``static_v`` are the LuGre Coulomb and static levels as
    armature volts at stall (torque × R / (N K)); ``lugre_stiffness`` and
    ``lugre_damping`` the bristle constants as the MJCF holds them (motor side).
    """

    joint: str
    pot_v_per_rad: float
    identification_gain: float
    saturation_v: tuple[float, float]
    physics_dt_s: float
    analog_rate_hz: float
    fixture: str | None
    joint_angles_rad: tuple[float, ...]
    coulomb_v: float = 0.0
    static_v: float = 0.0
    lugre_stiffness: float = 0.0
    lugre_damping: float = 0.0
    stribeck: float = 0.0
    model_path: str | None = None
    #: Twin-side addition 3 (``twin/arm.py``): the position-dependent static level as the
    #: MJCF's ``static_profile_<joint>`` holds it — centre, half-width and flank (rad),
    #: peak (armature volts at stall); empty when the model has none.
    static_profile: tuple[float, ...] = ()
    #: Twin-side addition 5 (``twin.drive_offset``): the constant drive-side torque as the
    #: armature voltage whose stall torque equals it (V; 0 when the MJCF has none).
    drive_offset_v: float = 0.0

    json_lists = ("saturation_v", "joint_angles_rad", "static_profile")
    json_order = ("joint",)  # then the motor's fields (the base class's, first)

    @classmethod
    def from_dict(cls, d: dict) -> JointParameters:
        """From :meth:`to_dict`'s dict (a record's ``twin_parameters``)."""
        names = {f for f in cls.__dataclass_fields__}
        missing = [n for n in ("joint", "resistance_ohm", "gear", "inertia_kg_m2") if n not in d]
        if missing:
            raise ValueError(f"twin parameters lack {', '.join(missing)}")
        kw = {k: v for k, v in d.items() if k in names}
        board = thesis.SATURATION_V.get(d["joint"])  # the analog board's, Table 5.2-2
        default = (board.pos, board.neg) if board is not None else ()
        kw["saturation_v"] = tuple(float(v) for v in kw.get("saturation_v", default))
        kw["joint_angles_rad"] = tuple(float(v) for v in kw.get("joint_angles_rad", ()))
        kw["static_profile"] = tuple(float(v) for v in kw.get("static_profile", ()))
        kw.setdefault("physics_dt_s", 0.001)
        kw.setdefault("analog_rate_hz", 1000.0)
        kw.setdefault("fixture", d.get("joint"))
        return cls(**kw)

    @property
    def torque_per_volt(self) -> float:
        """Stall torque per armature volt at the joint, N K / R (N·m/V)."""
        return self.gear * self.motor_constant_nm_per_a / self.resistance_ohm


def _id(m: mujoco.MjModel, obj: mujoco.mjtObj, name: str, what: str) -> int:
    i = mujoco.mj_name2id(m, obj, name)
    if i < 0:
        raise ValueError(f"the model has no {what} named {name!r}")
    return i


def _read_parameters(
    m: mujoco.MjModel, d: mujoco.MjData, joint: str, *, pot_v_per_rad: float, board: dict
) -> JointParameters:
    """The joint's parameters from the compiled model at ``d``'s pose."""
    aid = _id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, joint, "actuator")
    jid = int(m.actuator_trnid[aid, 0])
    dof = int(m.jnt_dofadr[jid])
    gear = float(m.actuator_gear[aid, 0])
    resistance, motor_k = (float(v) for v in m.actuator_gainprm[aid, :2])
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    to_volts = resistance / motor_k  # motor-side torque -> armature volts at stall
    return JointParameters(
        joint=joint,
        resistance_ohm=resistance,
        inductance_h=float(m.actuator_dynprm[aid, 0]) * resistance,
        motor_constant_nm_per_a=motor_k,
        gear=gear,
        inertia_kg_m2=float(full[dof, dof]),
        damping_nms_per_rad=float(m.dof_damping[dof] + m.actuator_damping[aid] * gear**2),
        pot_v_per_rad=float(pot_v_per_rad),
        coulomb_v=float(m.actuator_biasprm[aid, 3]) * to_volts,
        static_v=float(m.actuator_biasprm[aid, 4]) * to_volts,
        lugre_stiffness=float(m.actuator_dynprm[aid, 5]),
        lugre_damping=float(m.actuator_dynprm[aid, 6]),
        stribeck=float(m.actuator_biasprm[aid, 5]),
        physics_dt_s=float(m.opt.timestep),
        static_profile=_static_profile(m, joint, to_volts),
        drive_offset_v=_drive_offset(m, joint),
        **board,
    )


def _static_profile(m: mujoco.MjModel, joint: str, to_volts: float) -> tuple[float, ...]:
    """``(centre, half-width, flank, peak V)`` of ``static_profile_<joint>``, or ()."""
    values = numeric_values(m, f"static_profile_{joint}")
    if values is None or len(values) < 4:
        return ()
    c, half, flank, peak = values[:4]
    return (c, half, flank, peak * to_volts)


def _drive_offset(m: mujoco.MjModel, joint: str) -> float:
    """The joint's ``drive_offset_v`` (V at the armature; 0 when the MJCF has none; the
    arm checked the values when it compiled the model)."""
    from twin.drive_offset import NUMERIC

    values = numeric_values(m, NUMERIC)
    i = DC_JOINTS.index(joint)
    return float(values[i]) if values is not None and len(values) > i else 0.0


def static_level_v(params: JointParameters, angles_rad: np.ndarray) -> np.ndarray:
    """The joint's LuGre static level (armature volts) at ``angles_rad``, as ``twin/arm.py``
    sets it (addition 3: the base level, rising smoothly to the peak over the flank).

    Parameters
    ----------
    params : JointParameters
        The joint's parameters (base static level and profile).
    angles_rad : array
        Joint angles, rad.

    Returns
    -------
    array
        The static level at each angle, armature V at stall.
    """
    from twin.arm import tight_spot_level

    q = np.asarray(angles_rad, dtype=float)
    if not params.static_profile:
        return np.full(q.shape, params.static_v)
    return tight_spot_level(q, params.static_v, *params.static_profile)


def joint_parameters(twin, joint: str) -> JointParameters:
    """The parameters of ``joint`` on a :class:`twin.Twin` as it stands (pose, board).

    Parameters
    ----------
    twin : twin.system.Twin
        The twin, at the experiment's pose and fixture.
    joint : str
        ``body``, ``shoulder`` or ``elbow``.

    Returns
    -------
    JointParameters
        The parameters (SI, joint side; friction levels at their base, armature V).
    """
    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    arm = twin.arm
    ch = twin.analog.channel(joint)
    board = {
        "identification_gain": float(ch.identification_gain),
        "saturation_v": (float(ch.sat_pos_v), float(ch.sat_neg_v)),
        "analog_rate_hz": float(twin.analog.rate_hz),
        "fixture": arm.fixture,
        "joint_angles_rad": tuple(float(v) for v in arm.joint_angles()),
        "model_path": getattr(arm, "model_path", None),
    }
    i = DC_JOINTS.index(joint)
    params = _read_parameters(
        arm.model, arm.data, joint, pot_v_per_rad=arm.pot_v_per_rad(i), board=board
    )
    return _base_friction(params, arm, i)


def _base_friction(params: JointParameters, arm, i: int) -> JointParameters:
    """``params`` with the static and Coulomb levels at their base, not at the present
    angle: a joint resting in its tight spot has the raised levels in ``biasprm``, and the
    profile is applied on top of the base (``JointPlant``, ``static_level_v``)."""
    if len(params.static_profile) < 4 or params.static_v <= 0:
        return params
    centre, half, flank, _ = params.static_profile
    base_v = arm.static_friction_v(i, centre + half + flank + 1.0)  # outside the spot
    factor = base_v / params.static_v
    if abs(factor - 1.0) <= 1e-12:
        return params
    return replace(params, static_v=base_v, coulomb_v=params.coulomb_v * factor)


#: The largest MJCF file read (bytes); the project's own are far smaller.
MAX_MJCF_BYTES = 16 * 1024 * 1024


def check_model_file(path: str | Path) -> Path:
    """``path`` if it and every file it includes are regular UTF-8 text files with finite
    numbers, MuJoCo compiles it and it is a Tasrobot0 model (the twin's arm is built on
    it); ValueError (one line naming the file, and the line where MuJoCo gives one).

    Parameters
    ----------
    path : path
        The MJCF file.

    Returns
    -------
    Path
        ``path``.
    """
    from twin.arm import Arm, add_drive_delay

    path = Path(path)
    try:
        for part in model_files(path):  # the scene and its includes: regular files only
            _check_finite_numbers(part, read_text(part, "model file", max_bytes=MAX_MJCF_BYTES))
    except FileNotFoundError as exc:
        raise ValueError(str(exc)) from None
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # MuJoCo raises ValueError with the parser's message
        raise ValueError(_mujoco_words(path, str(exc) or type(exc).__name__)) from None
    try:
        add_drive_delay(spec)
    except ValueError as exc:
        raise ValueError(f"{path}: not a Tasrobot0 model: {exc}") from None
    try:
        model = spec.compile()
    except Exception as exc:
        raise ValueError(_mujoco_words(path, str(exc) or type(exc).__name__)) from None
    try:
        Arm(path, model=model)
    except ValueError as exc:
        raise ValueError(f"{path}: not a Tasrobot0 model: {exc}") from None
    return path


#: An attribute's value in an MJCF file (its name, its text).
_ATTRIBUTE = re.compile(r"([\w:-]+)\s*=\s*(\"[^\"]*\"|'[^']*')")
#: A number's text that ``float`` reads as NaN or infinity.
_NOT_FINITE = re.compile(r"[+-]?(nan|inf|infinity)", re.IGNORECASE)
#: Attributes whose value is a name, not a number.
_NAME_ATTRIBUTES = {"name", "class", "childclass", "prefix", "file", "content_type", "model"}


def _check_finite_numbers(path: Path, text: str) -> None:
    """ValueError naming the line and attribute of an MJCF number that is NaN or infinite
    (MuJoCo would only warn and simulate NaN)."""
    for m in _ATTRIBUTE.finditer(text):
        if m.group(1) in _NAME_ATTRIBUTES:
            continue
        value = m.group(2)[1:-1]
        if any(_NOT_FINITE.fullmatch(token) for token in value.split()):
            line = text.count("\n", 0, m.start()) + 1
            raise ValueError(
                f"{path}, line {line}: attribute {m.group(1)!r} is not finite: {value!r}"
            )


def _mujoco_words(path: Path, text: str) -> str:
    """MuJoCo's compile error as one line naming the file and, where it gives one, the line."""
    lines = [ln.strip() for ln in text.strip().splitlines() if ln.strip()]
    where = re.search(r"(?:Line number=|line )(\d+)", text)
    element = re.search(r"(?:Element '|XMLElement name=)(\w+)", text)
    head = f"{path}, line {where.group(1)}" if where else str(path)
    first = lines[0] if lines else text
    parse = re.search(r"Error=XML_ERROR_(\w+)", text)
    if parse:
        problem = f"not well-formed XML ({parse.group(1).lower().replace('_', ' ')})"
    else:
        problem = re.sub(r"^(XML Error|ParseXML|Error): ", "", first)
    if element:
        problem = f"element <{element.group(1)}>: {problem}"
    return f"{head}: not an MJCF model MuJoCo can compile: {problem}"


def model_joint_parameters(
    model_path: str | Path, joint: str, *, joint_angles_rad: Sequence[float] | None = None
) -> JointParameters:
    """The parameters of ``joint`` in the MJCF at ``model_path``, on a fresh twin with the
    fixture on, at the pose ``joint_angles_rad`` (body..roll, rad; default the MJCF's
    ``home`` keyframe).

    The pose matters: the joint's inertia is the diagonal of the mass matrix there, and
    the experiment's pose is where the servos left the other joints (a heavy arm sags;
    the record's ``twin_parameters`` hold it). docs/decisions.md#identification-pose.

    Parameters
    ----------
    model_path : path
        The MJCF file.
    joint : str
        ``body``, ``shoulder`` or ``elbow``.
    joint_angles_rad : sequence of float, optional
        The pose, rad (body..roll).

    Returns
    -------
    JointParameters
        The parameters (SI, joint side).
    """
    from twin.system import Twin

    path = check_model_file(model_path)
    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    twin = Twin(model_path=path)
    twin.set_fixture(joint)
    if joint_angles_rad is not None:
        place_joints(twin.arm, joint_angles_rad)
    return joint_parameters(twin, joint)


def place_joints(arm, joint_angles_rad: Sequence[float]) -> None:
    """Put ``arm``'s joints (body..roll) at ``joint_angles_rad`` at rest, as they are.

    Unlike ``Arm.set_joint_angles`` no range check: a joint the servos left pressed on its
    end stop sits a few µrad past the range in the record.

    Parameters
    ----------
    arm : twin.arm.Arm
        The arm.
    joint_angles_rad : sequence of float
        Body..roll angles, rad.
    """
    from twin.arm import JOINTS

    angles = [float(q) for q in joint_angles_rad]
    if len(angles) != len(JOINTS) or not all(math.isfinite(q) for q in angles):
        raise ValueError(f"joint_angles_rad must be {len(JOINTS)} finite angles, got {angles}")
    m, d = arm.model, arm.data
    for name, q in zip(JOINTS, angles, strict=True):
        d.qpos[arm.qpos_index(name)] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
