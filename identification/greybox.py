"""A friction-aware grey-box estimate of one DC joint (thesis §4.2, §4.7, §5.2).

The thesis linearises the joint (§4.2) and fits ``k/(s(T3 s+1)(T4 s+1))`` to the PRBS
record; the dry friction it linearises away biases that fit (k low on the twin and on
altered plants, and a wrong T3/T4 split on some). Here the joint is fitted as the
physical model it is: the motor's electrics (R, K, L), the gear N, the total inertia J,
viscous damping b, the LuGre dry friction of the MJCF ``dcmotor`` and the analog board's
identification path (gain G_id, clip at the saturations, hold, drive delay), simulated by
:class:`twin.modelling.single_joint.JointPlant` — a single-joint MJCF built with MjSpec from
the joint's parameters, stepped in C (:mod:`twin.joint_plant`: ``mj_step``'s arithmetic for
that model written out, bit for bit; ``TASROBOT_GREYBOX=mujoco`` steps it by ``mj_step``).

Fitted: ``J``, ``b``, ``L`` and the Coulomb level ``F_c`` (armature volts; the static
level and bristle stiffness scale with it), in logarithms, and the drive offset ``V_o``
(armature volts, either sign; it also takes a constant load torque,
docs/decisions.md#greybox-load-offset), by ``scipy.optimize.least_squares``
on the position output error ``y − y_0 − ŷ`` in ADC codes (trust-region reflective, to
its own tolerances: a fit that meets the evaluation bound first fails), the Jacobian from
forward differences, the point's rollout with the first difference beside it and the
rest only for a point the solver keeps. Started from the model's own values (the MJCF's,
``--model``: the grey-box's physical starting point). Known limit: viscous damping and
the Coulomb level trade against each other (both take drive from a moving joint), and a
start well off on both lands in a local minimum (b and F_c far off, complex poles, a
lower fit), each time with failed residual tests, and its fit leaves the start far
behind. So when the tests fail and the fit's own start lies outside its 95 % intervals,
the fit is started again from the black-box model's J, b, L (:func:`start_from_linear`,
eq. 4.2-1 inverted) and the lower cost kept; that second fit ends as soon as it reaches
the first fit's 95 % intervals, where it has found the same fit
(:func:`fit_greybox_restarting`; ``start`` in the JSON;
docs/decisions.md#greybox-speed-floor).
The twin's position-dependent static friction (``twin/arm.py``, addition 3: the static
and Coulomb levels rise around the body's tight spot) is followed: the plant is given the
record's start angle, and its levels are set from the angle every 5 ms as the twin sets
them (:class:`twin.modelling.single_joint.JointPlant`): a PRBS rotation whose drift takes
the joint there (on the R × 1.5 body) gives a record that a plant without the profile
cannot describe from any start, even at the twin's own parameters. :func:`tight_spot`
measures from the record's codes and the MJCF's profile how much of the record was spent
there, and the workflow says so (docs/decisions.md#identification-tight-spot): the
profile is the MJCF's, and an arm whose tight spot differs would bias the fit.
Fixed at the starting model's values: R, K, N (a motor's nameplate; with J, b, L free
they are not separately identifiable from an input–output record: k, T3, T4 fix three
combinations), the pot gain and the board; the drive offset starts at the model's
(``twin.drive_offset``, docs/decisions.md#greybox-drive-offset). A start whose fit breaks
down (an overflow, a singular Jacobian) falls back like one with failed residual tests;
none fitting is a :class:`GreyboxFailure`. Every evaluation is reported to ``on_iteration``
(:class:`GreyboxIteration`: start, number, cost, step) for the progress display.
Intervals: 95 %, symmetric in the logarithm, the wider (key by key) of two: the
Newey–West sandwich :func:`identification.uncertainty.covariance` (Jacobian and residuals:
the noise's share) and the 5-block jackknife
:func:`identification.uncertainty.block_jackknife_covariance` with t(4) (the share of a
model discrepancy that drifts along the record: the quantiser, the sweep of the pose,
which the one-joint plant leaves out); the linear
model they imply, ``k = G_id·pot·N K/(R b + N²K²)`` with the poles of
``(L s + R)(J s + b) + N²K²``, by the delta method. ``noise_uncertainty`` keeps the
sandwich's alone. Evidence: docs/decisions.md#identification-discrepancy.

Decision (why not ``mujoco.sysid``): MuJoCo's grey-box toolbox (``Parameter``,
``build_residual_fn``, ``optimize``, ``calculate_intervals``) rolls out the MJCF with a
recorded ``ctrl`` and compares sensors at the physics rate. The §4.7 record is
board-in-the-loop: DAC codes held for 50 ms, scaled and clipped by the analog board,
delayed by the board's sampling and the twin's drive hold, and a pot sampled once per
interval; and a step of the arm's own MJCF costs several of the one-joint model's
(``docs/measurements/profiles.md`` has the figures). Writing the residual as a custom
rollout of the one-joint model would use little of the toolbox but pull in its extra's
dependencies (plotly, imageio-ffmpeg, jinja2, …), so this module is least squares over
MjSpec-built copies, with the same covariance formula (``s²(JᵀJ)⁻¹`` on white residuals;
:mod:`identification.uncertainty`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import scipy.optimize
import scipy.stats

from identification import dc_motor
from identification import uncertainty as unc
from identification.record_file import ExperimentRecord
from identification.validate import fit_percent
from records import Record
from twin.labmaster import CODES_PER_VOLT
from twin.modelling.joint_parameters import DC_JOINTS, JointParameters, static_level_v
from twin.modelling.single_joint import GreyboxValues, JointPlant, with_values

__all__ = [
    "GreyboxFailure",
    "GreyboxIteration",
    "GreyboxResult",
    "GreyboxUnconverged",
    "MAX_EVALUATIONS",
    "PARAMETER_NAMES",
    "fit_greybox",
    "fit_greybox_restarting",
    "fit_greybox_from_blackbox",
    "grey_values",
    "physical_linear",
    "start_from_linear",
    "tight_spot",
    "TightSpot",
]

#: The fitted parameters, in the order of the parameter vector: the first four in
#: logarithms, the drive offset (V, either sign) as it is.
PARAMETER_NAMES = (
    "inertia_kg_m2",
    "damping_nms_per_rad",
    "inductance_h",
    "coulomb_v",
    "drive_offset_v",
)
LOG_PARAMETERS = 4
MIN_SAMPLES = 64
#: How the grey-box plant gets its drive offset (docs/decisions.md#greybox-load-offset).
DRIVE_OFFSET_SOURCE = "fitted, from the model's value"
INTERVAL_METHOD = (
    f"wider of the Newey-West sandwich and a {unc.JACKKNIFE_BLOCKS}-block jackknife "
    f"(t, {unc.JACKKNIFE_BLOCKS - 1} dof) of the residual"
)


def values_of(phi: np.ndarray) -> GreyboxValues:
    """The values of a parameter vector ``(ln J, ln b, ln L, ln F_c, V_o)``."""
    return GreyboxValues(*(float(v) for v in np.exp(phi[:LOG_PARAMETERS])), float(phi[-1]))


def vector_of(v: GreyboxValues, offset_v: float = 0.0) -> np.ndarray:
    """The parameter vector of values ``v`` (:func:`values_of` inverted; ``offset_v``, V,
    where ``v`` has no drive offset)."""
    logs = np.log([v.inertia_kg_m2, v.damping_nms_per_rad, v.inductance_h, v.coulomb_v])
    return np.r_[logs, float(offset_v if v.drive_offset_v is None else v.drive_offset_v)]


def grey_values(p: JointParameters) -> GreyboxValues:
    """The fitted parameters' values held in ``p``."""
    return GreyboxValues(
        p.inertia_kg_m2, p.damping_nms_per_rad, p.inductance_h, p.coulomb_v, p.drive_offset_v
    )


def linear_form(p: JointParameters) -> dc_motor.LinearForm:
    """Eq. 4.2-1's linear model of the physical parameters in ``p``
    (:func:`identification.dc_motor.forward`, pot V per DAC V)."""
    motor = dc_motor.DCMotor(
        p.resistance_ohm,
        p.inductance_h,
        p.motor_constant_nm_per_a,
        p.gear,
        p.inertia_kg_m2,
        p.damping_nms_per_rad,
    )
    return dc_motor.forward(motor, p.identification_gain * p.pot_v_per_rad)


def physical_linear(p: JointParameters) -> tuple[float, float | None, float | None]:
    """``(k, T3, T4)`` of the physical parameters' linear model, eq. 4.2-1
    (:func:`identification.dc_motor.forward`; T3 ≤ T4 s, None if complex; k pot V/s per
    DAC V)."""
    form = linear_form(p)
    return form.k, form.T3, form.T4


def start_from_linear(p: JointParameters, k: float, t3: float, t4: float) -> GreyboxValues | None:
    """J, b, L that give the linear model ``(k, T3, T4)`` with ``p``'s R, K, N (F_c kept):
    eq. 4.2-1 inverted (:func:`identification.dc_motor.given_motor`).

    Parameters
    ----------
    p : JointParameters
        The joint's parameters (R, K, N, the gains and the Coulomb level are used).
    k : float
        Pot V/s per DAC V.
    t3, t4 : float
        The time constants (s).

    Returns
    -------
    GreyboxValues or None
        The start values, or None when the numbers admit no positive solution.
    """
    motor = dc_motor.given_motor(
        k,
        t3,
        t4,
        resistance_ohm=p.resistance_ohm,
        motor_constant_nm_per_a=p.motor_constant_nm_per_a,
        gear=p.gear,
        gain=p.identification_gain * p.pot_v_per_rad,
    )
    if motor is None:
        return None
    return replace(
        grey_values(p),
        inertia_kg_m2=motor.inertia_kg_m2,
        damping_nms_per_rad=motor.damping_nms_per_rad,
        inductance_h=motor.inductance_h,
        coulomb_v=max(p.coulomb_v, 1e-3),
    )


#: Share of the samples above which a record "enters the tight spot" (a warning).
TIGHT_SPOT_SHARE = 0.01


@dataclass(frozen=True)
class TightSpot:
    """Where the record took the joint against the model's position-dependent static
    friction (``twin/arm.py``'s addition 3), which the one-joint plant leaves out: the
    share of samples where the static level is raised by more than a tenth of its rise,
    the angles visited and the highest static level met (armature volts)."""

    share: float
    lo_rad: float
    hi_rad: float
    base_v: float
    highest_v: float

    @property
    def entered(self) -> bool:
        return self.share > TIGHT_SPOT_SHARE


def _record_angles(record: ExperimentRecord, params: JointParameters) -> np.ndarray | None:
    """The joint's angle at every sample: the start pose plus the pot codes (None without
    a start pose)."""
    i = DC_JOINTS.index(params.joint)
    if len(params.joint_angles_rad) <= i:
        return None
    y = record.output_codes.astype(float)
    return params.joint_angles_rad[i] + (y - y[0]) / (CODES_PER_VOLT * params.pot_v_per_rad)


def tight_spot(record: ExperimentRecord, params: JointParameters) -> TightSpot | None:
    """The record's angles (start pose plus the pot codes) against the static profile of
    ``params``; None without a start pose or a profile."""
    q = _record_angles(record, params)
    if q is None or len(params.static_profile) < 4:
        return None
    level = static_level_v(params, q)
    rise = params.static_profile[3] - params.static_v
    raised = level > params.static_v + 0.1 * rise if rise > 0 else np.zeros(q.shape, bool)
    return TightSpot(
        float(np.mean(raised)),
        float(q.min()),
        float(q.max()),
        params.static_v,
        float(level.max()),
    )


@dataclass(frozen=True)
class ImpliedLinear(Record):
    """The linear model k/(s(T3 s + 1)(T4 s + 1)) a grey-box fit implies."""

    k: float
    T3: float | None
    T4: float | None


@dataclass(frozen=True)
class GreyboxResult(Record):
    """The fitted physical parameters, their intervals and the linear model they imply."""

    parameters: dict[str, unc.Interval]
    #: The fit's start (its drive offset too).
    start: GreyboxValues
    fitted: JointParameters
    linear_k: float
    linear_T3: float | None
    linear_T4: float | None
    linear_uncertainty: unc.ModelUncertainty | None
    fit_percent: float
    residuals: unc.ResidualAnalysis
    simulated: np.ndarray
    evaluations: int
    wall_s: float
    #: Rollouts of the one-joint plant the fit took (points and forward differences; of
    #: both starts' fits when it was fitted again).
    rollouts: int = 0
    cost: float = float("nan")
    start_name: str = "given"
    #: The sandwich's intervals alone (noise only; ``linear_uncertainty`` also holds the
    #: jackknife's, which is what the table and ``uncertainty`` report).
    noise_uncertainty: unc.ModelUncertainty | None = None
    tight_spot: TightSpot | None = None
    #: The drive offset of the plant (V at the armature, ``twin.drive_offset``): fitted,
    #: from the model's value (``--model`` or the record's twin parameters); it also
    #: takes any constant load torque (docs/decisions.md#greybox-load-offset).
    drive_offset_v: float = 0.0
    drive_offset_source: str = DRIVE_OFFSET_SOURCE
    #: The covariances of the parameter vector (ln J, ln b, ln L, ln F_c, V_o) with
    #: their degrees of freedom: the sandwich's and the jackknife's.
    covariances: tuple = ()

    @property
    def residuals_white(self) -> bool:
        return self.residuals.autocorrelation_ok and self.residuals.cross_correlation_ok

    @property
    def parameter_values(self) -> dict[str, dict]:
        """Each physical parameter's value and 95 % interval."""
        return {name: iv.to_dict(omit=("std",)) for name, iv in self.parameters.items()}

    @property
    def drive_offset(self) -> dict:
        """The plant's drive offset (V) and how it was set (fitted from the model's)."""
        return {"value_v": self.drive_offset_v, "fitted": True, "source": self.drive_offset_source}

    @property
    def interval_method(self) -> str:
        return INTERVAL_METHOD

    @property
    def linear(self) -> ImpliedLinear:
        return ImpliedLinear(self.linear_k, self.linear_T3, self.linear_T4)

    #: JSON: the ``greybox`` block of ``tasrobot identify --json``.
    json_omit = ("parameters", "start", "fitted", "linear_k", "linear_T3", "linear_T4",
                 "linear_uncertainty", "residuals", "simulated", "evaluations", "wall_s",
                 "rollouts", "cost", "start_name", "noise_uncertainty", "tight_spot",
                 "drive_offset_v", "drive_offset_source", "covariances")  # fmt: skip
    json_from = {"parameters": "parameter_values", "linear": "linear", "start": "start_name",
                 "uncertainty": "linear_uncertainty",
                 "uncertainty_noise_only": "noise_uncertainty",
                 "interval_method": "interval_method", "tight_spot": "tight_spot",
                 "drive_offset": "drive_offset"}  # fmt: skip
    json_order = ("parameters", "linear", "fit_percent", "start", "uncertainty",
                  "uncertainty_noise_only", "interval_method", "tight_spot",
                  "drive_offset")  # fmt: skip


@dataclass(frozen=True)
class GreyboxIteration:
    """One evaluation of the grey-box fit, as the progress display shows it: which start,
    the evaluation's number, its cost (half the sum of squared residuals, ADC codes²) and
    the step from the previous evaluation (the norm of the change in ln(parameters))."""

    start: str
    evaluation: int
    max_evaluations: int
    cost: float
    step: float


#: ``on_iteration(GreyboxIteration)``: called after every evaluation of the fit.
IterationCallback = Callable[[GreyboxIteration], None]


#: The bound on a fit's evaluations: a safety net that converged fits stay well inside
#: (docs/decisions.md#greybox-speed-floor); a fit that meets it fails.
MAX_EVALUATIONS = 40


class GreyboxUnconverged(RuntimeError):
    """The fit met its evaluation bound before the solver's tolerances."""


class _Met(Exception):
    """A fit reached the point where its caller's ``stop_inside`` holds, after
    ``rollouts`` rollouts."""

    def __init__(self, rollouts: int = 0):
        super().__init__(rollouts)
        self.rollouts = rollouts


class _Problem:
    """The least-squares problem: the point's rollout gives ``fun``, with the first forward
    difference on the second core beside it; ``jac`` rolls out the rest (each parameter
    set is stepped on its own, so the order changes no bit). A trial point the solver
    rejects costs no Jacobian. The last few points are kept, as the solver asks for the
    residuals and the Jacobian of a point at different times."""

    STEP = 3e-3  # forward-difference step in ln(parameter)
    KEEP = 16  # more than a fit keeps in play: its last point is never rolled out twice
    BESIDE = 1  # forward differences rolled out with the point (the second core's share)

    def __init__(
        self,
        plant: JointPlant,
        record: ExperimentRecord,
        *,
        increments: bool,
        report: Callable[[float, float], None] | None = None,
        stop: Callable[[np.ndarray], bool] | None = None,
    ):
        self.plant = plant
        self.stop = stop
        self.increments = increments
        self.x = record.input_codes
        self.y = record.output_codes.astype(float) - float(record.output_codes[0])
        self.dt = record.sample_interval_s
        #: Per point: its simulated outputs (as compared) and raw codes, then the
        #: simulated outputs of each forward difference rolled out so far.
        self.cache: dict[bytes, tuple[np.ndarray, np.ndarray, dict[int, np.ndarray]]] = {}
        self.evaluations = 0
        self.rollouts = 0
        self.report = report
        self._last: np.ndarray | None = None

    def _simulate(self, sets: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Compared outputs (increments or codes) and raw codes, one row per set."""
        raw = self.plant.simulate(
            [values_of(s) for s in sets],
            self.x,
            sample_interval_s=self.dt,
            codes_per_volt=CODES_PER_VOLT,
        )
        self.rollouts += len(sets)
        return (np.diff(raw, axis=1) if self.increments else raw), raw

    def _target(self) -> np.ndarray:
        return np.diff(self.y) if self.increments else self.y

    def _point(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[int, np.ndarray]]:
        key = phi.tobytes()
        if key not in self.cache:
            beside = range(min(self.BESIDE, phi.size))
            sim, raw = self._simulate(
                [phi] + [phi + self.STEP * np.eye(phi.size)[i] for i in beside]
            )
            self.evaluations += 1
            res = self._target() - sim[0]
            if not np.all(np.isfinite(res)):
                raise FloatingPointError("the plant's simulation is not finite at this point")
            if len(self.cache) >= self.KEEP:
                self.cache.pop(next(iter(self.cache)))
            self.cache[key] = (sim[0], raw[0], {i: sim[1 + i] for i in beside})
            self._progress(phi, res)
            if self.stop is not None and self.stop(phi):
                raise _Met(self.rollouts)
        return self.cache[key]

    def _progress(self, phi: np.ndarray, res: np.ndarray) -> None:
        step = 0.0 if self._last is None else float(np.linalg.norm(phi - self._last))
        self._last = phi.copy()
        if self.report is not None:
            self.report(0.5 * float(res @ res), step)

    def fun(self, phi: np.ndarray) -> np.ndarray:
        return self._target() - self._point(phi)[0]

    def jac(self, phi: np.ndarray) -> np.ndarray:
        sim0, _, diffs = self._point(phi)
        need = [i for i in range(phi.size) if i not in diffs]
        if need:
            sim, _ = self._simulate([phi + self.STEP * np.eye(phi.size)[i] for i in need])
            diffs.update(zip(need, sim, strict=True))
        return -(np.array([diffs[i] for i in range(phi.size)]) - sim0).T / self.STEP

    def simulated(self, phi: np.ndarray) -> np.ndarray:
        """The simulated pot codes (from 0) at ``phi``."""
        return self._point(phi)[1]


def _linear_uncertainty(
    fitted: JointParameters,
    phi: np.ndarray,
    cov_phi: np.ndarray,
    n: int,
    base: JointParameters,
    dof: int | None = None,
) -> unc.ModelUncertainty | None:
    """Delta method from the covariance of ln(parameters) to (k, ln T3, ln T4)."""
    k, t3, t4 = physical_linear(fitted)
    if t3 is None:
        return None

    def g(p: np.ndarray) -> np.ndarray:
        kk, a, b = physical_linear(with_values(base, values_of(p)))
        if a is None:
            return np.array([kk, np.nan, np.nan])
        return np.array([kk, np.log(a), np.log(b)])

    grad = np.column_stack(
        [(g(phi + 1e-6 * e) - g(phi - 1e-6 * e)) / 2e-6 for e in np.eye(phi.size)]
    )
    if not np.all(np.isfinite(grad)):
        return None
    return unc.model_uncertainty(k, t3, t4, grad @ cov_phi @ grad.T, n, dof=dof)


#: How close (rad) the record must come to the static profile's reach for the grey-box
#: plant to follow the profile; further away the base level is exact and the native
#: rollout (bit for bit the same trajectory) is cheaper.
PROFILE_MARGIN_RAD = 0.1


def _start_angle(record: ExperimentRecord, params: JointParameters) -> float | None:
    """The joint's angle at the record's start when the record comes within
    ``PROFILE_MARGIN_RAD`` of the static profile's reach, else None (no profile needed)."""
    q = _record_angles(record, params)
    if q is None or len(params.static_profile) < 4:
        return None
    centre, half, flank, _ = params.static_profile
    if float(np.min(np.abs(q - centre))) > half + flank + PROFILE_MARGIN_RAD:
        return None
    return float(q[0])


def fit_greybox(
    record: ExperimentRecord,
    start: JointParameters,
    *,
    start_values: GreyboxValues | None = None,
    max_evaluations: int = MAX_EVALUATIONS,
    increments: bool = False,
    on_iteration: IterationCallback | None = None,
    start_name: str = "given",
    stop_inside: Callable[[np.ndarray], bool] | None = None,
) -> GreyboxResult:
    """Fit the grey-box model to ``record`` from the physical parameters ``start``, to the
    solver's tolerances (docs/decisions.md#greybox-speed-floor).

    ``start`` supplies the fixed parameters (R, K, N, pot gain, board, drive offset) and,
    unless ``start_values`` is given, the starting J, b, L, F_c. ``on_iteration`` is
    called after every evaluation (:class:`GreyboxIteration`, named ``start_name``).
    ``stop_inside(phi)``: a point where it holds ends the fit (:class:`_Met`). A fit
    that meets ``max_evaluations`` before its tolerances raises
    :class:`GreyboxUnconverged`.
    """
    if record.samples < MIN_SAMPLES:
        raise ValueError(
            f"the record has {record.samples} samples; the grey-box needs at least {MIN_SAMPLES}"
        )
    if start.joint != record.joint:
        raise ValueError(f"the model's parameters are for {start.joint!r}, not {record.joint!r}")
    t0 = time.perf_counter()
    plant = JointPlant(
        replace(start, coulomb_v=max(start.coulomb_v, 1e-3)),
        start_angle_rad=_start_angle(record, start),
    )
    v0 = start_values if start_values is not None else plant.start_values()
    phi0 = vector_of(v0, plant.params.drive_offset_v)
    report = _reporter(on_iteration, start_name, max_evaluations)
    prob = _Problem(plant, record, increments=increments, report=report, stop=stop_inside)
    sol = _solve(prob, phi0, max_evaluations)
    res, jac = prob.fun(sol.x), prob.jac(sol.x)
    cov = unc.covariance(jac, res)
    cov_jk = unc.block_jackknife_covariance(jac, res)
    dof_jk = unc.JACKKNIFE_BLOCKS - 1
    params = _parameter_intervals(sol.x, cov, cov_jk, res.size, dof_jk)
    fitted = with_values(plant.params, values_of(sol.x))
    noise = _linear_uncertainty(fitted, sol.x, cov, res.size, plant.params)
    drift = _linear_uncertainty(fitted, sol.x, cov_jk, res.size, plant.params, dof=dof_jk)
    k, t3, t4 = physical_linear(fitted)
    y = record.output_codes.astype(float)
    sim = prob.simulated(sol.x)
    return GreyboxResult(
        parameters=params,
        start=replace(v0, drive_offset_v=float(phi0[-1])),
        fitted=fitted,
        linear_k=k,
        linear_T3=t3,
        linear_T4=t4,
        linear_uncertainty=None if noise is None or drift is None else unc.wider(noise, drift),
        fit_percent=fit_percent(y, sim + y[0]),
        residuals=unc.residual_analysis(res, record.input_codes[: res.size].astype(float)),
        simulated=sim + y[0],
        evaluations=prob.evaluations,
        rollouts=prob.rollouts,
        wall_s=time.perf_counter() - t0,
        cost=float(sol.cost),
        start_name=start_name,
        noise_uncertainty=noise,
        tight_spot=tight_spot(record, plant.params),
        drive_offset_v=fitted.drive_offset_v,
        covariances=((cov, res.size - sol.x.size), (cov_jk, dof_jk)),
    )


def _solve(prob: _Problem, phi0: np.ndarray, max_evaluations: int):
    """Trust-region reflective least squares from ``phi0`` to the solver's tolerances
    (``scipy.optimize.OptimizeResult``); :class:`GreyboxUnconverged` at the bound."""
    sol = scipy.optimize.least_squares(
        prob.fun, phi0, jac=prob.jac, method="trf", max_nfev=max_evaluations, x_scale=1.0
    )
    if sol.status == 0:
        raise GreyboxUnconverged(f"no convergence in {max_evaluations} evaluations")
    return sol


def _reporter(
    on_iteration: IterationCallback | None, start_name: str, max_evaluations: int
) -> Callable[[float, float], None] | None:
    """``report(cost, step)`` for :class:`_Problem` that numbers the evaluations and
    hands each to ``on_iteration`` (None without one)."""
    if on_iteration is None:
        return None
    count = [0]

    def report(cost: float, step: float) -> None:
        count[0] += 1
        on_iteration(GreyboxIteration(start_name, count[0], max_evaluations, cost, step))

    return report


def _parameter_intervals(
    phi: np.ndarray, cov: np.ndarray, cov_jk: np.ndarray, n: int, dof_jk: int
) -> dict[str, unc.Interval]:
    """95 % intervals of the physical parameters, symmetric in ln: the wider of the
    sandwich's (t, n − p dof) and the jackknife's (t, ``dof_jk``)."""
    out = {}
    t_nw = float(scipy.stats.t.ppf(0.975, max(n - phi.size, 1)))
    t_jk = float(scipy.stats.t.ppf(0.975, dof_jk))
    sd_nw = np.sqrt(np.maximum(np.diag(cov), 0.0))
    sd_jk = np.sqrt(np.maximum(np.diag(cov_jk), 0.0))
    for i, name in enumerate(PARAMETER_NAMES):
        half = max(t_nw * sd_nw[i], t_jk * sd_jk[i])
        sd = max(sd_nw[i], sd_jk[i])
        if i >= LOG_PARAMETERS:  # the drive offset, fitted as it is
            v = float(phi[i])
            out[name] = unc.Interval(v, float(sd), (v - half, v + half))
            continue
        v = float(np.exp(phi[i]))
        with np.errstate(over="ignore"):  # a parameter the record does not fix: (0, inf)
            ci = (v * float(np.exp(-half)), v * float(np.exp(half)))
        out[name] = unc.Interval(v, float(v * sd), ci)
    return out


class GreyboxFailure(ValueError):
    """The grey-box fit gave no result from any start (one line: each start's reason)."""


#: What a fit from an unlucky start can raise: its simulation or its covariance breaks
#: down (a parameter driven to an overflow, a singular Jacobian), or it meets its
#: evaluation bound unconverged.
_FIT_FAILURES = (ArithmeticError, np.linalg.LinAlgError, GreyboxUnconverged)


def _attempt(record, start, start_values, name, on_iteration, stop_inside=None):
    """:func:`fit_greybox` from one start: the result, the :class:`_Met` when it reached
    ``stop_inside``, or the reason it failed."""
    try:
        return fit_greybox(
            record,
            start,
            start_values=start_values,
            on_iteration=on_iteration,
            start_name=name,
            stop_inside=stop_inside,
        )
    except _Met as met:
        return met
    except _FIT_FAILURES as exc:
        return f"{name} start: {type(exc).__name__}: {exc}"


def _start_inside(fit: GreyboxResult) -> bool:
    """Does ``fit``'s own start lie within its 95 % interval of every parameter (the fit
    moved from its start by less than the record resolves)?"""
    return _inside(fit)(vector_of(fit.start))


def _inside(fit: GreyboxResult) -> Callable[[np.ndarray], bool]:
    """Does a parameter vector lie within ``fit``'s 95 % interval of every parameter?"""

    def inside(phi: np.ndarray) -> bool:
        values = values_of(phi)
        return all(fit.parameters[name].contains(getattr(values, name)) for name in PARAMETER_NAMES)

    return inside


def fit_greybox_restarting(
    record: ExperimentRecord,
    start: JointParameters,
    *,
    start_values: GreyboxValues | None,
    on_iteration: IterationCallback | None = None,
    model_first: bool = True,
) -> GreyboxResult:
    """:func:`fit_greybox` from the model's own values (``start``) and, when its residual
    tests fail with its own start outside its 95 % intervals, or the fit fails, again
    from ``start_values`` (the black-box's J, b, L), keeping the lower cost; the second
    fit ends as soon as it evaluates a point within the first fit's 95 % intervals (it
    has found the same fit: the first is kept).

    Evidence: a start well off lands in a local minimum, each time with failed residual
    tests, and never with passed ones, and far from its start (module docstring); a fit
    that stays within its intervals of its start has not left it for another valley, and
    fits from the two starts that converge to the same minimum agree far inside its
    intervals (docs/decisions.md#greybox-speed-floor).

    Parameters
    ----------
    record : ExperimentRecord
        The experiment.
    start : JointParameters
        The model's joint parameters (the fixed ones, and the model's start).
    start_values : GreyboxValues or None
        The other start; None to fit from ``start`` alone.
    on_iteration : callable, optional
        Called with a :class:`GreyboxIteration` after every evaluation of either fit.
    model_first : bool
        False: ``start_values`` first (a start the user gave), the model's second.

    Returns
    -------
    GreyboxResult
        The kept fit (``start_name`` says which start; ``wall_s`` both).

    Raises
    ------
    GreyboxFailure
        When no start gives a fit (a ValueError: one line naming each start's failure).
    """
    t0 = time.perf_counter()
    starts = [("model", None)]
    if start_values is not None:
        given = ("black-box" if model_first else "given", start_values)
        starts = [starts[0], given] if model_first else [given, starts[0]]
    first = _attempt(record, start, starts[0][1], starts[0][0], on_iteration)
    settled = not isinstance(first, str) and (first.residuals_white or _start_inside(first))
    if len(starts) == 1 or settled:
        if isinstance(first, str):
            raise GreyboxFailure(f"the grey-box fit failed ({first})")
        return first
    near = None if isinstance(first, str) else _inside(first)
    second = _attempt(record, start, starts[1][1], starts[1][0], on_iteration, near)
    fits = [f for f in (first, second) if not isinstance(f, (str, _Met))]
    if not fits:
        raise GreyboxFailure(f"the grey-box fit failed from both starts ({first}; {second})")
    best = min(fits, key=lambda g: g.cost)
    rollouts = sum(f.rollouts for f in (first, second) if not isinstance(f, str))
    return replace(best, wall_s=time.perf_counter() - t0, rollouts=rollouts)


def fit_greybox_from_blackbox(
    record: ExperimentRecord,
    model_parameters: dict | None,
    start: GreyboxValues | None,
    *,
    k: float,
    t3: float | None,
    t4: float | None,
    on_iteration: IterationCallback | None = None,
) -> GreyboxResult:
    """The grey-box fit from the model's own values and, when its residual tests fail and
    it left its start behind, from the black-box model's J, b, L, the better kept
    (:func:`fit_greybox_restarting`); a start the caller gives is fitted first, the
    model's second.

    Parameters
    ----------
    record : ExperimentRecord
        The experiment.
    model_parameters : dict or None
        The model's joint parameters (:meth:`JointParameters.to_dict`); None for the
        record's own ``twin_parameters``.
    start : GreyboxValues or None
        Start values; None to start from the black-box model (:func:`start_from_linear`).
    k : float
        The black-box velocity constant (pot V/s per DAC V).
    t3, t4 : float or None
        Its time constants (s); None when its poles are complex (then the model's own
        values are the start).
    on_iteration : callable, optional
        Called with a :class:`GreyboxIteration` after every evaluation.

    Returns
    -------
    GreyboxResult
        The kept fit.
    """
    params = JointParameters.from_dict(model_parameters or record.twin_parameters)
    given = start is not None
    if start is None and t3 is not None:
        start = start_from_linear(params, k, t3, t4)
    return fit_greybox_restarting(
        record, params, start_values=start, on_iteration=on_iteration, model_first=not given
    )
