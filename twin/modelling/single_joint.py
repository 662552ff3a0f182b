"""The grey-box's single-joint plant: one DC joint as its own MJCF (thesis §4.2, §4.7).

:class:`JointPlant` is a single-joint MJCF built with MjSpec from a joint's
:class:`twin.modelling.joint_parameters.JointParameters` (a hinge with the joint's total
inertia and damping, driven by a copy of its native ``dcmotor`` with the LuGre dry
friction): the grey-box model of :mod:`identification.greybox`. Each parameter set's
record is stepped in C (:mod:`twin.joint_plant`: ``mj_step``'s arithmetic for this model,
bit for bit, its constants read from the compiled model); the reference, ``engine="mujoco"``
or ``TASROBOT_GREYBOX=mujoco``, steps it by MuJoCo, a thread per set (``mj_step`` in runs
between the drive's changes; ``mujoco.rollout`` near the tight spot). The analog board's
identification path is applied to the DAC codes here (gain, clip at the saturations, hold
over the sample interval, the twin's one-timestep drive hold and board sampling as a delay
of whole physics steps).

What the single-joint plant leaves out (stated, and measured in
``tests/test_single_joint.py``): the held joints' residual motion and the ADC's quantisation
(the simulated pot voltage is compared with the codes directly). The position-dependent
static friction of ``twin/arm.py`` (addition 3) is followed when the plant is given the
record's start angle (``JointPlant(start_angle_rad=...)``; on the MuJoCo path
``mujoco.rollout`` cannot change ``biasprm`` during a rollout, so chunks that meet the
profile are stepped from Python); without it the joint has the MJCF's base level. The drive offset
(``twin.drive_offset``; each value set's, else the MJCF's) is applied as the arm applies
it, a constant ``qfrc_applied``.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from twin import compiled, joint_plant
from twin.modelling.joint_parameters import JointParameters

__all__ = [
    "CHECK_SAMPLES",
    "DRIVE_DELAY_STEPS",
    "ENGINES",
    "GreyboxValues",
    "JointPlant",
    "with_values",
]

#: How a plant's rollouts are stepped: in C (:mod:`twin.joint_plant`, the default) or by
#: MuJoCo's ``mj_step`` (the reference, ``TASROBOT_GREYBOX=mujoco``).
ENGINES = ("compiled", "mujoco")

#: MuJoCo stages the one-hinge model has nothing for (no contact, limit, constraint or
#: sensor): skipped, which leaves every state bit for bit as it is and makes a step cheaper.
_UNUSED_STAGES = (
    mujoco.mjtDisableBit.mjDSBL_CONTACT
    | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    | mujoco.mjtDisableBit.mjDSBL_LIMIT
    | mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
    | mujoco.mjtDisableBit.mjDSBL_EQUALITY
    | mujoco.mjtDisableBit.mjDSBL_SENSOR
    | mujoco.mjtDisableBit.mjDSBL_MIDPHASE
    | mujoco.mjtDisableBit.mjDSBL_WARMSTART
)
#: Physics steps per chunk of the position-dependent plant (:meth:`JointPlant.simulate`):
#: a multiple of the static level's update interval; longer chunks mean fewer calls, and
#: more steps stepped twice when a chunk meets the tight spot.
PROFILE_CHUNK_STEPS = 250

#: Samples of the first record a process steps in C that are stepped by ``mj_step`` too
#: and compared bit for bit (:meth:`JointPlant._check`).
CHECK_SAMPLES = 20
#: The MuJoCo versions whose ``mj_step`` the C has matched in this process.
_CHECKED: set[str] = set()

#: Physics steps between a DAC update and the armature voltage it sets acting on the motor:
#: the arm holds a new voltage one timestep (twin/arm.py, addition 4); the board runs at
#: 1 kHz during identification. The delay that fits the twin's body record best
#: (tests/test_single_joint.py).
DRIVE_DELAY_STEPS = 1


@dataclass(frozen=True)
class GreyboxValues:
    """The fitted physical parameters of one grey-box evaluation (SI, joint side)."""

    inertia_kg_m2: float
    damping_nms_per_rad: float
    inductance_h: float
    coulomb_v: float
    #: The drive offset (V at the armature, ``twin.drive_offset``); None: the plant's.
    drive_offset_v: float | None = None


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
        engine: str | None = None,
    ):
        """``start_angle_rad``: the joint's angle at the record's start; given, and with a
        static profile that rises, the static and Coulomb levels follow the angle as
        ``twin/arm.py`` sets them (every ``STATIC_UPDATE_S``). ``engine``: ``"compiled"``
        (:mod:`twin.joint_plant`) or ``"mujoco"`` (``mj_step``, the reference); None:
        ``"mujoco"`` when ``TASROBOT_GREYBOX=mujoco``, else ``"compiled"``."""
        if engine is None:
            reference = compiled.environment_selects(joint_plant.REFERENCE_ENV, "mujoco")
            engine = "mujoco" if reference else "compiled"
        if engine not in ENGINES:
            raise ValueError(f"engine {engine!r}: one of {', '.join(ENGINES)}")
        self.engine = engine
        self.params = params
        self.delay_steps = int(delay_steps)
        self._data: list[mujoco.MjData] = []  # one per rollout thread, grown as needed
        profile = params.static_profile
        rises = len(profile) >= 4 and params.static_v > 0 and profile[3] > params.static_v
        self.start_angle_rad = start_angle_rad if rises else None

    @property
    def position_dependent(self) -> bool:
        """Does the plant follow the MJCF's position-dependent static friction?"""
        return self.start_angle_rad is not None

    def offset_torques_nm(self, values: list[GreyboxValues]) -> np.ndarray:
        """Each value set's drive offset as the constant joint torque ``V_o · N K / R``
        (N·m; ``twin.drive_offset``; the plant's offset where the set has None)."""
        own = self.params.drive_offset_v
        volts = [own if v.drive_offset_v is None else v.drive_offset_v for v in values]
        return np.asarray(volts, dtype=float) * self.params.torque_per_volt

    def start_values(self) -> GreyboxValues:
        p = self.params
        return GreyboxValues(
            p.inertia_kg_m2,
            p.damping_nms_per_rad,
            p.inductance_h,
            max(p.coulomb_v, 1e-3),
            p.drive_offset_v,
        )

    def build(self, v: GreyboxValues) -> mujoco.MjModel:
        """The compiled single-joint model for values ``v``."""
        p = self.params
        spec = mujoco.MjSpec()
        spec.option.timestep = p.physics_dt_s
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.option.gravity = [0.0, 0.0, 0.0]
        spec.option.disableflags = int(_UNUSED_STAGES)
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

    def bare_cpu_per_step(self, nsteps: int = 200_000, *, engine: str = "mujoco") -> float:
        """CPU seconds per physics step of the model at the start values under a constant
        drive: bare ``mj_step`` (``engine="mujoco"``: the floor of a MuJoCo rollout's cost
        per step) or the compiled rollout (``"compiled"``, :func:`twin.joint_plant.rollout`).

        Parameters
        ----------
        nsteps
            Steps timed (at least 1).
        engine
            ``"mujoco"`` or ``"compiled"``.

        Returns
        -------
        float
            Seconds of this process's CPU time per step.
        """
        import time

        model = self.build(self.start_values())
        nsteps = max(1, int(nsteps))
        if engine == "compiled":
            per = 50  # physics steps per sample: the C writes one angle a sample
            consts = joint_plant.constants(model, 0.0)
            volts = np.ones(-(-nsteps // per))
            t0 = time.process_time()
            joint_plant.rollout(consts, volts, per, 0)
            return (time.process_time() - t0) / (volts.size * per)
        data = mujoco.MjData(model)
        data.ctrl[0] = 1.0
        t0 = time.process_time()
        mujoco.mj_step(model, data, nsteps)
        return (time.process_time() - t0) / nsteps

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
        volts = self.armature_voltages(input_codes, codes_per_volt)
        v_arm = np.repeat(volts, per)
        ctrl = np.r_[np.zeros(self.delay_steps), v_arm][: n * per]
        models = [self.build(v) for v in values]
        torques = self.offset_torques_nm(values)
        if self.engine == "compiled":
            q = self._compiled(models, volts, ctrl, n, per, torques)
        else:
            q = self._mujoco(models, ctrl, n, per, torques)
        return q * p.pot_v_per_rad * codes_per_volt

    def _mujoco(
        self, models: list[mujoco.MjModel], ctrl: np.ndarray, n: int, per: int, torques
    ) -> np.ndarray:
        """Angles (rad, from 0) at every sample, each model stepped by MuJoCo's ``mj_step``
        (the reference: :meth:`_step_with_profile` or :meth:`_rollout`)."""
        if self.position_dependent:
            return self._step_with_profile(models, ctrl, n, per, torques)
        return self._rollout(models, ctrl, n, per, torques)

    def _compiled(
        self,
        models: list[mujoco.MjModel],
        volts: np.ndarray,
        ctrl: np.ndarray,
        n: int,
        per: int,
        torques,
    ) -> np.ndarray:
        """Angles (rad, from 0) at every sample, each model stepped in C on a thread of its
        own (:func:`twin.joint_plant.rollout` releases the GIL; ``mj_step``'s arithmetic
        bit for bit, the levels set from the angle on the profile's grid); a model whose
        rollout ``mj_step`` would have reset is stepped by MuJoCo (:meth:`_mujoco`)."""
        profile = self._profile() if self.position_dependent else None
        if mujoco.__version__ not in _CHECKED:
            self._check(models[0], volts, ctrl, per, torques[0], profile)

        def run(j: int) -> np.ndarray:
            consts = joint_plant.constants(models[j], torques[j])
            got = joint_plant.rollout(consts, volts, per, self.delay_steps, profile)
            return (
                self._mujoco([models[j]], ctrl, n, per, torques[j : j + 1])[0]
                if got is None
                else got
            )

        with ThreadPoolExecutor(max_workers=len(models)) as pool:
            return np.array(list(pool.map(run, range(len(models)))))

    def _check(self, model, volts, ctrl, per: int, torque: float, profile) -> None:
        """The C's first ``CHECK_SAMPLES`` samples of ``model`` against ``mj_step``'s,
        with ``==``: a MuJoCo whose step does other arithmetic is refused (one error naming
        the fix), not trusted; passed, not again for this MuJoCo in the process."""
        k = min(len(volts), CHECK_SAMPLES)
        consts = joint_plant.constants(model, torque)
        got = joint_plant.rollout(consts, volts[:k], per, self.delay_steps, profile)
        levels = model.actuator_biasprm.copy()  # the MuJoCo path sets them near the spot
        ref = self._mujoco([model], ctrl[: k * per], k, per, np.array([torque]))[0]
        model.actuator_biasprm[:] = levels
        if got is None:
            return
        if not np.array_equal(got, ref):
            raise joint_plant.JointPlantBuildError(
                f"twin._joint_plant does not step the one-joint plant as this MuJoCo's "
                f"({mujoco.__version__}) mj_step does: update twin/_joint_plant.c, or set "
                f"{joint_plant.REFERENCE_ENV}=mujoco"
            )
        _CHECKED.add(mujoco.__version__)

    def _profile(self) -> tuple[float, ...]:
        """The static-friction profile as :func:`twin.joint_plant.rollout` takes it."""
        from twin.arm import STATIC_UPDATE_S

        p = self.params
        every = max(1, int(round(STATIC_UPDATE_S / p.physics_dt_s)))
        centre, half, flank, peak = p.static_profile[:4]
        return (self.start_angle_rad, every, centre, half, flank, peak, p.static_v)

    def _rollout(
        self, models: list[mujoco.MjModel], ctrl: np.ndarray, n: int, per: int, torques
    ) -> np.ndarray:
        """Angles (rad, from 0) at every sample: each model stepped from rest on a thread of
        its own (``mj_step`` releases the GIL; a Jacobian's six on two cores finish
        together, where two threads would leave one core idle for the fifth), each model's
        drive-offset torque (``torques``, N·m) as ``qfrc_applied``.

        The drive is piecewise constant (held over the sample interval, set
        ``delay_steps`` after the sample instant), so each model takes ``mj_step`` with
        ``nstep`` between the instants where the drive changes or a sample is taken: the
        same steps as ``mujoco.rollout`` with a control per step, bit for bit, without a
        state written out at every step."""
        steps = n * per
        cuts = sorted(set(range(0, steps, per)) | set(range(self.delay_steps, steps, per)))
        spans = list(zip(cuts, [*cuts[1:], steps], strict=True))

        def run(model_torque: tuple[mujoco.MjModel, float]) -> np.ndarray:
            m, torque = model_torque
            d = mujoco.MjData(m)
            d.qfrc_applied[0] = torque
            q = np.zeros(n)
            for a, b in spans:
                d.ctrl[0] = ctrl[a]
                mujoco.mj_step(m, d, b - a)
                if b % per == 0 and b < steps:
                    q[b // per] = d.qpos[0]
            return q

        with ThreadPoolExecutor(max_workers=len(models)) as pool:
            return np.array(list(pool.map(run, zip(models, torques, strict=True))))

    def _states(
        self, models: list[mujoco.MjModel], state0: np.ndarray, ctrl: np.ndarray, torques
    ) -> np.ndarray:
        """Full-physics states after each step of ``ctrl`` (V) from ``state0`` (one row
        per model): one ``mujoco.rollout`` call, each model's offset torque (``torques``,
        N·m) in ``qfrc_applied``."""
        from mujoco import rollout

        self._data += [mujoco.MjData(models[0]) for _ in range(len(models) - len(self._data))]
        spec = mujoco.mjtState.mjSTATE_CTRL
        control = ctrl.reshape(1, -1, 1)
        if np.any(torques):
            spec = spec | mujoco.mjtState.mjSTATE_QFRC_APPLIED
            control = np.concatenate(
                [
                    np.broadcast_to(control, (len(models), ctrl.size, 1)),
                    np.broadcast_to(np.reshape(torques, (-1, 1, 1)), (len(models), ctrl.size, 1)),
                ],
                axis=2,
            )
        state, _ = rollout.rollout(
            models,
            self._data[: len(models)],
            state0,
            control,
            control_spec=int(spec),
            persistent_pool=False,
        )
        return state

    def _step_with_profile(
        self, models: list[mujoco.MjModel], ctrl: np.ndarray, n: int, per: int, torques
    ) -> np.ndarray:
        """Angles (rad, from 0) at every sample with the static and Coulomb levels scaled
        by the profile's ``level(q) / base`` every ``STATIC_UPDATE_S``, as the twin does
        (``twin.arm.tight_spot_level``, the Coulomb level in proportion).

        In chunks of ``PROFILE_CHUNK_STEPS``: the models outside the profile's reach at
        the chunk's start are rolled out together at their base level (one
        ``mujoco.rollout`` call); a model that met the reach at any update in the chunk
        is stepped through it again from its state at the start, setting the level at
        every update (:meth:`_profile_chunk`): the same steps, bit for bit, as stepping
        the whole record that way."""
        from twin.arm import STATIC_UPDATE_S

        p = self.params
        every = max(1, int(round(STATIC_UPDATE_S / p.physics_dt_s)))
        chunk = every * max(1, PROFILE_CHUNK_STEPS // every)
        steps = n * per
        full = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.zeros((len(models), mujoco.mj_stateSize(models[0], full)))
        base = [m.actuator_biasprm[0, 3:5].copy() for m in models]
        q = np.zeros((len(models), n))
        datas: dict[int, mujoco.MjData] = {}
        for a in range(0, steps, chunk):
            b = min(a + chunk, steps)
            far = [j for j in range(len(models)) if not self._near(state[j, 1])]
            kept = set()
            for j in far:
                models[j].actuator_biasprm[0, 3:5] = base[j]
            if far:
                out = self._states([models[j] for j in far], state[far], ctrl[a:b], torques[far])
            for i, j in enumerate(far):
                if not np.any(self._near(out[i, every - 1 : b - a - 1 : every, 1])):
                    state[j] = out[i, -1]
                    k = np.arange(-(-(a + 1) // per), min(b // per, n - 1) + 1)
                    q[j, k] = out[i, k * per - a - 1, 1]
                    kept.add(j)
            for j in set(range(len(models))) - kept:
                if j not in datas:
                    datas[j] = mujoco.MjData(models[j])
                d = datas[j]
                mujoco.mj_setState(models[j], d, state[j], full)
                d.qfrc_applied[0] = torques[j]
                self._profile_chunk(models[j], d, base[j], ctrl, (a, b), q[j], per)
                mujoco.mj_getState(models[j], d, state[j], full)
        return q

    def _near(self, angle_from_start):
        """Is the joint within the static profile's reach at these angles (rad from the
        start)?"""
        centre, half, flank, _ = self.params.static_profile
        return np.abs(self.start_angle_rad + angle_from_start - centre) < half + flank

    def _profile_chunk(
        self,
        m: mujoco.MjModel,
        d: mujoco.MjData,
        base: np.ndarray,
        ctrl: np.ndarray,
        span: tuple[int, int],
        q: np.ndarray,
        per: int,
    ) -> None:
        """Step ``d`` through steps ``span`` = (a, b) (a on the update grid), setting the
        static and Coulomb levels from the angle at every update; the samples taken in
        the span into ``q`` (rad from the start)."""
        from twin.arm import STATIC_UPDATE_S, tight_spot_level

        p = self.params
        every = max(1, int(round(STATIC_UPDATE_S / p.physics_dt_s)))
        steps = q.size * per
        a0, b0 = span
        first = self.delay_steps + per * max(0, -(-(a0 - self.delay_steps) // per))
        cuts = sorted(set(range(a0, b0, every)) | set(range(first, b0, per)) | {b0})
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            if a % every == 0:
                angle = self.start_angle_rad + float(d.qpos[0])
                near = bool(self._near(float(d.qpos[0])))
                level = tight_spot_level(angle, p.static_v, *p.static_profile) if near else None
                m.actuator_biasprm[0, 3:5] = base * (level / p.static_v if near else 1.0)
            d.ctrl[0] = ctrl[a]
            mujoco.mj_step(m, d, b - a)
            if b % per == 0 and b < steps:
                q[b // per] = d.qpos[0]


def with_values(params: JointParameters, v: GreyboxValues) -> JointParameters:
    """``params`` with the grey-box values in place (static level scaled with Coulomb;
    the drive offset kept where ``v`` has none)."""
    scale = v.coulomb_v / params.coulomb_v if params.coulomb_v > 0 else 0.0
    offset = params.drive_offset_v if v.drive_offset_v is None else v.drive_offset_v
    return replace(
        params,
        drive_offset_v=offset,
        inertia_kg_m2=v.inertia_kg_m2,
        damping_nms_per_rad=v.damping_nms_per_rad,
        inductance_h=v.inductance_h,
        coulomb_v=v.coulomb_v,
        static_v=params.static_v * scale,
        lugre_stiffness=params.lugre_stiffness * scale,
        lugre_damping=params.lugre_damping * math.sqrt(scale),
    )
