"""The thesis's own estimator on the twin: does it behave as §4.7 reports? (§4.5-4.7, App. C).

For each DC joint, the §4.7 identification at the thesis's settings
(:func:`identification.experiment.thesis_settings`: 0.5 V, 0.05 / 0.05 / 0.02 s,
4095 / 3133 / 1426 samples, the 1843-code output limit) on a twin of the given MJCF, then
SYSID3's recursive least squares (θ0 = 0, P0 = 100·I) and the two refinements of its
estimate: §4.7's steepest descent on the output error (:func:`steepest_descent`) and the
output-error optimum (:func:`identification.estimation.estimate`). What §4.7 reports, and
what is measured here:

* the RLS model converts by Appendix C into eq. 5.1-1's form with real T3, T4: its two
  poles other than the integrator are real and positive. Measured: the pole class
  (``convertible`` / ``negative real``, which Appendix C cannot convert / ``complex``,
  which case 4 converts but to no real T3, T4) and the *pole defect*, how far the worst
  pole is from a convertible one (−Re p of a negative real pole, |Im p| of a complex
  pair; 0 when it converts);
* the steepest-descent refinement "differ[s] only by about 2 %" from the estimate, with
  "no significant improvement in the degree of match": its norm change of θ (%) and,
  where both models convert, the largest change of k, T3, T4 (eq. 5.1-1, %), with the fit
  before and after; beside it the shift to the output-error optimum, which is what the
  project's identification reports (docs/thesis-errata.md#refinement-shift: the two
  differ by an order of magnitude and more, because the problem is ill-conditioned);
* P's final diagonal lies "in the order of 10⁻⁹ to 10⁻⁵": the decades by which its
  largest and smallest elements lie outside that range (0 inside; ≤ 1 is "within a
  decade");
* the record runs to the thesis's sample count, or stops at the output limit, the reason
  the thesis gives for the elbow ("terminated for tendency to exceed its limits").

Each becomes a :class:`calibration.figure.Figure` with the thesis's value, the twin's
and a band (:func:`figures`). Weights (:data:`WEIGHTS`): all 0, reported only. Decision
and evidence (docs/thesis-errata.md#rls-quantisation): the RLS pole and P's size are set
by the ADC's ±½-code quantisation and the PRBS, not by the parameters the calibration
fits — the thesis's own eqs 4.7-1..3 taken as the plant and sampled by the 12-bit ADC
give the body and elbow a negative real pole too (:func:`thesis_model_record`), and no
plausible scaling of the twin's friction moves the body's off the negative axis; a weight
would pull the fit towards figures no plausible friction reaches.

:func:`thesis_model_record` is the investigation's reference plant: eqs 4.7-1..3 (the
integrator made exact) driven by the same PRBS, with optional ADC quantisation, an
equation-error (drive-torque) noise and a constant drive offset, stopped at the same
output limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import scipy.signal

import thesis
from calibration.figure import Figure, Weights
from calibration.measured import identification_record
from identification import arx, d2c, validate
from identification.estimation import estimate
from identification.experiment import DEFAULT_OUTPUT_LIMIT_CODE
from identification.prbs import PERIOD, prbs_codes
from records import Record
from twin.labmaster import CODES_PER_VOLT

__all__ = [
    "WEIGHTS",
    "POLE_CLASSES",
    "EstimatorCheck",
    "SyntheticRecord",
    "pole_class",
    "check_record",
    "thesis_model_record",
    "measure_checks",
    "figures",
    "measure_figures",
    "record_figures",
]


#: Weight of each kind of figure in the one objective (all reported only: module docstring).
WEIGHTS = Weights(pole=0.0, refinement=0.0, p_diag=0.0, samples=0.0)
POLE_CLASSES = ("convertible", "negative real", "complex")
#: Band of the pole defect: a pole 0.01 below zero (or 0.01 off the real axis) is 1.
POLE_SCALE = 0.01
#: "A few per cent": the refinement's shift passes up to 2 % + 3 %.
SHIFT_SCALE_PCT = 3.0
_REAL_TOL = 1e-9
#: Steepest descent (§4.7's refinement): iterations and the gradient's difference step.
SD_ITERATIONS = 100
SD_DELTA = 1e-7


def pole_class(model: arx.ArxModel) -> tuple[str, float, np.ndarray]:
    """(class, defect, the two poles besides the one nearest z = 1) of an ARX(3,3,1) model."""
    poles = np.roots(np.concatenate([[1.0], -np.asarray(model.a, dtype=float)]))
    rest = np.delete(poles, int(np.argmin(np.abs(poles - 1.0))))
    imag = np.abs(rest.imag)
    if np.any(imag > _REAL_TOL * np.maximum(np.abs(rest), 1e-300)):
        return "complex", float(imag.max()), rest
    low = float(rest.real.min())
    if low <= 0.0:
        return "negative real", -low, rest
    return "convertible", 0.0, rest


class SteepestDescent(NamedTuple):
    """§4.7's refinement as the thesis ran it: steepest descent on the output error."""

    model: arx.ArxModel
    iterations: int
    cost_ratio: float
    theta_shift_pct: float
    theta_max_shift_pct: float
    fit_before_percent: float
    fit_after_percent: float


class _OutputCost:
    """Σ(y − ŷ)² of an ARX(3,3,1) θ on one record: the sum of squares of
    :func:`identification.validate.output_error` (its simulation, element for element, and
    the same dot product), a non-finite sum counted as ∞; called under
    ``np.errstate(all="ignore")`` (a trial model may be unstable). The descent evaluates
    it thousands of times, so it goes straight to the filter
    (docs/decisions.md#output-error-cost)."""

    def __init__(self, x: np.ndarray, y: np.ndarray) -> None:
        n = self.n = 3
        if x.size <= n:
            raise ValueError(f"too few samples: {x.size} given, more than {n} needed")
        # The record's first samples newest first, as record_state reads them, read once.
        self.xr, self.yr = x[n - 1 :: -1].tolist(), y[n - 1 :: -1].tolist()
        self.x, self.y = x[n:], y[n:]
        self.err = np.zeros_like(y)

    def __call__(self, theta: np.ndarray) -> float:
        b1, b2, b3, a1, a2, a3 = theta.tolist()
        b, a = [0.0, b1, b2, b3], [1.0, -a1, -a2, -a3]
        zi = validate.state_from_floats(b, a, self.xr, self.yr)
        sim, _ = validate.filter_floats(np.array(b), np.array(a), self.x, zi)
        np.subtract(self.y, sim, out=self.err[self.n :])
        cost = float(self.err.dot(self.err))
        return cost if math.isfinite(cost) else math.inf


def steepest_descent(
    model: arx.ArxModel, x: np.ndarray, y: np.ndarray, *, iterations: int = SD_ITERATIONS
) -> SteepestDescent:
    """Steepest descent on Σ(y − ŷ)² from ``model`` (§4.7: "a steepest-descent method using
    the least squares estimates as the starting point").

    The thesis gives no step rule or iteration count. Here: the gradient by central
    differences (δ = 1e-7 on each θ_i), a first step of 0.1 % of ‖θ‖ along −∇, halved
    until the cost falls (backtracking), ``iterations`` steps or until no step helps.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    cost_of = _OutputCost(x, y)
    theta0 = np.asarray(model.theta, dtype=float)
    theta = theta0.copy()
    with np.errstate(all="ignore"):
        cost0 = cost_of(theta)
        theta, cost, done = _descend(theta, cost0, cost_of, iterations)
    refined = arx.ArxModel(b=theta[:3], a=theta[3:], dt=model.dt)
    change = theta - theta0
    return SteepestDescent(
        model=refined,
        iterations=done,
        cost_ratio=cost / cost0 if cost0 > 0 else 1.0,
        theta_shift_pct=float(100 * np.linalg.norm(change) / np.linalg.norm(theta0)),
        theta_max_shift_pct=float(100 * np.max(np.abs(change / theta0))),
        fit_before_percent=validate.fit_percent(y, validate.simulate(model, x, y)),
        fit_after_percent=validate.fit_percent(y, validate.simulate(refined, x, y)),
    )


def _descend(
    theta: np.ndarray, cost: float, cost_of: _OutputCost, iterations: int
) -> tuple[np.ndarray, float, int]:
    """Up to ``iterations`` steps from θ: (θ, its cost, the steps taken)."""
    done = 0
    while done < iterations:
        grad = np.array(
            [
                (cost_of(theta + h) - cost_of(theta - h)) / (2 * SD_DELTA)
                for h in np.eye(theta.size) * SD_DELTA
            ]
        )
        theta, cost, moved = _line_search(theta, grad, cost, cost_of)
        if not moved:
            break
        done += 1
    return theta, cost, done


def _line_search(
    theta: np.ndarray, grad: np.ndarray, cost: float, cost_of: _OutputCost
) -> tuple[np.ndarray, float, bool]:
    """One backtracking step along −grad: (θ, cost, whether it moved)."""
    norm = float(np.linalg.norm(grad))
    if not (math.isfinite(norm) and norm > 0):
        return theta, cost, False
    t = 1e-3 * float(np.linalg.norm(theta)) / norm
    while t > 1e-20:
        trial = theta - t * grad
        c = cost_of(trial)
        if c < cost:
            return trial, c, True
        t *= 0.5
    return theta, cost, False


def _appendix_c_form(model: arx.ArxModel) -> d2c.ThesisForm | None:
    """Eq. 5.1-1 of the model by Appendix C with the integrator made exact, or None."""
    try:
        num, den = model.filter_coefficients()
        form = d2c.thesis_form_of(*d2c.appendix_c_coefficients(num, den, model.dt, integrator=True))
    except ValueError:
        return None
    return form if form.T3 is not None else None


def _decades_outside(values: np.ndarray) -> float:
    lo, hi = thesis.SECTION_4_7_P_DIAG_RANGE
    logs = np.log10(np.abs(values))
    return float(max(0.0, logs.max() - math.log10(hi), math.log10(lo) - logs.min()))


def _pct(new: float | None, old: float | None) -> float:
    if new is None or old is None or old == 0.0:
        return math.nan
    return 100.0 * (new / old - 1.0)


@dataclass(frozen=True)
class EstimatorCheck(Record):
    """One joint's §4.7 estimator behaviour (figures measured; thesis values beside them).

    ``rls_theta`` is SYSID3's final θ = [B1, B2, B3, A1, A2, A3] (eq. 4.3-8);
    ``rls_poles`` the two poles besides the integrator (as ``[re, im]`` pairs);
    ``rls_form``/``descent_form``/``optimum_form`` the Appendix C conversions (None when a
    pole has no real pre-image). Two refinements from the RLS estimate: ``descent_*``,
    §4.7's steepest descent (:func:`steepest_descent`), whose shift is the one §4.7
    reports; ``optimum_*``, the output-error optimum
    (:func:`identification.refinement.refine_output_error`, trust-region least squares).
    A shift is 100·‖Δθ‖/‖θ_LS‖ (``*_max_*``: the largest element's, %).
    """

    joint: str
    samples: int
    requested_samples: int
    thesis_samples: int
    stopped_by_limit: bool
    thesis_stopped_by_limit: bool
    output_limit_code: int | None
    pole_class: str
    pole_defect: float
    rls_theta: tuple[float, ...]
    sample_interval_s: float
    rls_poles: tuple[tuple[float, float], ...]
    rls_form: d2c.ThesisForm | None
    descent_iterations: int
    descent_form: d2c.ThesisForm | None
    theta_shift_pct: float
    theta_max_shift_pct: float
    descent_fit_before_percent: float
    descent_fit_after_percent: float
    optimum_pole_class: str
    optimum_form: d2c.ThesisForm | None
    optimum_theta_shift_pct: float
    optimum_theta_max_shift_pct: float
    p_diag_final: tuple[float, ...]

    derived = (
        "stop_reason",
        "count_ok",
        "k_shift_pct",
        "t3_shift_pct",
        "t4_shift_pct",
        "model_shift_pct",
        "p_decades_outside",
        "p_within_decade",
    )
    json_lists = ("rls_theta", "rls_poles", "p_diag_final")
    json_none_for_nan = True

    def rls_model(self) -> arx.ArxModel:
        """SYSID3's final estimate as an ARX(3,3,1) model."""
        theta = np.asarray(self.rls_theta, dtype=float)
        return arx.ArxModel(b=theta[:3], a=theta[3:], dt=self.sample_interval_s)

    @property
    def stop_reason(self) -> str:
        if self.stopped_by_limit:
            return f"output past ±{self.output_limit_code} codes at sample {self.samples}"
        return f"ran the {self.samples} samples requested"

    @property
    def count_ok(self) -> bool:
        """The thesis's count reached, or stopped at the limit (the thesis's reason)."""
        return self.samples >= self.thesis_samples or self.stopped_by_limit

    def _shift(self, name: str) -> float:
        a, b = self.rls_form, self.descent_form
        if a is None or b is None:
            return math.nan
        return _pct(getattr(b, name), getattr(a, name))

    @property
    def k_shift_pct(self) -> float:
        """The descent's change of k (eq. 5.1-1), %; NaN unless both models convert."""
        return self._shift("k")

    @property
    def t3_shift_pct(self) -> float:
        """The descent's change of T3, %; NaN unless both models convert."""
        return self._shift("T3")

    @property
    def t4_shift_pct(self) -> float:
        """The descent's change of T4, %; NaN unless both models convert."""
        return self._shift("T4")

    @property
    def model_shift_pct(self) -> float:
        """Largest |change| of k, T3, T4 by the descent (%); NaN unless both convert."""
        shifts = np.abs([self.k_shift_pct, self.t3_shift_pct, self.t4_shift_pct])
        return math.nan if np.isnan(shifts).any() else float(shifts.max())

    @property
    def p_decades_outside(self) -> float:
        """Decades by which P's final diagonal leaves §4.7's 1e-9..1e-5 (0 inside)."""
        return _decades_outside(np.asarray(self.p_diag_final))

    @property
    def p_within_decade(self) -> bool:
        return self.p_decades_outside <= 1.0


@dataclass(frozen=True)
class SyntheticRecord(Record):
    """A record of :func:`thesis_model_record`: PRBS codes in, ADC codes out."""

    joint: str
    input_codes: np.ndarray
    output_codes: np.ndarray
    requested_samples: int
    stopped_by_limit: bool
    output_limit_code: int | None
    sample_interval_s: float

    json_lists = ("input_codes", "output_codes")


def check_record(record, joint: str | None = None, *, refine: bool = True) -> EstimatorCheck:
    """The §4.7 figures of one record (an :class:`~identification.record_file.ExperimentRecord`
    or a :class:`SyntheticRecord`); ``refine=False`` skips both refinements (their
    figures are then NaN, their classes the RLS model's)."""
    joint = record.joint if joint is None else joint
    x, y = record.input_codes.astype(float), record.output_codes.astype(float)
    if refine:
        rls, optimum = estimate(record)
        descent = steepest_descent(rls.model, x, y)
    else:
        rls = arx.recursive_least_squares(x, y, record.sample_interval_s, p0=100.0)
        optimum = descent = None
    return _check(record, joint, rls, descent, optimum)


def _refinement_fields(rls: arx.RlsResult, descent, optimum) -> dict:
    """The two refinements' figures (NaN and the RLS model's class when skipped)."""
    if descent is None or optimum is None:
        cls, _, _ = pole_class(rls.model)
        return dict(
            descent_iterations=0,
            descent_form=None,
            theta_shift_pct=math.nan,
            theta_max_shift_pct=math.nan,
            descent_fit_before_percent=math.nan,
            descent_fit_after_percent=math.nan,
            optimum_pole_class=cls,
            optimum_form=None,
            optimum_theta_shift_pct=math.nan,
            optimum_theta_max_shift_pct=math.nan,
        )
    return dict(
        descent_iterations=descent.iterations,
        descent_form=_appendix_c_form(descent.model),
        theta_shift_pct=descent.theta_shift_pct,
        theta_max_shift_pct=descent.theta_max_shift_pct,
        descent_fit_before_percent=descent.fit_before_percent,
        descent_fit_after_percent=descent.fit_after_percent,
        optimum_pole_class=pole_class(optimum.model)[0],
        optimum_form=_appendix_c_form(optimum.model),
        optimum_theta_shift_pct=float(optimum.norm_change_percent),
        optimum_theta_max_shift_pct=float(optimum.max_change_percent),
    )


def _check(record, joint: str, rls: arx.RlsResult, descent, optimum) -> EstimatorCheck:
    """The record's figures from SYSID3's estimate and its two refinements."""
    cls, defect, rest = pole_class(rls.model)
    return EstimatorCheck(
        joint=joint,
        samples=int(record.output_codes.size),
        requested_samples=int(record.requested_samples),
        thesis_samples=thesis.SECTION_4_7_SETTINGS[joint].samples,
        stopped_by_limit=bool(record.stopped_by_limit),
        thesis_stopped_by_limit=thesis.SECTION_4_7_LIMIT_STOPPED[joint],
        output_limit_code=record.output_limit_code,
        pole_class=cls,
        pole_defect=defect,
        rls_theta=tuple(float(v) for v in rls.model.theta),
        sample_interval_s=float(record.sample_interval_s),
        rls_poles=tuple((float(p.real), float(p.imag)) for p in rest),
        rls_form=_appendix_c_form(rls.model),
        p_diag_final=tuple(float(v) for v in np.diag(rls.p_final)),
        **_refinement_fields(rls, descent, optimum),
    )


def thesis_model_record(
    joint: str,
    *,
    quantise: bool = True,
    torque_noise_codes: float = 0.0,
    drive_offset_v: float = 0.0,
    samples: int | None = None,
    limit_code: int | None = DEFAULT_OUTPUT_LIMIT_CODE,
    seed: int = 0,
) -> SyntheticRecord:
    """SYSID2's record of the thesis's own model of ``joint`` (eqs 4.7-1..3, integrator 1).

    ``y_k`` sees ``x_{k−1}`` and earlier (eq. 4.3-8). Options: ``quantise`` rounds to ADC
    codes; ``torque_noise_codes`` adds white equation-error noise (codes per sample,
    filtered by 1/A(z): a random drive torque); ``drive_offset_v`` adds a constant
    armature voltage (through the identification gain: ``V_o / G_id`` at the DAC). The
    record stops at the first sample past ``limit_code``, as SYSID2.
    """
    if joint not in thesis.EQ_4_7_DISCRETE:
        raise ValueError(f"joint must be one of {thesis.DC_JOINTS}, got {joint!r}")
    n = thesis.SECTION_4_7_SETTINGS[joint].samples if samples is None else int(samples)
    if not 2 <= n <= PERIOD:
        raise ValueError(f"samples must be in 2..{PERIOD}, got {samples!r}")
    model = thesis.EQ_4_7_DISCRETE[joint]
    den = np.real(np.poly([1.0, *model.poles[1:]]))
    x = prbs_codes(thesis.SECTION_4_7_SETTINGS[joint].level_v, PERIOD, 0)[:n].astype(float)
    drive = x + drive_offset_v / thesis.IDENTIFICATION_GAIN * CODES_PER_VOLT
    y = scipy.signal.lfilter(np.concatenate([[0.0], model.num]), den, drive)
    if torque_noise_codes:
        noise = torque_noise_codes * np.random.default_rng(seed).standard_normal(n)
        y = y + scipy.signal.lfilter([1.0], den, noise)
    if quantise:
        y = np.round(y)
    count, stopped = n, False
    if limit_code is not None:
        over = np.nonzero(np.abs(y) > limit_code)[0]
        if over.size:
            count, stopped = int(over[0]) + 1, True
    return SyntheticRecord(
        joint,
        x[:count].astype(np.int64),
        y[:count],
        n,
        stopped,
        limit_code,
        thesis.SECTION_4_7_SETTINGS[joint].clock_s,
    )


def measure_checks(
    model_path: Path | None = None, joints: tuple[str, ...] = thesis.DC_JOINTS
) -> list[EstimatorCheck]:
    """The §4.7 identification of each of ``joints`` on a fresh twin of ``model_path``."""
    if not joints:
        raise ValueError("joints must name at least one DC joint")
    out = []
    for j in joints:
        if j not in thesis.DC_JOINTS:
            raise ValueError(f"joint must be one of {thesis.DC_JOINTS}, got {j!r}")
        out.append(check_record(identification_record(model_path, j)))
    return out


def _fig(key, source, joint, unit, ref, twin, scale, weight, bound_only=True) -> Figure:
    """A §4.7 figure: no direction, a bound unless said otherwise."""
    return Figure(key, source, joint, None, unit, ref, twin, scale, weight, bound_only=bound_only)


def _joint_figures(c: EstimatorCheck, w: Weights, shift: float) -> list[Figure]:
    """The figures of one joint's check: key, source, unit, thesis, twin, scale, weight."""
    rows = [
        ("rls.pole_defect", "§4.7, App. C", "1", 0.0, c.pole_defect, POLE_SCALE, w["pole"]),
        (
            "refinement.theta_shift",
            "project bound (§4.7: about 2 %)",
            "%",
            shift,
            c.theta_shift_pct,
            SHIFT_SCALE_PCT,
            w["refinement"],
        ),
        (
            "refinement.model_shift",
            "project bound (§4.7: about 2 %; eq. 5.1-1)",
            "%",
            shift,
            c.model_shift_pct,
            SHIFT_SCALE_PCT,
            w["refinement"],
        ),
        (
            "refinement.optimum_shift",
            "project bound (§4.7: about 2 %)",
            "%",
            shift,
            c.optimum_theta_shift_pct,
            SHIFT_SCALE_PCT,
            w["refinement"],
        ),
        (
            "rls.p_diag_decades_outside",
            "§4.7",
            "decades",
            0.0,
            c.p_decades_outside,
            1.0,
            w["p_diag"],
        ),
    ]
    out = [_fig(f"{key}.{c.joint}", source, c.joint, *rest) for key, source, *rest in rows]
    samples = c.thesis_samples
    last = _fig(
        f"record.samples.{c.joint}",
        "§4.7",
        c.joint,
        "samples",
        samples,
        c.samples,
        0.1 * samples,
        w["samples"],
        bound_only=False,
    )
    out.append(last)
    return out


def figures(checks: list[EstimatorCheck], weights: Weights = WEIGHTS) -> list[Figure]:
    """The :class:`calibration.figure.Figure` list of measured checks.

    Parameters
    ----------
    checks : list of EstimatorCheck
        The measured checks, one per joint.
    weights : Weights
        The figures' weights.

    Returns
    -------
    list of Figure
        Six figures per joint.
    """
    shift = 100.0 * thesis.SECTION_4_7_REFINEMENT_CHANGE
    return [f for c in checks for f in _joint_figures(c, weights, shift)]


def record_figures(record) -> list[Figure]:
    """The figures of one joint's §4.7 record (`calibration.measured.identification_record`).

    Parameters
    ----------
    record
        The joint's §4.7 experiment record.

    Returns
    -------
    list of Figure
        Its six figures, at `WEIGHTS`.
    """
    return figures([check_record(record)])


def measure_figures(
    model_path: Path | None = None,
    joints: tuple[str, ...] = thesis.DC_JOINTS,
    *,
    weights: Weights = WEIGHTS,
) -> list[Figure]:
    """§4.7's estimator figures on the twin of ``model_path`` (None: the project's scene)."""
    return figures(measure_checks(model_path, joints), weights)
