"""One DC joint as a physical plant, for identification (thesis §4.2, §4.5, §4.7, §5.2).

Everything the identification layer needs from MuJoCo, behind typed records, so that
``identification/`` and ``tasrobot/`` never import ``mujoco``:

* :class:`JointParameters` and :func:`joint_parameters` — the joint's physical parameters
  read from a compiled MJCF at the experiment's pose (motor electrics, gear, inertia,
  damping, dry friction, pot gain) plus the analog board's identification path (gain and
  saturation). Saved in every experiment record as a JSON dict (``to_dict``).
* :class:`PlantChanges` and :func:`write_altered_model` — an MjSpec-edited copy of the
  MJCF with changed motor and link parameters (resistance, inductance, rotor armature,
  damping, gear, link mass) and, optionally, no friction: how a user or a test makes a
  different plant to identify.
* :func:`linear_model_fd` — the joint's true linear model ``k/(s(T3 s+1)(T4 s+1))``
  computed independently of any estimator: ``mujoco.mjd_transitionFD`` on the
  frictionless copy at a given pose (the experiment's is in its record: a heavy arm sags
  on its servos), the other joints held (their inertia made huge, as their servos hold
  them during §4.5's experiment), with a 10 µs timestep so the finite-difference
  transition is the continuous model to O(dt).
* :class:`JointPlant` — a single-joint MJCF built with MjSpec from the same parameters
  (a hinge with the joint's total inertia and damping, driven by a copy of its native
  ``dcmotor`` with the LuGre dry friction), rolled out natively with ``mujoco.rollout``
  for several parameter sets at once: the grey-box model of
  :mod:`identification.greybox`. The analog board's identification path is applied to
  the DAC codes here (gain, clip at the saturations, hold over the sample interval, the
  twin's one-timestep drive hold and board sampling as a delay of whole physics steps).

What the single-joint plant leaves out (stated, and measured in ``tests/test_joint.py``):
the held joints' residual motion and the ADC's quantisation (the simulated pot voltage is
compared with the codes directly). The position-dependent static friction of
``twin/arm.py`` (addition 3) is followed when the plant is given the record's start angle
(``JointPlant(start_angle_rad=...)``; Python-stepped, as ``mujoco.rollout`` cannot
change ``biasprm`` during a rollout); without it the joint has the MJCF's base level.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import mujoco
import numpy as np
import scipy.linalg

from records import Record
from twin.mjcf.numerics import numeric_values
from twin.mjcf.paths import scene_path

__all__ = [
    "DC_JOINTS",
    "JointParameters",
    "PlantChanges",
    "LinearPlant",
    "GreyboxValues",
    "JointPlant",
    "joint_parameters",
    "model_joint_parameters",
    "write_altered_model",
    "linear_model_fd",
    "check_model_file",
    "static_level_v",
]

DC_JOINTS = ("body", "shoulder", "elbow")
#: Physics steps between a DAC update and the armature voltage it sets acting on the motor:
#: the arm holds a new voltage one timestep (twin/arm.py, addition 4); the board runs at
#: 1 kHz during identification. Measured on the twin's body record with the true
#: parameters: 0.290 codes RMS at a delay of 1 step, 0.338 at 0 and 2 (0.289 is the ADC's
#: own ±½-code quantisation); tests/test_joint.py.
DRIVE_DELAY_STEPS = 1


@dataclass(frozen=True)
class JointParameters(Record):
    """The joint's physical parameters at the experiment's pose (SI, joint side).

    ``inertia_kg_m2`` is the total inertia about the joint (link at the pose plus the rotor
    armature × gear²); ``damping_nms_per_rad`` the total viscous damping (joint plus motor
    × gear²). ``coulomb_v`` and ``static_v`` are the LuGre Coulomb and static levels as
    armature volts at stall (torque × R / (N K)); ``lugre_stiffness`` and
    ``lugre_damping`` the bristle constants as the MJCF holds them (motor side).
    """

    joint: str
    resistance_ohm: float
    inductance_h: float
    motor_constant_nm_per_a: float
    gear: float
    inertia_kg_m2: float
    damping_nms_per_rad: float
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

    json_lists = ("saturation_v", "joint_angles_rad", "static_profile")

    @classmethod
    def from_dict(cls, d: dict) -> JointParameters:
        """From :meth:`to_dict`'s dict (a record's ``twin_parameters``)."""
        names = {f for f in cls.__dataclass_fields__}
        missing = [n for n in ("joint", "resistance_ohm", "gear", "inertia_kg_m2") if n not in d]
        if missing:
            raise ValueError(f"twin parameters lack {', '.join(missing)}")
        kw = {k: v for k, v in d.items() if k in names}
        kw["saturation_v"] = tuple(float(v) for v in kw.get("saturation_v", (12.8, 12.8)))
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
        **board,
    )


def _static_profile(m: mujoco.MjModel, joint: str, to_volts: float) -> tuple[float, ...]:
    """``(centre, half-width, flank, peak V)`` of ``static_profile_<joint>``, or ()."""
    values = numeric_values(m, f"static_profile_{joint}")
    if values is None or len(values) < 4:
        return ()
    c, half, flank, peak = values[:4]
    return (c, half, flank, peak * to_volts)


def static_level_v(params: JointParameters, angles_rad: np.ndarray) -> np.ndarray:
    """The joint's LuGre static level (armature volts) at ``angles_rad``, as ``twin/arm.py``
    sets it (addition 3: the base level, rising smoothly to the peak over the flank)."""
    from twin.arm import tight_spot_level

    q = np.asarray(angles_rad, dtype=float)
    if not params.static_profile:
        return np.full(q.shape, params.static_v)
    return tight_spot_level(q, params.static_v, *params.static_profile)


def joint_parameters(twin, joint: str) -> JointParameters:
    """The parameters of ``joint`` on a :class:`twin.Twin` as it stands (pose, board)."""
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


def check_model_file(path: str | Path) -> Path:
    """``path`` if it is an MJCF file MuJoCo compiles; ValueError (one line) otherwise."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"model {path} does not exist")
    try:
        mujoco.MjModel.from_xml_path(str(path))
    except Exception as exc:  # MuJoCo raises ValueError with the parser's message
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(f"{path} is not an MJCF model MuJoCo can compile: {first}") from None
    return path


def model_joint_parameters(
    model_path: str | Path, joint: str, *, joint_angles_rad: Sequence[float] | None = None
) -> JointParameters:
    """The parameters of ``joint`` in the MJCF at ``model_path``, on a fresh twin with the
    fixture on, at the pose ``joint_angles_rad`` (body..roll, rad; default the MJCF's
    ``home`` keyframe).

    The pose matters: the joint's inertia is the diagonal of the mass matrix there, and
    the experiment's pose is where the servos left the other joints (a heavy arm sags;
    the record's ``twin_parameters`` hold it). docs/thesis-notes.md#identification-pose.
    """
    from twin.system import Twin

    path = check_model_file(model_path)
    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    twin = Twin(model_path=path)
    twin.set_fixture(joint)
    if joint_angles_rad is not None:
        _place(twin.arm, joint_angles_rad)
    return joint_parameters(twin, joint)


def _place(arm, joint_angles_rad: Sequence[float]) -> None:
    """Put ``arm``'s joints (body..roll) at ``joint_angles_rad`` at rest, as they are.

    Unlike ``Arm.set_joint_angles`` no range check: a joint the servos left pressed on its
    end stop sits a few µrad past the range in the record.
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


# -- altered copies of the MJCF -------------------------------------------------------------
@dataclass(frozen=True)
class PlantChanges:
    """Factors applied to one joint's parameters in an MjSpec copy (1 = unchanged).

    ``link_mass`` scales the mass and inertia of every body the joint moves;
    ``coulomb`` and ``static`` scale the joint's LuGre Coulomb and static levels (the
    static one with the peak of its position-dependent profile), another friction to
    test a method on; ``friction=False`` removes the LuGre friction of all DC motors (and
    the position-dependent static levels).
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

    FACTORS = (
        "resistance", "inductance", "armature", "damping", "gear", "link_mass", "coulomb",
        "static",
    )  # fmt: skip

    def __post_init__(self) -> None:
        if self.joint not in DC_JOINTS:
            raise ValueError(f"joint must be one of {DC_JOINTS}, got {self.joint!r}")
        for name in self.FACTORS:
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} factor must be > 0, got {v!r}")


def _subtree(spec: mujoco.MjSpec, joint: str) -> list:
    """Bodies moved by ``joint`` (its body and every descendant)."""
    top = spec.joint(joint).parent
    out, todo = [], [top]
    while todo:
        b = todo.pop()
        out.append(b)
        todo.extend(b.bodies)
    return out


def _scale_links(spec: mujoco.MjSpec, joint: str, factor: float) -> None:
    for body in _subtree(spec, joint):
        for g in body.geoms:
            if g.mass is not None and g.mass > 0:
                g.mass = g.mass * factor
            else:
                g.density = g.density * factor


def _remove_friction(spec: mujoco.MjSpec) -> None:
    for name in DC_JOINTS:
        a = spec.actuator(name)
        bias = np.array(a.biasprm, dtype=float)
        bias[3] = bias[4] = 0.0
        a.biasprm = bias
        dyn = np.array(a.dynprm, dtype=float)
        dyn[5] = dyn[6] = 0.0
        a.dynprm = dyn
        a.actdim = 1  # no bristle state without LuGre
        num = spec.numeric(f"static_profile_{name}")
        if num is not None:
            data = np.array(num.data, dtype=float)
            data[3] = 0.0
            num.data = data


def _scale_friction(spec: mujoco.MjSpec, joint: str, coulomb: float, static: float) -> None:
    """The joint's LuGre Coulomb level × ``coulomb``, static level and profile peak ×
    ``static`` (the peak never below the new static level)."""
    a = spec.actuator(joint)
    bias = np.array(a.biasprm, dtype=float)
    bias[3] *= coulomb
    bias[4] *= static
    a.biasprm = bias
    num = spec.numeric(f"static_profile_{joint}")
    if num is not None:
        data = np.array(num.data, dtype=float)
        data[3] = max(data[3] * static, bias[4])
        num.data = data


def altered_spec(changes: PlantChanges, base: str | Path | None = None) -> mujoco.MjSpec:
    """The MjSpec of ``base`` (default ``models/scene.xml``) with ``changes`` applied."""
    spec = mujoco.MjSpec.from_file(str(base if base is not None else scene_path()))
    a = spec.actuator(changes.joint)
    gain = np.array(a.gainprm, dtype=float)
    dyn = np.array(a.dynprm, dtype=float)
    inductance = dyn[0] * gain[0] * changes.inductance
    gain[0] *= changes.resistance
    dyn[0] = inductance / gain[0]
    a.gainprm, a.dynprm = gain, dyn
    a.armature = a.armature * changes.armature
    a.damping = a.damping * changes.damping
    g = np.array(a.gear, dtype=float)
    g[0] *= changes.gear
    a.gear = g
    j = spec.joint(changes.joint)
    j.damping = np.asarray(j.damping, dtype=float) * changes.damping
    if changes.link_mass != 1.0:
        _scale_links(spec, changes.joint, changes.link_mass)
    if changes.coulomb != 1.0 or changes.static != 1.0:
        _scale_friction(spec, changes.joint, changes.coulomb, changes.static)
    if not changes.friction:
        _remove_friction(spec)
    return spec


def write_altered_model(
    changes: PlantChanges, out_path: str | Path, base: str | Path | None = None
) -> Path:
    """Write the altered MJCF (one self-contained file) to ``out_path``; returns it."""
    spec = altered_spec(changes, base)
    spec.compile()
    out = Path(out_path)
    out.write_text(spec.to_xml())
    return out


# -- the true linear model ------------------------------------------------------------------
@dataclass(frozen=True)
class LinearPlant:
    """``k/(s(T3 s+1)(T4 s+1))`` pot V per DAC V, from finite differences of the MJCF.

    ``poles`` are the continuous non-zero poles (1/s); T3/T4 are None when they are complex.
    """

    k: float
    T3: float | None
    T4: float | None
    poles: tuple[complex, ...] = field(repr=False)
    identification_gain: float = 16.0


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
    moves with the reach (link mass × 20: −0.3 % between home and the record's pose,
    docs/thesis-notes.md#identification-pose). The other joints are held by giving them
    a huge armature; timestep 10 µs, so ``A_d = exp(A_c·dt)`` and ``A_c = logm(A_d)/dt``;
    the velocity constant from the steady state of the (velocity, current) subsystem.
    """
    from twin.analog_board import DEFAULT_IDENTIFICATION_GAIN
    from twin.arm import Arm

    g_id = DEFAULT_IDENTIFICATION_GAIN if identification_gain is None else identification_gain
    spec = mujoco.MjSpec.from_file(str(model_path if model_path is not None else scene_path()))
    _remove_friction(spec)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "frictionless.xml"
        spec.compile()
        path.write_text(spec.to_xml())
        arm = Arm(path, fixture=joint)
        if joint_angles_rad is not None:
            _place(arm, joint_angles_rad)
        # the MJCF's physics at the arm's pose and fixture, without the twin's drive-delay
        # buffer (mjd_transitionFD does not take delays)
        m, d = arm.bare_copy()
    aid = _id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, joint, "actuator")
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


# -- the grey-box plant -------------------------------------------------------------------
@dataclass(frozen=True)
class GreyboxValues:
    """The fitted physical parameters of one grey-box evaluation (SI, joint side)."""

    inertia_kg_m2: float
    damping_nms_per_rad: float
    inductance_h: float
    coulomb_v: float


class JointPlant:
    """The joint as a single-hinge MJCF (MjSpec) driven through the identification path.

    Fixed from ``params``: resistance, motor constant, gear, pot gain, identification gain
    and saturation, the static-to-Coulomb ratio and bristle constants of the LuGre
    friction. Free (:class:`GreyboxValues`): total inertia, viscous damping, inductance,
    Coulomb level (the static level and bristle stiffness scale with it, the bristle
    damping with its square root, as ``models/README.md`` derives them).
    """

    def __init__(
        self,
        params: JointParameters,
        *,
        delay_steps: int = DRIVE_DELAY_STEPS,
        start_angle_rad: float | None = None,
    ):
        """``start_angle_rad``: the joint's angle at the record's start; given, and with a
        static profile that rises, the static and Coulomb levels follow the angle as
        ``twin/arm.py`` sets them (every ``STATIC_UPDATE_S``), stepped in Python instead
        of ``mujoco.rollout`` (about 3 times slower)."""
        self.params = params
        self.delay_steps = int(delay_steps)
        self._data: list[mujoco.MjData] | None = None
        profile = params.static_profile
        rises = len(profile) >= 4 and params.static_v > 0 and profile[3] > params.static_v
        self.start_angle_rad = start_angle_rad if rises else None

    @property
    def position_dependent(self) -> bool:
        """Does the plant follow the MJCF's position-dependent static friction?"""
        return self.start_angle_rad is not None

    def start_values(self) -> GreyboxValues:
        p = self.params
        return GreyboxValues(
            p.inertia_kg_m2, p.damping_nms_per_rad, p.inductance_h, max(p.coulomb_v, 1e-3)
        )

    def build(self, v: GreyboxValues) -> mujoco.MjModel:
        """The compiled single-joint model for values ``v``."""
        p = self.params
        spec = mujoco.MjSpec()
        spec.option.timestep = p.physics_dt_s
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.option.gravity = [0.0, 0.0, 0.0]
        body = spec.worldbody.add_body(name="link")
        body.mass = 1e-6
        body.inertia = [1e-12, 1e-12, 1e-12]
        body.explicitinertial = True
        body.add_joint(
            name="joint",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0, 0, 1],
            armature=v.inertia_kg_m2,
            damping=v.damping_nms_per_rad,
        )
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], mass=0, density=0)
        act = spec.add_actuator(name="motor", target="joint")
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.dyntype = mujoco.mjtDyn.mjDYN_DCMOTOR
        act.gaintype = mujoco.mjtGain.mjGAIN_DCMOTOR
        act.biastype = mujoco.mjtBias.mjBIAS_DCMOTOR
        r, kt = p.resistance_ohm, p.motor_constant_nm_per_a
        scale = v.coulomb_v / p.coulomb_v if p.coulomb_v > 0 else 0.0
        act.actdim = 2 if p.lugre_stiffness * scale > 0 else 1
        act.actearly = True
        act.gear = [p.gear, 0, 0, 0, 0, 0]
        dyn = np.zeros(10)
        dyn[0] = v.inductance_h / r
        dyn[5] = p.lugre_stiffness * scale
        dyn[6] = p.lugre_damping * math.sqrt(scale)
        act.dynprm = dyn
        gain = np.zeros(10)
        gain[:2] = (r, kt)
        act.gainprm = gain
        bias = np.zeros(10)
        bias[3] = v.coulomb_v * kt / r
        bias[4] = p.static_v * scale * kt / r
        bias[5] = p.stribeck
        act.biasprm = bias
        return spec.compile()

    def armature_voltages(self, input_codes: np.ndarray, codes_per_volt: float) -> np.ndarray:
        """The armature voltage per sample: G_id × DAC V, clipped at the saturations."""
        p = self.params
        u = p.identification_gain * np.asarray(input_codes, dtype=float) / codes_per_volt
        return np.clip(u, -p.saturation_v[1], p.saturation_v[0])

    def simulate(
        self,
        values: list[GreyboxValues],
        input_codes: np.ndarray,
        *,
        sample_interval_s: float,
        codes_per_volt: float,
    ) -> np.ndarray:
        """Pot codes (unquantised, from 0 at rest) at every sample, one row per value set.

        Sample ``k`` is taken at the clock instant before input ``k`` is applied (SYSID2
        converts ``y_k`` before it outputs ``x_k``), so the first sample is 0.
        """
        p = self.params
        per = int(round(sample_interval_s / p.physics_dt_s))
        if per < 1 or abs(per * p.physics_dt_s - sample_interval_s) > 1e-9:
            raise ValueError("the sample interval must be a whole number of physics steps")
        n = len(input_codes)
        v_arm = np.repeat(self.armature_voltages(input_codes, codes_per_volt), per)
        ctrl = np.r_[np.zeros(self.delay_steps), v_arm][: n * per]
        models = [self.build(v) for v in values]
        if self.position_dependent:
            return self._step_with_profile(models, ctrl, n, per) * p.pot_v_per_rad * codes_per_volt
        if self._data is None:
            self._data = [mujoco.MjData(models[0]) for _ in range(2)]
        m0 = models[0]
        state0 = np.zeros(mujoco.mj_stateSize(m0, mujoco.mjtState.mjSTATE_FULLPHYSICS))
        from mujoco import rollout

        state, _ = rollout.rollout(
            models, self._data, state0, ctrl.reshape(1, -1, 1), persistent_pool=False
        )
        # Full-physics state: time, qpos, qvel, act...; qpos is column 1. state[:, i] is after
        # step i + 1, so the sample at the start of interval k is state[:, k·per − 1].
        q = np.zeros((len(values), n))
        q[:, 1:] = state[:, per - 1 : (n - 1) * per : per, 1]
        return q * p.pot_v_per_rad * codes_per_volt

    def _step_with_profile(
        self, models: list[mujoco.MjModel], ctrl: np.ndarray, n: int, per: int
    ) -> np.ndarray:
        """Angles (rad, from 0) at every sample with the static and Coulomb levels scaled
        by the profile's ``level(q) / base`` every ``STATIC_UPDATE_S``, as the twin does
        (``twin.arm.tight_spot_level``, the Coulomb level in proportion)."""
        from twin.arm import STATIC_UPDATE_S, tight_spot_level

        p = self.params
        centre, half, flank, _ = p.static_profile
        reach = half + flank
        every = max(1, int(round(STATIC_UPDATE_S / p.physics_dt_s)))
        steps = n * per
        cuts = sorted(
            set(range(0, steps, every)) | set(range(self.delay_steps, steps, per)) | {steps}
        )
        q = np.zeros((len(models), n))
        for j, m in enumerate(models):
            d = mujoco.MjData(m)
            base = m.actuator_biasprm[0, 3:5].copy()
            for a, b in zip(cuts[:-1], cuts[1:], strict=True):
                if a % every == 0:
                    angle = self.start_angle_rad + float(d.qpos[0])
                    near = abs(angle - centre) < reach
                    level = tight_spot_level(angle, p.static_v, *p.static_profile) if near else None
                    m.actuator_biasprm[0, 3:5] = base * (level / p.static_v if near else 1.0)
                d.ctrl[0] = ctrl[a]
                mujoco.mj_step(m, d, b - a)
                if b % per == 0 and b < steps:
                    q[j, b // per] = d.qpos[0]
        return q


def with_values(params: JointParameters, v: GreyboxValues) -> JointParameters:
    """``params`` with the grey-box values in place (static level scaled with Coulomb)."""
    scale = v.coulomb_v / params.coulomb_v if params.coulomb_v > 0 else 0.0
    return replace(
        params,
        inertia_kg_m2=v.inertia_kg_m2,
        damping_nms_per_rad=v.damping_nms_per_rad,
        inductance_h=v.inductance_h,
        coulomb_v=v.coulomb_v,
        static_v=params.static_v * scale,
        lugre_stiffness=params.lugre_stiffness * scale,
        lugre_damping=params.lugre_damping * math.sqrt(scale),
    )
