"""The physical twin of the Tasrobot0 manipulator (thesis §2.1, §2.3, ch. 4, §4.5).

`Arm` owns the compiled MJCF (``models/scene.xml``: the arm of ``models/tasrobot0.xml`` on
its bench) and shows it as the controller unit sees the machine:

Inputs
    * armature voltages of the body, shoulder and elbow motors (V; native ``dcmotor``
      actuators, clipped to their ``ctrlrange``, i.e. the power op-amp rails),
    * the gripper-motor voltage (V; ``dcmotor`` on the spool),
    * stepper steps of the two wrist shafts A and B (§2.1b, Table 3.2d(iii)-1): one step of
      both shafts in the same direction turns pitch by one step angle (0.6°), opposite
      directions turn roll by one step angle. The shafts are position actuators acting
      directly on the fixed tendons ``shaft_a = pitch + roll`` and
      ``shaft_b = pitch − roll``, so pitch = (a + b)/2 and roll = (a − b)/2 exactly.

Outputs
    * pot voltage of each DC joint: ``pot_span_v`` (20 V) over the compiled joint range,
      ±10 V about mid-range (Table 5.4-1),
    * gripper-motor pot voltage: 0 V with the spool at its closed stop, rising as it winds,
    * the jaw opening (rad) and the string tension (N), from the MJCF sensors
      ``jaw_opening`` and ``string_tension``,
    * a latched damage flag: the gripper or arm is damaged once the string tension has
      exceeded ``string_damage_tension_n`` (§2.1c: moving the arm with the gripper open can
      open it further, and the string force then acts on the joints).

Lab set-up
    * `Arm.set_fixture` — the identification fixture of §4.5 (the joint's axis turned
      vertical): implemented as gravity made parallel to that joint's axis at the current
      pose, which removes every gravity torque about that axis exactly.

All parameters are read from the compiled model: pot scales from ``jnt_range``, the step
angle, pot spans and damage threshold from the MJCF ``<custom>`` numerics. There is no
second copy of any parameter here.

Twin-side additions to the MJCF (the one place; everything else is native MJCF):

1. The damage latch: the ``string_tension`` sensor is compared with the threshold once at
   the end of every `Arm.step` call (one scalar comparison). A tension spike shorter than
   one call is only seen if it lasts to the call's end, so step in chunks no longer than
   the events of interest while the gripper is open.
2. The self-locking gripper gear (§2.1c: with the gripper motor off the spool is held, so
   moving the arm changes the opening and can overload the string). The MJCF holds the
   equality ``spool_lock`` (spool = locked position); `Arm.set_gripper_voltage` engages it
   at the spool's current position when the voltage is 0 and releases it otherwise. MJCF
   has no direction-dependent (non-back-drivable) friction, and a symmetric friction that
   the motor can overcome could not hold a tension above the motor's own pull.
3. Position-dependent static friction of the DC joints (§4.1, §5.4: the dead-space varies
   with joint position). MJCF's ``dcmotor`` LuGre static level is a constant
   (``actuator_biasprm[:, 4]``); the MJCF gives its base value (the ``lugre`` attribute)
   and a ``<numeric name="static_profile_<joint>" data="centre halfwidth flank peak"/>``
   (rad, rad, rad, N·m on the motor side): a tight spot whose static level is ``peak``
   within ``halfwidth`` of ``centre`` and falls smoothly (smoothstep) to the base over
   ``flank`` beyond it. The Coulomb level follows in proportion (a tight spot is a larger
   normal load in the gear mesh, which raises the sliding friction with the sticking one:
   the static-to-Coulomb ratio of the ``lugre`` attribute holds at every position).
   `Arm.step` sets each DC actuator's static and Coulomb levels from its joint
   position before ``mj_step`` every `STATIC_UPDATE_S` (5 ms = 5 timesteps) of simulated
   time, on a fixed grid of timesteps (a step counter; long calls are split at the grid
   points, short calls cost two integer operations), and at once after `reset` and
   `set_joint_angles`; the levels and the counter are part of `ArmSnapshot`, so `restore`
   reproduces a run bit for bit. The interval is short against the profiles' flanks (a
   joint at its top speed crosses a small part of a flank in it). Code that calls ``mj_step`` on
   `Arm.model` directly keeps the levels last set.

4. Drive timing: an armature voltage set by `Arm.set_armature_voltages` reaches the
   ``dcmotor`` one timestep later (the first timestep of the next `Arm.step` still runs
   on the previous voltage). MuJoCo's step updates the motor current first and then uses
   the new current for the joint's velocity, and the new velocity for its position, so a
   voltage set before the step moves the joint as if it had been applied about one
   timestep early. With the one-step hold the sampled response of the arm is the exact
   ZOH response of ``k/(s(T3 s+1)(T4 s+1))`` (the figures both ways:
   docs/decisions.md#drive-timing; ``tests/test_arm.py`` asserts them). The hold is
   MuJoCo's own actuator delay, added when the arm compiles its MJCF
   (:func:`add_drive_delay`: ``nsample = 1``, ``delay = timestep`` on the three DC
   actuators): a one-sample history buffer, read before it is written, so each timestep
   runs on the ``ctrl`` of the timestep before, whatever the call sizes, bit for bit the
   same as stepping once, setting the voltage and stepping on
   (docs/decisions.md#native-drive-delay). The buffer is part of the MuJoCo state, so
   `snapshot` keeps a pending voltage. The gripper and the steppers are not delayed.

5. A constant drive-side torque per DC joint (`twin.drive_offset`: the MJCF numeric
   ``drive_offset_v``, V at the armature; absent = none), written into ``qfrc_applied``
   at every `reset` and carried by snapshots (docs/thesis-errata.md#drive-offset).

`Arm.step` and `Arm.set_armature_voltages` run in C (the arm's own
`twin._servo_loop.Loop`, docs/decisions.md#compiled-arm-step), as do the bench's
timestep-by-timestep drives `Arm.ramp_until_moved` and `Arm.record_pot`
(docs/decisions.md#compiled-bench-drives); their Python reference, the same bits, is
selected by ``TASROBOT_SERVO=python`` when the arm is made.

Decisions (see models/README.md for the evidence):
    * Wrist angles are stepper codes × 0.6° from code 0 at the lower stop; pitch spans codes
      0…242, roll 0…450 (docs/thesis-errata.md#wrist-ranges); the ``wrist_reference`` keyframe is
      codes 100/150.
    * DC joint angles are 0 at mid-range (pot 0 V), positive raising shoulder and elbow.
    * The body's axis is already vertical, so its fixture leaves gravity as it is.
    * The lock engages only for a voltage of exactly 0 (the 2-bit drive's "off").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from thesis import DC_JOINTS, JOINTS, WRIST_JOINTS
from twin import servo_loop
from twin.drive_offset import drive_offsets
from twin.mjcf.numerics import numeric_values
from twin.mjcf.paths import scene_path

__all__ = [
    "Arm",
    "ArmSnapshot",
    "DC_JOINTS",
    "JOINTS",
    "STATIC_UPDATE_S",
    "WRIST_JOINTS",
    "add_drive_delay",
    "compile_arm_model",
    "tight_spot_level",
]

#: Simulated time between updates of the position-dependent static friction, s.
STATIC_UPDATE_S = 0.005

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
_mj_step = mujoco.mj_step  # (model, data, nstep), bound once: Arm.step calls it every step


def tight_spot_level(q, base: float, centre: float, halfwidth: float, flank: float, peak: float):
    """Twin-side addition 3's static level at angle ``q``.

    ``peak`` within ``halfwidth`` of ``centre``, falling smoothly (smoothstep) to ``base``
    over ``flank`` beyond it. `Arm` steps the same formula inline on its hot path.

    Parameters
    ----------
    q
        Joint angle (rad; a float or an array).
    base, peak
        Static levels away from and at the tight spot (N·m, motor side).
    centre, halfwidth, flank
        The tight spot's centre, half-width and flank (rad).

    Returns
    -------
    float or numpy.ndarray
        The static level (N·m), shaped as ``q``.
    """
    x = np.clip((halfwidth + flank - np.abs(q - centre)) / flank, 0.0, 1.0)
    return base + (peak - base) * x * x * (3.0 - 2.0 * x)


@dataclass(frozen=True)
class ArmSnapshot:
    """Complete state of an `Arm`: MuJoCo integration state plus the twin's own state."""

    state: np.ndarray
    lock_position: float
    damaged: bool
    gravity: np.ndarray
    fixture: str | None
    static_levels: tuple[float, float, float]
    static_steps_left: int


def _numeric(model: mujoco.MjModel, name: str) -> float:
    """Value of the MJCF ``<custom><numeric name=...>`` element ``name``."""
    values = numeric_values(model, name)
    if values is None:
        raise ValueError(f"model has no <numeric name='{name}'>; is it models/tasrobot0.xml?")
    return values[0]


def _numerics(model: mujoco.MjModel, name: str, size: int) -> list[float]:
    """The ``size`` values of the MJCF ``<custom><numeric name=...>`` element ``name``."""
    values = numeric_values(model, name)
    if values is None or len(values) != size:
        raise ValueError(f"model needs <numeric name='{name}'> with {size} values")
    return values


def add_drive_delay(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    """Twin-side addition 4 on an MJCF spec: the DC motors' one-timestep drive hold.

    MuJoCo's actuator delay with a one-sample history (``nsample = 1``, ``delay`` one
    timestep): the sample is read before it is written, so a timestep always runs on the
    ``ctrl`` of the timestep before it.

    Parameters
    ----------
    spec
        The arm's MJCF spec (actuators named after the DC joints).

    Returns
    -------
    mujoco.MjSpec
        ``spec``, edited.
    """
    for name in DC_JOINTS:
        act = spec.actuator(name)
        if act is None:
            raise ValueError(f"model has no actuator named '{name}'; is it models/tasrobot0.xml?")
        act.nsample = 1
        act.delay = float(spec.option.timestep)
    return spec


def compile_arm_model(path: str | Path) -> mujoco.MjModel:
    """The MJCF at ``path`` compiled as `Arm` runs it (with :func:`add_drive_delay`).

    Parameters
    ----------
    path
        MJCF file.

    Returns
    -------
    mujoco.MjModel
    """
    return add_drive_delay(mujoco.MjSpec.from_file(str(path))).compile()


def _has_drive_delay(model: mujoco.MjModel) -> bool:
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in DC_JOINTS]
    return all(
        i >= 0 and model.actuator_history[i, 0] == 1 and model.actuator_delay[i] > 0 for i in ids
    )


def _own_model(
    model_path: str | Path | None, model: mujoco.MjModel | None
) -> tuple[mujoco.MjModel, Path | None]:
    """The model an `Arm` owns and the MJCF it came from (see `Arm`'s parameters)."""
    if model is None:
        path = Path(model_path) if model_path is not None else scene_path()
        return compile_arm_model(path), path
    if not _has_drive_delay(model):
        raise ValueError(
            "a compiled model needs the drive hold of twin-side addition 4: compile "
            "it with twin.arm.compile_arm_model or add_drive_delay"
        )
    return model, Path(model_path) if model_path is not None else None


def _check_dc_index(i: int) -> None:
    """Refuse an ``i`` that is not a DC joint's index (0 body, 1 shoulder, 2 elbow)."""
    if i not in (0, 1, 2):
        raise ValueError(f"i must be 0 (body), 1 (shoulder) or 2 (elbow), got {i!r}")


def _id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(model, obj, name)
    if i < 0:
        raise ValueError(f"model has no {obj.name[6:].lower()} named '{name}'")
    return i


class Arm:
    """Tasrobot0 manipulator simulated in MuJoCo, seen through its electrical ports.

    Parameters
    ----------
    model_path
        MJCF file to load; default ``models/scene.xml`` (`twin.mjcf.paths.scene_path`).
    fixture
        Name of a DC joint to mount in the §4.5 identification fixture, or None.
    model
        An already compiled model to own instead of compiling ``model_path``; it must
        carry the drive hold (:func:`compile_arm_model`, :func:`add_drive_delay`). The arm
        edits it, so give each arm its own. With a ``model_path`` too, that is the MJCF it
        was compiled from (what `model_path` reports and `bare_model` compiles).
    """

    def __init__(
        self,
        model_path: str | Path | None = None,
        *,
        fixture: str | None = None,
        model: mujoco.MjModel | None = None,
    ):
        model, path = _own_model(model_path, model)
        #: The MJCF the model came from (``None`` for a compiled ``model`` without one).
        self.model_path = str(path) if path is not None else None
        self.model = model
        self.data = mujoco.MjData(self.model)
        m = self.model
        ctrl = self._init_addresses(m)
        self._init_scales(m)
        # twin-side addition 3: position-dependent static friction (one place). Hot-path
        # state is read and written through memoryviews of MuJoCo's own buffers (Python
        # floats, no numpy scalar boxing): the per-call cost stays a few integer operations.
        self._dc_aid = [int(i) for i in ctrl[:3]]
        self._init_static_friction(m)
        # twin-side addition 5: the constant drive-side torques (zero without the numeric)
        self._offsets = tuple(
            o for o in drive_offsets(m, self._dc_aid, self._vadr[:3]) if o.torque_nm
        )
        self._qpos_mv = memoryview(self.data.qpos)
        self._bias_mv = memoryview(m.actuator_biasprm.reshape(-1))
        self._sensor_mv = memoryview(self.data.sensordata)
        self._ctrl_mv = memoryview(self.data.ctrl)
        self._static_chunk = max(1, int(round(STATIC_UPDATE_S / float(m.opt.timestep))))
        self._static_left = 0
        self._damaged = False
        self._fixture: str | None = None
        self._step, self._set_drives, self._own_loop = self._steppers()
        self.reset("home")
        self.set_fixture(fixture)

    def _init_addresses(self, m: mujoco.MjModel) -> list[int]:
        """The joints', actuators' and sensors' addresses; returns the actuator ids (DC
        joints, gripper, steppers A and B)."""
        j = mujoco.mjtObj.mjOBJ_JOINT
        a = mujoco.mjtObj.mjOBJ_ACTUATOR
        s = mujoco.mjtObj.mjOBJ_SENSOR
        self._jid = [_id(m, j, n) for n in JOINTS]
        self._qadr = [int(m.jnt_qposadr[i]) for i in self._jid]
        self._vadr = [int(m.jnt_dofadr[i]) for i in self._jid]
        ctrl = [_id(m, a, n) for n in (*DC_JOINTS, "gripper", "stepper_a", "stepper_b")]
        self._cadr = [int(m.actuator_ctrladr[i]) for i in ctrl]
        self._clo = [float(m.actuator_ctrlrange[i, 0]) for i in ctrl[:4]]
        self._chi = [float(m.actuator_ctrlrange[i, 1]) for i in ctrl[:4]]
        spool = _id(m, j, "spool")
        self._spool_adr = int(m.jnt_qposadr[spool])
        self._open_adr = int(m.sensor_adr[_id(m, s, "jaw_opening")])
        self._tension_adr = int(m.sensor_adr[_id(m, s, "string_tension")])
        self._lock = _id(m, mujoco.mjtObj.mjOBJ_EQUALITY, "spool_lock")
        return ctrl

    def _init_scales(self, m: mujoco.MjModel) -> None:
        """The pots' scales, the step angle and the damage threshold, from the MJCF."""
        lo = m.jnt_range[self._jid[:3], 0]
        hi = m.jnt_range[self._jid[:3], 1]
        span = self._pot_span_v = _numeric(m, "pot_span_v")
        self._pot_mid = [float(x) for x in (lo + hi) / 2]
        self._pot_gain = [float(x) for x in span / (hi - lo)]
        spool = _id(m, mujoco.mjtObj.mjOBJ_JOINT, "spool")
        self._spool_lo = float(m.jnt_range[spool, 0])
        self._gpot_gain = _numeric(m, "gripper_pot_span_v") / float(
            m.jnt_range[spool, 1] - m.jnt_range[spool, 0]
        )
        self._step_rad = _numeric(m, "wrist_step_rad")
        self.damage_threshold_n = _numeric(m, "string_damage_tension_n")
        self._gravity0 = m.opt.gravity.copy()

    def _init_static_friction(self, m: mujoco.MjModel) -> None:
        """Twin-side addition 3's table: each DC joint's base levels and tight spot."""
        self._static_base = [float(m.actuator_biasprm[i, 4]) for i in self._dc_aid]
        self._coulomb_base = [float(m.actuator_biasprm[i, 3]) for i in self._dc_aid]
        nbias = m.actuator_biasprm.shape[1]
        rows, profiles = [], []
        for k, (n, base) in enumerate(zip(DC_JOINTS, self._static_base, strict=True)):
            c, half, flank, peak = _numerics(m, f"static_profile_{n}", 4)
            if not (half >= 0 and flank > 0 and peak >= base):
                raise ValueError(
                    f"static_profile_{n} needs halfwidth >= 0, flank > 0, "
                    f"peak >= the lugre static level {base}"
                )
            profiles.append((c, half, flank, peak))
            badr = self._dc_aid[k] * nbias + 4
            ratio = self._coulomb_base[k] / base if base > 0 else 0.0  # Coulomb per static
            edge, inv_flank, rise = half + flank, 1.0 / flank, peak - base
            rows.append((self._qadr[k], badr, badr - 1, base, c, edge, inv_flank, rise, ratio))
        self._static_rows = tuple(rows)  # the hot path's form of the same profiles
        self._static_profile = tuple(profiles)

    # -- time ---------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """Physics timestep, s."""
        return float(self.model.opt.timestep)

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return float(self.data.time)

    # -- inputs -------------------------------------------------------------------------
    def set_armature_voltages(self, body: float, shoulder: float, elbow: float) -> None:
        """Armature voltages of the three DC joint motors (clipped to the rails).

        They act from the second timestep of the next `step` (twin-side addition 4).

        Parameters
        ----------
        body, shoulder, elbow
            Volts.
        """
        self._set_drives(body, shoulder, elbow)

    def _python_set_drives(self, body: float, shoulder: float, elbow: float) -> None:
        """`set_armature_voltages`' Python reference (the compiled arm's must equal it)."""
        lo, hi, ctrl, adr = self._clo, self._chi, self._ctrl_mv, self._cadr
        ctrl[adr[0]] = float(lo[0] if body < lo[0] else (hi[0] if body > hi[0] else body))
        ctrl[adr[1]] = float(
            lo[1] if shoulder < lo[1] else (hi[1] if shoulder > hi[1] else shoulder)
        )
        ctrl[adr[2]] = float(lo[2] if elbow < lo[2] else (hi[2] if elbow > hi[2] else elbow))

    def armature_voltages(self) -> tuple[float, float, float]:
        """The armature voltages last set, whether or not they act yet (addition 4).

        Returns
        -------
        tuple of float
            Body, shoulder, elbow (V).
        """
        ctrl, adr = self._ctrl_mv, self._cadr
        return (ctrl[adr[0]], ctrl[adr[1]], ctrl[adr[2]])

    @property
    def gripper_voltage(self) -> float:
        """The gripper motor's voltage as set (after the clip to its ctrlrange), V."""
        return float(self.data.ctrl[self._cadr[3]])

    def set_gripper_voltage(self, v: float) -> None:
        """Gripper-motor voltage (positive winds the spool, opening the jaws).

        At 0 V the self-locking gear holds the spool where it is (twin-side addition 2).

        Parameters
        ----------
        v
            Volts (clipped to the actuator's ctrlrange).
        """
        d = self.data
        d.ctrl[self._cadr[3]] = min(max(v, self._clo[3]), self._chi[3])
        if v == 0.0:
            if not d.eq_active[self._lock]:
                self.model.eq_data[self._lock, 0] = d.qpos[self._spool_adr]
                d.eq_active[self._lock] = 1
        else:
            d.eq_active[self._lock] = 0

    def step_steppers(self, dir_a: int, dir_b: int) -> None:
        """Move each wrist stepper shaft by one step.

        ``(+1, +1)`` raises pitch by one step angle, ``(+1, -1)`` turns roll by one step
        angle (Table 3.2d(iii)-1).

        Parameters
        ----------
        dir_a, dir_b
            Directions of shafts A and B: -1, 0 or +1.
        """
        for name, d in (("dir_a", dir_a), ("dir_b", dir_b)):
            if d not in (-1, 0, 1):
                raise ValueError(f"{name} must be -1, 0 or +1, got {d!r}")
        self.data.ctrl[self._cadr[4]] += dir_a * self._step_rad
        self.data.ctrl[self._cadr[5]] += dir_b * self._step_rad

    @property
    def step_angle_rad(self) -> float:
        """Wrist output angle per stepper step, rad (from the model)."""
        return self._step_rad

    @property
    def pot_span_v(self) -> float:
        """Voltage a DC joint's pot spans over its range, V (the model's ``pot_span_v``)."""
        return self._pot_span_v

    def wrist_code(self, joint: str, angle_rad: float) -> int:
        """The stepper code of a wrist joint at an angle: steps from the lower stop (§7.2a).

        Parameters
        ----------
        joint
            ``pitch`` or ``roll``.
        angle_rad
            Joint angle (rad).

        Returns
        -------
        int
            The nearest code.
        """
        lo, _ = self.joint_range(self._wrist(joint))
        return round((angle_rad - lo) / self._step_rad)

    def wrist_angle(self, joint: str, code: int) -> float:
        """The angle of a wrist joint at a stepper code (the inverse of `wrist_code`).

        Parameters
        ----------
        joint
            As `wrist_code`.
        code
            Steps from the lower stop.

        Returns
        -------
        float
            Angle (rad).
        """
        lo, _ = self.joint_range(self._wrist(joint))
        return lo + code * self._step_rad

    def wrist_reference_codes(self) -> tuple[int, int]:
        """ALIGN's preset codes: the ``wrist_reference`` keyframe's pose.

        Returns
        -------
        tuple of int
            (pitch, roll) codes.
        """
        q = self.keyframe_angles("wrist_reference")
        return self.wrist_code("pitch", q[3]), self.wrist_code("roll", q[4])

    @staticmethod
    def _wrist(joint: str) -> str:
        if joint not in WRIST_JOINTS:
            raise ValueError(f"joint must be one of {WRIST_JOINTS}, got {joint!r}")
        return joint

    # -- stepping -----------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` timesteps.

        ``mujoco.mj_step`` plus the twin-side additions: the static-friction update
        (addition 3, every `STATIC_UPDATE_S` of simulated time, on a fixed grid of
        timesteps whatever the call sizes) and the damage latch (addition 1); the drive
        hold (addition 4) is MuJoCo's own. Compiled, or the Python reference
        (`_python_step`) with ``TASROBOT_SERVO=python``.

        Parameters
        ----------
        n
            Timesteps, >= 1.
        """
        self._step(n)

    def _steppers(
        self,
    ) -> tuple[Callable[[int], None], Callable[[float, float, float], None], object]:
        """`step`'s and `set_armature_voltages`' work and the loop that does it: the arm's
        compiled loop (`twin.servo_loop`, docs/decisions.md#compiled-arm-step; its ``ramp``
        and ``record`` are `ramp_until_moved`'s and `record_pot`'s), or the Python
        reference and None with ``TASROBOT_SERVO=python`` in the environment."""
        if servo_loop.python_reference_selected():
            return self._python_step, self._python_set_drives, None
        indices, values = self._loop_tables()
        loop = servo_loop.build_loop(self, (), (), (), indices, values)
        return loop.step, loop.set_drives, loop

    def _python_step(self, n: int) -> None:
        """`step`'s Python reference (the compiled arm's must equal it)."""
        if n < 1:
            raise ValueError(f"n must be a positive number of steps, got {n!r}")
        m, d = self.model, self.data
        left = self._static_left
        if left == 0:
            self._update_static_friction()
            left = self._static_chunk
        if n <= left:  # no further static-friction update due on the way
            _mj_step(m, d, n)
            left -= n
        else:
            while n > 0:
                if left == 0:
                    self._update_static_friction()
                    left = self._static_chunk
                k = n if n < left else left
                _mj_step(m, d, k)
                n -= k
                left -= k
        self._static_left = left
        if self._sensor_mv[self._tension_adr] > self.damage_threshold_n:
            self._damaged = True

    def ramp_until_moved(
        self, i: int, sign: int, dv: float, count: int, move_rad: float
    ) -> int | None:
        """Ramp DC joint ``i``'s drive from rest until the joint moves (§5.4's breakaway).

        At timestep ``s`` (1, 2, ... ``count``) the drive is ``sign * s * dv`` and the other
        two 0 V (`set_armature_voltages`), then one timestep is taken (`step`), until the
        joint stands more than ``move_rad`` from where it stood. Compiled (the arm's own
        loop, docs/decisions.md#compiled-bench-drives), or those calls one by one with
        ``TASROBOT_SERVO=python``: the same bits.

        Parameters
        ----------
        i
            0 body, 1 shoulder, 2 elbow.
        sign
            The ramp's direction, +1 or -1.
        dv
            The ramp's rise per timestep (V).
        count
            Timesteps at most, >= 0.
        move_rad
            The move that counts as breakaway (rad).

        Returns
        -------
        int or None
            The timestep ``s`` the joint had moved by, None if it had not within ``count``.
        """
        _check_dc_index(i)
        if self._own_loop is None:
            return self._python_ramp(i, sign, dv, count, move_rad)
        return self._own_loop.ramp(i, sign, float(dv), count, float(move_rad)) or None

    def _python_ramp(self, i: int, sign: int, dv: float, count: int, move: float) -> int | None:
        """`ramp_until_moved`'s Python reference (the compiled loop's must equal it)."""
        if sign not in (1, -1) or count < 0:
            raise ValueError(f"need sign +1 or -1 and count >= 0, got {(sign, count)}")
        volts = [0.0, 0.0, 0.0]
        drive, step, angle = self.set_armature_voltages, self.step, self.joint_angle
        q0 = angle(i)
        for s in range(1, count + 1):
            volts[i] = sign * s * dv
            drive(*volts)
            step()
            if abs(angle(i) - q0) > move:
                return s
        return None

    def record_pot(self, i: int, t: np.ndarray, y: np.ndarray, t0: float, stop_v: float) -> int:
        """Step one timestep at a time recording DC joint ``i``'s pot (§5.2's step test).

        After timestep ``s`` (1, 2, ...) ``t[s]`` is `time` less ``t0`` and ``y[s]`` the
        `pot_voltage`, until ``y[s]`` passes ``stop_v`` (in its sign's direction) or fills
        ``y``. Compiled (docs/decisions.md#compiled-bench-drives), or `step`, `time` and
        `pot_voltage` one by one with ``TASROBOT_SERVO=python``: the same bits.

        Parameters
        ----------
        i
            0 body, 1 shoulder, 2 elbow.
        t, y
            float64 arrays of the same length n + 1 (s since ``t0``, V), written from 1.
        t0
            The record's time origin (s).
        stop_v
            The pot bound (V, signed).

        Returns
        -------
        int
            The last sample's index (n when the bound was not passed).
        """
        _check_dc_index(i)
        if t.shape != y.shape or t.ndim != 1 or t.size < 1:
            raise ValueError(f"t and y need one equal length, got {t.shape} and {y.shape}")
        sign, limit = float(np.sign(stop_v)), float(abs(stop_v))
        if self._own_loop is None:
            return self._python_record(i, t, y, t0, sign, limit)
        n, time = self._own_loop.record(
            i, t, y, float(t0), self.time, self.dt, sign, limit, y.size - 1
        )
        if time != self.time:
            raise RuntimeError(f"the record's clock {time!r} parted from MuJoCo's {self.time!r}")
        return n

    def _python_record(
        self, i: int, t: np.ndarray, y: np.ndarray, t0: float, sign: float, limit: float
    ) -> int:
        """`record_pot`'s Python reference (the compiled loop's must equal it)."""
        step, pot = self.step, self.pot_voltage
        n = y.size - 1
        for s in range(1, n + 1):
            step()
            t[s] = self.time - t0
            v = y[s] = pot(i)
            if v * sign > limit:
                return s
        return n

    def step_servo(
        self,
        first: int,
        period: int,
        count: int,
        servo: Callable[[float, float, float], tuple[float, float, float]],
    ) -> None:
        """Run ``count`` periods of a servo on the DC joints.

        Step ``first`` timesteps (0 or more), then set the armature voltages that
        ``servo(body, shoulder, elbow pot voltages)`` returns; then again each ``period``
        timesteps later, ``count`` times in all. The same operations, on the same values
        and in the same order, as calling `step`, `dc_pot_voltages` and
        `set_armature_voltages` in turn (the scheduler's stretches of board events where
        nothing else is due), with what they look up fetched once. ``servo`` returns
        Python floats (it is the analog board's, `twin.analog_board.AnalogBoard.servo_function`).

        Parameters
        ----------
        first
            Timesteps before the first servo evaluation, >= 0.
        period
            Timesteps between evaluations, >= 1.
        count
            Evaluations, >= 0.
        servo
            ``servo(body, shoulder, elbow pot volts) -> armature volts`` (V).
        """
        self.servo_stepper(servo)(first, period, count)

    def servo_stepper(
        self,
        servo: Callable[[float, float, float], tuple[float, float, float]],
        *,
        compiled: bool | None = None,
    ) -> Callable[[int, int, int], None]:
        """`step_servo` with ``servo`` bound: ``run(first, period, count)``.

        The analog board's servo (`twin.analog_board.AnalogBoard.servo_function`) runs on
        the compiled loop (`twin.servo_loop`, docs/decisions.md#compiled-servo): the same
        operations on the same values in the same order, bit for bit, in one C call per
        stretch. Any other ``servo``, a board with a channel the loop does not model
        (`twin.analog_board.BoardServo.compiled_inputs`), ``compiled=False`` or
        ``TASROBOT_SERVO=python`` in the environment take the Python reference loop.

        Parameters
        ----------
        servo
            ``servo(body, shoulder, elbow pot volts) -> armature volts`` (V).
        compiled
            ``None``: the compiled loop where it applies; ``False``: the Python
            reference; ``True``: the compiled loop or an error.

        Returns
        -------
        callable
            ``run(first, period, count)``, as `step_servo` (timesteps).
        """
        inputs = getattr(servo, "compiled_inputs", None)
        if compiled is None:
            compiled = inputs is not None and not servo_loop.python_reference_selected()
        if not compiled:
            return self._python_stepper(getattr(servo, "python", servo))
        if inputs is None:
            raise ValueError("the compiled loop runs the analog board's servo_function only")
        return self._compiled_stepper(*inputs)

    def _compiled_stepper(
        self, channels, references_v, lab_dac_v
    ) -> Callable[[int, int, int], None]:
        """The compiled loop's ``run`` over this arm and the board's channels and buffers."""
        indices, values = self._loop_tables()
        loop = servo_loop.build_loop(self, channels, references_v, lab_dac_v, indices, values)
        return loop.run

    def _loop_tables(self) -> tuple[list[int], list[float]]:
        """The arm's addresses and constants as `twin.servo_loop.build_loop` takes them."""
        indices = [*self._qadr[:3], *self._cadr[:3], self._tension_adr, self._static_chunk]
        values = [*self._pot_mid, *self._pot_gain, *self._clo[:3], *self._chi[:3]]
        for adr, badr, cadr, base, c, edge, inv_flank, rise, ratio in self._static_rows:
            indices += [adr, badr, cadr]
            values += [base, c, edge, inv_flank, rise, ratio]
        return indices, values

    def _python_stepper(
        self, servo: Callable[[float, float, float], tuple[float, float, float]]
    ) -> Callable[[int, int, int], None]:
        """The Python reference loop of `servo_stepper` (what the compiled loop must equal).

        What the stretch looks up (the model, MuJoCo's buffers, the joints' addresses, pot
        scales and drive limits, none of which an arm ever replaces) is fetched here once,
        so a scheduler serving one board event at a time pays no set-up per call; the
        static-friction grid position and the damage threshold are read at each call.
        """
        m, d, chunk = self.model, self.data, self._static_chunk
        q, ctrl, sensor, tension = self._qpos_mv, self._ctrl_mv, self._sensor_mv, self._tension_adr
        qa0, qa1, qa2 = self._qadr[0], self._qadr[1], self._qadr[2]
        a0, a1, a2 = self._cadr[0], self._cadr[1], self._cadr[2]
        (mid0, mid1, mid2), (g0, g1, g2) = self._pot_mid, self._pot_gain
        (lo0, lo1, lo2, _), (hi0, hi1, hi2, _) = self._clo, self._chi
        step, update_static = self._python_step, self._update_static_friction

        def run(first: int, period: int, count: int) -> None:
            if first < 0 or period < 1 or count < 0:
                raise ValueError(
                    f"need first >= 0, period >= 1, count >= 0, got {first, period, count}"
                )
            left, s, threshold = self._static_left, first, self.damage_threshold_n
            try:
                for _ in range(count):
                    if s and left == 0:  # step(s) begins with a static-friction update
                        update_static()
                        left = chunk
                    if 0 < s <= left:  # step(s), no further update due on the way
                        _mj_step(m, d, s)
                        left -= s
                        if sensor[tension] > threshold:
                            self._damaged = True
                    elif s:  # step(s) itself: another update falls in it
                        self._static_left = left
                        step(s)
                        left = self._static_left
                    v0, v1, v2 = servo(
                        (q[qa0] - mid0) * g0, (q[qa1] - mid1) * g1, (q[qa2] - mid2) * g2
                    )
                    ctrl[a0] = lo0 if v0 < lo0 else (hi0 if v0 > hi0 else v0)
                    ctrl[a1] = lo1 if v1 < lo1 else (hi1 if v1 > hi1 else v1)
                    ctrl[a2] = lo2 if v2 < lo2 else (hi2 if v2 > hi2 else v2)
                    s = period
            finally:
                self._static_left = left

        return run

    def _update_static_friction(self) -> None:
        """Twin-side addition 3: each DC motor's LuGre static level from its joint angle,
        and its Coulomb level in proportion (``biasprm`` 4 and 3)."""
        qpos, bias = self._qpos_mv, self._bias_mv
        for adr, badr, cadr, base, c, edge, inv_flank, rise, ratio in self._static_rows:
            u = qpos[adr] - c
            x = (edge - (u if u >= 0.0 else -u)) * inv_flank  # |u| without a call
            if x <= 0.0:
                level = base
            elif x >= 1.0:
                level = base + rise
            else:
                level = base + rise * x * x * (3.0 - 2.0 * x)
            bias[badr] = level
            bias[cadr] = level * ratio
        self._static_left = self._static_chunk

    def static_friction_v(self, i: int, q: float | None = None) -> float:
        """LuGre static level of a DC joint, as an armature voltage at stall.

        The torque × R / (N·K), from the MJCF profile of twin-side addition 3.

        Parameters
        ----------
        i
            0 body, 1 shoulder, 2 elbow.
        q
            Joint angle (rad); default the present one.

        Returns
        -------
        float
            Volts.
        """
        _check_dc_index(i)
        q = float(self.data.qpos[self._qadr[i]]) if q is None else float(q)
        c, half, flank, peak = self._static_profile[i]
        level = tight_spot_level(q, self._static_base[i], c, half, flank, peak)
        m, aid = self.model, self._dc_aid[i]
        return float(level * m.actuator_gainprm[aid, 0] / m.actuator_gainprm[aid, 1])

    def coulomb_friction_v(self, i: int, q: float | None = None) -> float:
        """LuGre Coulomb level of a DC joint, as an armature voltage at stall.

        The static level of `static_friction_v` times the ``lugre`` attribute's
        Coulomb-to-static ratio (twin-side addition 3).

        Parameters
        ----------
        i, q
            As `static_friction_v`.

        Returns
        -------
        float
            Volts.
        """
        return self.static_friction_v(i, q) * self._static_rows[i][8]

    # -- outputs ------------------------------------------------------------------------
    def pot_voltage(self, i: int) -> float:
        """Pot voltage of a DC joint.

        Parameters
        ----------
        i
            0 body, 1 shoulder, 2 elbow.

        Returns
        -------
        float
            Volts (±10 V about mid-range).
        """
        _check_dc_index(i)
        return (self.data.qpos[self._qadr[i]] - self._pot_mid[i]) * self._pot_gain[i]

    def dc_pot_voltages(self) -> tuple[float, float, float]:
        """Pot voltages of body, shoulder and elbow (as `pot_voltage`, in one call).

        Returns
        -------
        tuple of float
            Volts.
        """
        q, a, mid, g = self._qpos_mv, self._qadr, self._pot_mid, self._pot_gain
        return (
            (q[a[0]] - mid[0]) * g[0],
            (q[a[1]] - mid[1]) * g[1],
            (q[a[2]] - mid[2]) * g[2],
        )

    def pot_v_per_rad(self, i: int) -> float:
        """Pot gain of DC joint ``i`` (as `pot_voltage`), V/rad: the span over the compiled
        joint range."""
        _check_dc_index(i)
        return self._pot_gain[i]

    @property
    def gripper_pot(self) -> tuple[int, float, float]:
        """The gripper pot's terms: `gripper_pot_voltage` is ``(qpos[adr] - lo) * gain``.

        Returns
        -------
        tuple
            The spool's ``qpos`` address, its closed stop (rad) and the gain (V/rad).
        """
        return self._spool_adr, self._spool_lo, self._gpot_gain

    def gripper_pot_voltage(self) -> float:
        """Gripper-motor pot voltage: 0 at the spool's closed stop, positive wound.

        Returns
        -------
        float
            Volts.
        """
        return (self._qpos_mv[self._spool_adr] - self._spool_lo) * self._gpot_gain

    def joint_angles(self) -> np.ndarray:
        """Angles of body, shoulder, elbow, pitch and roll.

        Returns
        -------
        numpy.ndarray
            Five angles (rad), a copy.
        """
        return self.data.qpos[self._qadr].copy()

    def joint_angle(self, i: int) -> float:
        """Angle of one joint.

        Parameters
        ----------
        i
            0 body, 1 shoulder, 2 elbow, 3 pitch, 4 roll.

        Returns
        -------
        float
            Radians.
        """
        return float(self.data.qpos[self._qadr[i]])

    def joint_range(self, joint: str) -> tuple[float, float]:
        """Compiled range of a joint.

        Parameters
        ----------
        joint
            ``body`` .. ``roll``.

        Returns
        -------
        tuple of float
            (low, high), rad.
        """
        if joint not in JOINTS:
            raise ValueError(f"joint must be one of {JOINTS}, got {joint!r}")
        lo, hi = self.model.jnt_range[self._jid[JOINTS.index(joint)]]
        return float(lo), float(hi)

    def voltage_range(self, i: int) -> tuple[float, float]:
        """Armature-voltage limits (the ``ctrlrange``) of a DC joint.

        Parameters
        ----------
        i
            As `pot_voltage`.

        Returns
        -------
        tuple of float
            (low, high), V.
        """
        _check_dc_index(i)
        return self._clo[i], self._chi[i]

    def joint_velocities(self) -> np.ndarray:
        """Angular velocities of body, shoulder, elbow, pitch and roll.

        Returns
        -------
        numpy.ndarray
            Five velocities (rad/s), a copy.
        """
        return self.data.qvel[self._vadr].copy()

    @property
    def jaw_opening(self) -> float:
        """Opening of each jaw about its pivot, rad (sensor ``jaw_opening``)."""
        return float(self.data.sensordata[self._open_adr])

    @property
    def string_tension(self) -> float:
        """Tension of the gripper string, N (sensor ``string_tension``; 0 when slack)."""
        return float(self.data.sensordata[self._tension_adr])

    @property
    def damaged(self) -> bool:
        """True once the string tension has exceeded `damage_threshold_n` (latched)."""
        return self._damaged

    # -- lab set-up ---------------------------------------------------------------------
    @property
    def fixture(self) -> str | None:
        """The DC joint mounted in the identification fixture, or None."""
        return self._fixture

    def set_fixture(self, joint: str | None) -> None:
        """Mount a joint in the §4.5 fixture (gravity along its axis), or remove it.

        The direction is taken from the joint's world axis at the current pose; the other
        joints are expected to hold still while the fixture is in use (as on the bench).

        Parameters
        ----------
        joint
            A DC joint's name, or None to remove the fixture.
        """
        m, d = self.model, self.data
        if joint is None:
            m.opt.gravity[:] = self._gravity0
        else:
            if joint not in DC_JOINTS:
                raise ValueError(f"joint must be one of {DC_JOINTS} or None, got {joint!r}")
            mujoco.mj_kinematics(m, d)
            axis = d.xaxis[self._jid[JOINTS.index(joint)]]
            g = float(np.linalg.norm(self._gravity0))
            m.opt.gravity[:] = -g * axis / np.linalg.norm(axis)
        self._fixture = joint
        mujoco.mj_forward(m, d)

    # -- state --------------------------------------------------------------------------
    def snapshot(self) -> ArmSnapshot:
        """Copy of the complete state (restoring it reproduces the run bit for bit).

        Returns
        -------
        ArmSnapshot
        """
        m, d = self.model, self.data
        state = np.empty(mujoco.mj_stateSize(m, _STATE))
        mujoco.mj_getState(m, d, state, _STATE)
        lock = float(m.eq_data[self._lock, 0])
        levels = tuple(float(m.actuator_biasprm[i, 4]) for i in self._dc_aid)
        gravity = m.opt.gravity.copy()
        return ArmSnapshot(
            state, lock, self._damaged, gravity, self._fixture, levels, self._static_left
        )

    def restore(self, snap: ArmSnapshot) -> None:
        """Return to a state taken by `snapshot`.

        Parameters
        ----------
        snap
            An `ArmSnapshot` of this arm.
        """
        m, d = self.model, self.data
        mujoco.mj_setState(m, d, snap.state, _STATE)
        m.eq_data[self._lock, 0] = snap.lock_position
        m.opt.gravity[:] = snap.gravity
        self._damaged = snap.damaged
        self._fixture = snap.fixture
        for k, (aid, level) in enumerate(zip(self._dc_aid, snap.static_levels, strict=True)):
            m.actuator_biasprm[aid, 4] = level
            m.actuator_biasprm[aid, 3] = level * self._static_rows[k][8]
        self._static_left = snap.static_steps_left
        mujoco.mj_forward(m, d)

    def reset(self, keyframe: str = "home") -> None:
        """Reset to an MJCF keyframe; clears the damage.

        Parameters
        ----------
        keyframe
            ``home`` or ``wrist_reference``.
        """
        kid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
        if kid < 0:
            names = [self.model.key(i).name for i in range(self.model.nkey)]
            raise ValueError(f"keyframe must be one of {names}, got {keyframe!r}")
        m, d = self.model, self.data
        mujoco.mj_resetDataKeyframe(m, d, kid)
        for offset in self._offsets:
            d.qfrc_applied[offset.dof_adr] = offset.torque_nm
        for aid, adr in zip(self._dc_aid, self._cadr, strict=False):  # no drive pending
            mujoco.mj_initCtrlHistory(m, d, aid, None, d.ctrl[adr : adr + 1])
        self.model.eq_data[self._lock, 0] = self.data.qpos[self._spool_adr]
        self.data.eq_active[self._lock] = 1
        self._damaged = False
        mujoco.mj_forward(self.model, self.data)
        self._update_static_friction()

    def keyframe_angles(self, keyframe: str = "home") -> np.ndarray:
        """Body..roll angles of an MJCF keyframe.

        Parameters
        ----------
        keyframe
            ``home`` or ``wrist_reference``.

        Returns
        -------
        numpy.ndarray
            Five angles (rad).
        """
        kid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
        if kid < 0:
            names = [self.model.key(i).name for i in range(self.model.nkey)]
            raise ValueError(f"keyframe must be one of {names}, got {keyframe!r}")
        return self.model.key_qpos[kid][self._qadr].copy()

    def set_joint_angles(self, angles: dict[str, float]) -> None:
        """Place joints at angles with zero velocity, e.g. to set up a bench test.

        The wrist shafts' targets follow the new pitch/roll so the steppers hold them.

        Parameters
        ----------
        angles
            Angle (rad) by joint name; joints not named stay where they are.
        """
        m, d = self.model, self.data
        for name, q in angles.items():
            if name not in JOINTS:
                raise ValueError(f"joint names must be in {JOINTS}, got {name!r}")
            k = JOINTS.index(name)
            lo, hi = m.jnt_range[self._jid[k]]
            if not lo <= q <= hi:
                raise ValueError(f"{name} angle must be in [{lo:.4f}, {hi:.4f}] rad, got {q}")
            d.qpos[self._qadr[k]] = q
            d.qvel[self._vadr[k]] = 0.0
        p, r = d.qpos[self._qadr[3]], d.qpos[self._qadr[4]]
        d.ctrl[self._cadr[4]] = p + r
        d.ctrl[self._cadr[5]] = p - r
        mujoco.mj_forward(m, d)
        self._update_static_friction()

    def bare_copy(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """Bare MuJoCo where the arm stands, for timing ``mj_step`` against the twin.

        The arm's MJCF compiled as written (no drive-delay buffer), with the values the
        twin-side additions have put in the model (static levels, the spool lock's
        position, gravity) and an ``MjData`` holding the arm's state (everything but the
        delay buffer). Needs `model_path`.

        Returns
        -------
        tuple
            ``(MjModel, MjData)``.
        """
        if self.model_path is None:
            raise ValueError("the bare model is compiled from the arm's MJCF: model_path is None")
        m = mujoco.MjModel.from_xml_path(self.model_path)
        m.actuator_biasprm[:] = self.model.actuator_biasprm
        m.eq_data[:] = self.model.eq_data
        m.opt.gravity[:] = self.model.opt.gravity
        sig = int(_STATE) & ~int(mujoco.mjtState.mjSTATE_HISTORY)
        state = np.empty(mujoco.mj_stateSize(self.model, sig))
        mujoco.mj_getState(self.model, self.data, state, sig)
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, state, sig)
        mujoco.mj_forward(m, d)
        return m, d

    # -- model lookups for the upper layers (they never import mujoco) ------------------
    @property
    def nq(self) -> int:
        """Length of the model's ``qpos`` (the width of a trace's qpos columns)."""
        return int(self.model.nq)

    def qpos_index(self, joint: str) -> int:
        """Index of ``joint`` (as `joint_range`) in ``qpos`` and in a trace's qpos columns."""
        if joint not in JOINTS:
            raise ValueError(f"joint must be one of {JOINTS}, got {joint!r}")
        return self._qadr[JOINTS.index(joint)]

    def angles_of_qpos(self, qpos: np.ndarray) -> dict[str, np.ndarray]:
        """Body..roll angles from rows of ``qpos``.

        Parameters
        ----------
        qpos
            Rows of generalised positions, shape (n, nq).

        Returns
        -------
        dict of str to numpy.ndarray
            One array of angles (rad) per joint name.
        """
        q = np.asarray(qpos, dtype=float).reshape(-1, self.nq)
        return {name: q[:, adr].copy() for name, adr in zip(JOINTS, self._qadr, strict=True)}

    def joint_inertia(self, joint: str, angles: dict[str, float] | None = None) -> float:
        """Total inertia about a joint's axis, the diagonal of ``mj_fullM``.

        At the present pose with ``angles`` put in place; it includes the rotor armature ×
        gear². Evaluated on a scratch ``MjData``: the arm's state is not touched.

        Parameters
        ----------
        joint
            ``body`` .. ``roll``.
        angles
            Angles (rad) by joint name put in place first; None for the present pose.

        Returns
        -------
        float
            kg·m².
        """
        if joint not in JOINTS:
            raise ValueError(f"joint must be one of {JOINTS}, got {joint!r}")
        dof = self._vadr[JOINTS.index(joint)]
        m = self.model
        data = mujoco.MjData(m)
        data.qpos[:] = self.data.qpos
        for name, q in (angles or {}).items():
            data.qpos[self.qpos_index(name)] = q
        mujoco.mj_forward(m, data)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, data, full)
        return float(full[dof, dof])

    def gravity_voltage(self, joint: str) -> float:
        """Armature voltage whose stall torque equals the gravity torque on DC ``joint``.

        At the arm's present pose and gravity (so 0 in the fixture); the stall torque per
        volt N·Kt/R is read from the compiled ``dcmotor`` (gainprm = R, K; gear): the
        equivalent disturbance voltage Vd of Fig. 4.1-4 and §5.3 (sign: positive gravity
        torque pulls the joint towards positive angles).

        Parameters
        ----------
        joint : str
            ``body``, ``shoulder`` or ``elbow``.

        Returns
        -------
        float
            The voltage, V.
        """
        if joint not in DC_JOINTS:
            raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
        m, d = self.model, self.data
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, joint)
        r_ohm, k_nm_per_a = m.actuator_gainprm[aid, 0], m.actuator_gainprm[aid, 1]
        per_volt = m.actuator_gear[aid, 0] * k_nm_per_a / r_ohm
        mujoco.mj_forward(m, d)
        dof = m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, joint)]
        return float(-d.qfrc_bias[dof] / per_volt)
