"""The identification programme of §4.7 for one joint, and for the three (thesis ch. 4).

:func:`identify_joint` runs, on a :class:`twin.Twin`: the SYSID2 experiment
(:mod:`identification.experiment`) → SYSID3's recursive least squares from θ0 and P0 = p·I
(:mod:`identification.arx`) → the model's simulated output, errors and fit, and the
output-error refinement from the least-squares estimate (:mod:`identification.validate`,
the thesis's steepest descent) → ZOH conversion with the pole next to z = 1 taken as an
exact integrator (:mod:`identification.d2c`, App. C case 2, eq. 5.1-1) → comparison with

* the twin's own linearised model: the joint's ``dcmotor`` read from the compiled MJCF,
  ``θ/V = N·K/(s[(L s + R)(J s + b) + N²K²])`` with gear N, motor constant K, armature
  resistance R and inductance L, joint inertia J (``mj_fullM`` at the experiment's pose,
  rotor armature included) and viscous damping b, times the pot gain and the
  identification gain. Dry friction (the LuGre dead-space) and cogging are left out: they
  are the non-linearity the thesis linearises away (§4.2);
* the thesis's result: eqs 4.7-1..3 converted here with T = 0.05 s
  (docs/thesis-notes.md#elbow-clock), with the ZOH-correct gain, labelled as the thesis's;
* the velocity constant the thesis's step test (§5.2, Table 5.2-2) measures on the twin
  (:func:`lab.characterise.step_test`), times the identification gain.

Decision and evidence (the fit step): on the twin, the ADC's ±½-code quantisation acts as
white output noise and the dry friction as an input-dependent disturbance, and
equation-error least squares is then biased: on a linear simulation of the body with
quantised output the two fast poles came out near 0.44 and −0.29 instead of 0.38 and
0.10, and −0.29 has no real ZOH pre-image; the free ARX(3,3,1) output-error refinement
fixed that record but on the friction-laden twin it also lands on negative or
near-cancelling poles. The reported model is therefore the output-error fit inside the
thesis's own model class, ``k/(s(T3 s+1)(T4 s+1))`` sampled by ZOH (eq. 5.2-5; §5.1 treats
the zeros as parametric errors), started from the refined ARX, from the RLS estimate and
from a generic guess, best kept; it is an ARX(3,3,1) in eq. 4.3-8's parametrisation with
an exact real pre-image. The RLS model and the free output-error ARX model are reported
beside it with their conversions (or why there is none). The thesis saw only a ~2% change
from its refinement.

Decision (which output error): the reported fit minimises the output error of the
sampled increments ``Δy − Δŷ`` (``validate.refine_integrator_model(error="increments")``,
ŷ simulated from rest; the experiment starts at rest), not the position output error of
eq. 4.7-4. The dead-space costs the joint a little speed at every reversal; in position
those losses add up into a drift that the fit follows by bending the T3/T4 split (on the
twin's body record: T3 −60 % of the linear model at a position fit of 97.6 %, against
+5 % from the increments). The position-domain fit of the same class, started from the
reported model, is printed beside it (``continuous_position_oe`` and the note).

Decision (Coulomb nuisance term, ``coulomb=``): :func:`validate.refine_integrator_model`
can fit a Coulomb-friction drive offset beside k, T3, T4 (``y = G(z)(x − f·s)``, s the
measured direction of motion). It is offered and off by default: on the twin's §4.7
records it moves the slow time constants the wrong way (T4 against the linear model:
body +3 %, shoulder +10 %, elbow +14 %, against −7 / −0 / −7 % without it). Fits whose
model has no real ZOH pre-image (a time constant driven to ~0 gives a pole at z = 0) are
dropped from the starts before the best is kept.

The dead-space explanation is measured, not assumed: dry friction costs a moving joint
roughly a constant part ``V_f`` of its drive, so a gain measured with drive ``V`` is about
``k_linear·(1 − V_f/V)``. The step test drives with the saturation ``Q`` (≈12 V) and the
PRBS with ``G_id·V1`` (8 V at 0.5 V), and each gives its own ``V_f``; both are reported.
A level whose ``G_id·V1`` exceeds the amplifier's saturation (the analog board clips the
drive, e.g. 1 V → 16 V against the elbow's saturation) is flagged in the note with the
largest linear level, and ``V_f`` is then taken against the clipped armature voltage.

:func:`identify_joints` runs the three joints, in two worker processes by default (the
machine has two cores), for the demo and the bench.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import control
import numpy as np

import thesis
from identification import arx, d2c, dc_motor, validate
from identification.assess import BlackboxAssessment, assess_blackbox
from identification.experiment import DC_JOINTS, ExperimentSettings, run_experiment, thesis_settings
from identification.record_file import ExperimentRecord
from records import Record
from twin.analog_board import DEFAULT_IDENTIFICATION_GAIN
from twin.labmaster import CODES_PER_VOLT
from twin.trace import ArmMotion

__all__ = [
    "THESIS_DISCRETE",
    "THESIS_DT_S",
    "LinearisedModel",
    "IdentificationResult",
    "linearised_model",
    "thesis_reference",
    "estimate",
    "SavedExperiment",
    "load_saved",
    "analyse_record",
    "identify_joint",
    "identify_joints",
    "log_to_recording",
]

#: Eqs 4.7-1..3: numerator (z², z, 1) and poles of G(z), the thesis's reference only.
THESIS_DISCRETE = {j: (list(m.num), list(m.poles)) for j, m in thesis.EQ_4_7_DISCRETE.items()}
#: Sampling interval with which eqs 4.7-1..3 give eqs 4.7-5a..c
#: (docs/thesis-notes.md#elbow-clock).
THESIS_DT_S = thesis.EQ_4_7_CONVERSION_DT_S

Progress = Callable[[float, float], None]
#: Fewest samples an identification accepts (the residual tests need > 50 increments).
MIN_SAMPLES = 52
METHODS = ("thesis", "greybox", "both")
#: A black-box k, T3 or T4 this far (relative) from the grey-box's, and outside its 95 %
#: interval, is warned as unreliable (docs/thesis-notes.md#identification-split-warning).
BLACKBOX_DISAGREE = 0.02


@dataclass(frozen=True)
class LinearisedModel(Record):
    """The twin's joint, linearised: ``k/(s(T3 s + 1)(T4 s + 1))`` pot V per DAC V.

    With complex poles ``T3``/``T4`` are None and ``form`` holds ``wn`` and ``zeta``.
    """

    k: float
    T3: float | None
    T4: float | None
    identification_gain: float
    tf: control.TransferFunction = field(repr=False)
    form: d2c.ThesisForm | None = field(default=None, repr=False)

    @property
    def motor_k(self) -> float:
        """Velocity constant per armature volt (pot V/s per V), ``k / G_id``."""
        return self.k / self.identification_gain

    @property
    def complex_form(self) -> d2c.ThesisForm | None:
        """The thesis form when the poles are a complex pair (``T3`` None), else None."""
        return self.form if self.T3 is None else None

    #: JSON: the fields and ``motor_k``; ``wn`` and ``zeta`` only for a complex pair.
    json_omit = ("tf", "form")
    derived = ("motor_k",)
    json_from = {"wn": "complex_form.wn", "zeta": "complex_form.zeta"}
    json_omit_none = ("wn", "zeta")


def linearised_model(params: dict) -> LinearisedModel:
    """The linear model of eq. 4.2-1 (:func:`identification.dc_motor.forward`) from
    :func:`identification.experiment.twin_parameters`' dict.

    Parameters
    ----------
    params : dict
        The twin parameters (SI; ``identification_gain`` and ``pot_v_per_rad`` V/rad).

    Returns
    -------
    LinearisedModel
        ``k`` (pot V/s per DAC V), T3, T4 (s) and the transfer function.
    """
    motor = dc_motor.DCMotor(
        params["resistance_ohm"],
        params["inductance_h"],
        params["motor_constant_nm_per_a"],
        params["gear"],
        params["inertia_kg_m2"],
        params["damping_nms_per_rad"],
    )
    g_id = params["identification_gain"]
    linear = dc_motor.forward(motor, g_id * params["pot_v_per_rad"])
    quad = np.array(linear.denominator)
    g = control.tf([linear.k], np.polymul(quad / quad[2], [1.0, 0.0]))
    form = d2c.thesis_form(g)
    return LinearisedModel(
        k=linear.k, T3=form.T3, T4=form.T4, identification_gain=g_id, tf=g, form=form
    )


def thesis_reference(joint: str) -> dict:
    """The thesis's model of ``joint``: eq. 4.7-x and its conversion (T = 0.05 s)."""
    if joint not in THESIS_DISCRETE:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    num, poles = THESIS_DISCRETE[joint]
    gz = control.tf(num, np.real(np.poly(poles)), THESIS_DT_S)
    form = d2c.thesis_form(d2c.appendix_c(gz, integrator=True))
    from lab.characterise import THESIS as STEP_THESIS

    return {
        "source": f"thesis eq. 4.7-{DC_JOINTS.index(joint) + 1} converted with "
        f"T = {THESIS_DT_S:g} s (App. C case 2)",
        "discrete_num": list(num),
        "discrete_poles": list(poles),
        **form.to_dict(),
        "step_test_k": STEP_THESIS[joint]["k"],
    }


@dataclass(frozen=True)
class FreshValidation(Record):
    """MATLAB's ``compare`` on a second experiment: the reported model's fit there."""

    rotation: int | None
    fit_percent: float
    greybox_fit_percent: float | None
    record: ExperimentRecord
    simulated: np.ndarray

    json_omit = ("greybox_fit_percent", "record", "simulated")
    json_order = ("fit_percent", "rotation")


@dataclass(frozen=True)
class DiscreteSummary(Record):
    """A discrete model as ``identify --json`` gives it: G(z) in descending powers of z
    and the ARX parameters θ = [B, A] (eq. 4.3-8)."""

    num: list[float]
    den: list[float]
    B: list[float]
    A: list[float]


@dataclass(frozen=True)
class ContinuousSummary(Record):
    """A continuous model as ``identify --json`` gives it: G(s) in descending powers of s
    and its thesis form k(b2 s² + b1 s + 1)/(s(T3 s + 1)(T4 s + 1)) (eq. 5.1-1)."""

    num: list[float]
    den: list[float]
    k: float
    T3: float | None
    T4: float | None
    b1: float
    b2: float


@dataclass
class IdentificationResult(Record):
    """Everything one joint's identification produced (see the module docstring)."""

    joint: str
    settings: ExperimentSettings
    record: ExperimentRecord
    rls: arx.RlsResult
    validation_rls: validate.Validation
    refinement: validate.OutputErrorRefinement
    validation: validate.Validation
    discrete: arx.ArxModel
    continuous: control.TransferFunction
    form: d2c.ThesisForm
    rls_form: d2c.ThesisForm | None
    rls_conversion_error: str | None
    arx_refinement: validate.OutputErrorRefinement
    arx_form: d2c.ThesisForm | None
    arx_conversion_error: str | None
    position_refinement: validate.OutputErrorRefinement
    position_form: d2c.ThesisForm | None
    linearised: LinearisedModel
    step_test_k: float | None
    thesis: dict
    conversion_note: str | None
    wall_s: float
    simulated_s: float
    window: float
    p0: float
    method: str = "thesis"
    assessment: BlackboxAssessment | None = None
    fresh_validation: FreshValidation | None = None
    greybox: object | None = None  # identification.greybox.GreyboxResult
    #: The arm's motion during the experiment (``identify_joint(motion_rate_hz=...)``),
    #: on the record's clock; not part of :meth:`to_dict`.
    motion: ArmMotion | None = None

    @property
    def dt(self) -> float:
        return self.record.sample_interval_s

    def time_constant_errors(self) -> dict:
        """Relative errors of T3, T4 against the twin's linear model and the thesis."""
        lin, th, f = self.linearised, self.thesis, self.form

        def rel(a: float | None, b: float | None) -> float | None:
            return None if a is None or b is None else a / b - 1.0

        return {
            "T3_vs_twin": rel(f.T3, lin.T3),
            "T4_vs_twin": rel(f.T4, lin.T4),
            "T3_vs_thesis": rel(f.T3, th["T3"]),
            "T4_vs_thesis": rel(f.T4, th["T4"]),
        }

    def gain_comparison(self) -> dict:
        """Identified k against G_id × step-test k and the linear k; friction voltages."""
        lin = self.linearised
        g_id = lin.identification_gain
        ratio = self.form.k / lin.k
        drive = g_id * abs(self.settings.level_v)
        # The amplifier clips G_id·V1 at its saturations (analog board): the armature then
        # sees less than the DAC code says, and the gain falls by the clipping too.
        sat = self.record.twin_parameters.get("saturation_v")
        if sat:
            armature = 0.5 * (min(drive, abs(sat[0])) + min(drive, abs(sat[1])))
        else:
            armature = drive
        out: dict = {
            "k_identified": self.form.k,
            "k_linearised": lin.k,
            "identified_over_linearised": ratio,
            "prbs_drive_v": drive,
            "prbs_saturation_v": None if not sat else [abs(sat[0]), abs(sat[1])],
            "prbs_drive_clipped": bool(armature < drive),
            "prbs_armature_v": armature,
            "prbs_friction_v": armature - drive * ratio,
        }
        if self.step_test_k is not None:
            from lab.characterise import THESIS_STEP_VOLTAGE

            q = THESIS_STEP_VOLTAGE[self.joint]
            out.update(
                {
                    "step_test_k": self.step_test_k,
                    "step_test_q_v": q,
                    "gid_times_step_k": g_id * self.step_test_k,
                    "identified_over_gid_step_k": self.form.k / (g_id * self.step_test_k),
                    "step_friction_v": q * (1.0 - self.step_test_k / lin.motor_k),
                }
            )
        return out

    def dead_space_note(self) -> str:
        """One paragraph: how far the dead-space moved the gain, and why."""
        g = self.gain_comparison()
        text = (
            f"identified k = {g['k_identified']:.4g} is"
            f" {100 * g['identified_over_linearised']:.1f}%"
            f" of the twin's linear k = {g['k_linearised']:.4g}: moving under the PRBS drive"
            f" of ±{g['prbs_armature_v']:.3g} V the joint behaves as if dry friction (the"
            f" dead-space) took {g['prbs_friction_v']:.3g} V of it."
        )
        if g["prbs_drive_clipped"]:
            qp, qn = g["prbs_saturation_v"]
            text += (
                f" Warning: the PRBS asks for ±{g['prbs_drive_v']:.3g} V (G_id × V1), beyond"
                f" the amplifier's saturation (+{qp:.4g} / −{qn:.4g} V), so the armature saw"
                f" ±{g['prbs_armature_v']:.3g} V: the record is not linear in the DAC code and"
                f" the gain is {100 * (1 - g['prbs_armature_v'] / g['prbs_drive_v']):.0f}%"
                f" lower from the clipping alone; a level up to"
                f" {min(qp, qn) / self.linearised.identification_gain:.3g} V keeps it linear."
            )
        if "step_test_k" in g:
            text += (
                f" The step test drives with Q = {g['step_test_q_v']:.4g} V and loses"
                f" {g['step_friction_v']:.3g} V, so its k = {g['step_test_k']:.4g} is"
                f" {100 * (1 - g['step_test_k'] / self.linearised.motor_k):.1f}% below"
                f" linear; identified/(G_id·k_step) = {g['identified_over_gid_step_k']:.3f}."
                " The two gains differ because the friction's share of the drive differs"
                " between the experiments (and with position along the range)."
            )
        return text

    def warnings(self) -> list[str]:
        """Everything the user should not miss: the split, the residuals, the data."""
        out = list(self.assessment.warnings) if self.assessment is not None else []
        if self.assessment is None:
            out.append("the reported model has no real T3, T4: no intervals")
        if self.record.stopped_by_limit:
            out.append(
                f"the output limit stopped the record at {self.record.samples} of "
                f"{self.record.requested_samples} samples"
            )
        if self.gain_comparison()["prbs_drive_clipped"]:
            out.append("the PRBS drive is clipped by the amplifier (see the dead-space note)")
        gb = self.greybox
        if gb is not None and not (
            gb.residuals.autocorrelation_ok and gb.residuals.cross_correlation_ok
        ):
            out.append(
                "grey-box residuals fail the 99 % whiteness or input-correlation test: the "
                "physical model misses part of this plant (or the fit stopped in a local "
                "minimum); its intervals may not hold the plant's k, T3, T4 — read them as "
                "indicative (docs/thesis-notes.md#identification-coverage)"
            )
        disagree = self._blackbox_against_greybox()
        if disagree:
            out.append(
                "black-box " + ", ".join(name for name, _ in disagree) + " unreliable: "
                + ", ".join(f"{name} {100 * d:+.0f} %" for name, d in disagree)
                + " from the grey-box's, outside its 95 % intervals — read them from the "
                "grey-box (the black-box's model class has no dry friction)"
            )  # fmt: skip
        ts = None if gb is None else gb.tight_spot
        if ts is not None and ts.entered:
            out.append(
                f"the record took the joint to {ts.lo_rad:.3f}..{ts.hi_rad:.3f} rad, "
                f"{100 * ts.share:.0f} % of its samples where the model's static friction "
                f"rises with position (to {ts.highest_v:.3g} V against {ts.base_v:.3g} V): "
                "the grey-box follows the MJCF's profile of it, the black-box cannot; if "
                "the arm's tight spot differs from the model's, expect a bias — another "
                "PRBS rotation or a start further from that spot avoids it"
            )
        fv = self.fresh_validation
        if fv is not None and fv.fit_percent < self.validation.fit_percent - 5.0:
            out.append(
                f"the model fits the fresh record {fv.fit_percent:.1f} % against "
                f"{self.validation.fit_percent:.1f} % on its own: it does not generalise"
            )
        return out

    def _blackbox_against_greybox(self) -> list[tuple[str, float]]:
        """The black-box's k, T3, T4 that lie outside the grey-box's 95 % intervals and
        differ from the grey-box's value by more than ``BLACKBOX_DISAGREE`` (a difference
        the intervals resolve but a user need not act on is not warned), each with its
        relative difference; none without both models."""
        gb, f = self.greybox, self.form
        u = None if gb is None else gb.linear_uncertainty
        if u is None or f.T3 is None:
            return []
        pairs = (("k", f.k, u.k), ("T3", f.T3, u.T3), ("T4", f.T4, u.T4))
        out = []
        for name, value, iv in pairs:
            d = value / iv.value - 1.0
            if abs(d) > BLACKBOX_DISAGREE and not iv.contains(value):
                out.append((name, d))
        return out

    @property
    def discrete_summary(self) -> DiscreteSummary:
        """The reported discrete model: G(z) in descending powers of z, and θ."""
        gd = self.discrete.tf()
        num, den = (np.asarray(p[0][0], dtype=float).tolist() for p in (gd.num, gd.den))
        return DiscreteSummary(num, den, self.discrete.b.tolist(), self.discrete.a.tolist())

    @property
    def continuous_summary(self) -> ContinuousSummary:
        """The reported continuous model: G(s) and its thesis form (eq. 5.1-1)."""
        gc, f = self.continuous, self.form
        num, den = (np.asarray(p[0][0], dtype=float).tolist() for p in (gc.num, gc.den))
        return ContinuousSummary(num, den, f.k, f.T3, f.T4, f.b1, f.b2)

    @property
    def refinement_summary(self) -> dict:
        """The output-error refinement without its model (given as ``discrete``)."""
        return self.refinement.to_dict(omit=("model",))

    #: JSON: the keys ``tasrobot identify --json`` promises, gathered from the parts.
    json_omit = (
        "settings", "record", "rls", "validation_rls", "refinement", "validation", "discrete",
        "continuous", "form", "rls_form", "rls_conversion_error", "arx_refinement",
        "arx_form", "arx_conversion_error", "position_refinement", "position_form",
        "linearised", "step_test_k", "method", "assessment", "fresh_validation", "greybox",
        "motion", "thesis", "conversion_note", "wall_s", "simulated_s", "window", "p0",
    )  # fmt: skip
    json_from = {
        "dt": "dt",
        "samples": "record.samples",
        "requested_samples": "record.requested_samples",
        "stopped_by_limit": "record.stopped_by_limit",
        "fit_percent": "validation.fit_percent",
        "fit_percent_rls": "validation_rls.fit_percent",
        "discrete": "discrete_summary",
        "discrete_rls": "rls.model",
        "continuous": "continuous_summary",
        "conversion_note": "conversion_note",
        "continuous_rls": "rls_form",
        "continuous_rls_error": "rls_conversion_error",
        "discrete_arx_oe": "arx_refinement.model",
        "fit_percent_arx_oe": "arx_refinement.fit_after_percent",
        "continuous_arx_oe": "arx_form",
        "continuous_arx_oe_error": "arx_conversion_error",
        "continuous_position_oe": "position_form",
        "fit_percent_position_oe": "position_refinement.fit_after_percent",
        "refinement": "refinement_summary",
        "twin_linearised": "linearised",
        "thesis": "thesis",
        "time_constant_errors": "time_constant_errors",
        "gain": "gain_comparison",
        "dead_space_note": "dead_space_note",
        "settings": "settings",
        "window": "window",
        "p0": "p0",
        "p_diag_final": "rls.p_diag_final",
        "record": "record",
        "wall_s": "wall_s",
        "simulated_s": "simulated_s",
        "uncertainty": "assessment.uncertainty",
        "residuals": "assessment.residuals",
        "validation": "fresh_validation",
        "greybox": "greybox",
        "warnings": "warnings",
    }


def estimate(
    record: ExperimentRecord, *, window: float = 1.0, p0: float = 100.0, theta0: float = 0.0
) -> tuple[arx.RlsResult, validate.OutputErrorRefinement]:
    """SYSID3's RLS on a record, then the output-error refinement from its estimate."""
    x = record.input_codes.astype(float)
    y = record.output_codes.astype(float)
    rls = arx.recursive_least_squares(
        x, y, record.sample_interval_s, window=window, theta0=theta0, p0=p0
    )
    return rls, validate.refine_output_error(rls.model, x, y)


def identify_joint(
    twin,
    joint: str,
    *,
    settings: ExperimentSettings | None = None,
    window: float = 1.0,
    p0: float = 100.0,
    step_test: bool = True,
    progress: Progress | None = None,
    coulomb: bool = False,
    method: str = "thesis",
    validation_rotation: int | None = None,
    greybox_start=None,
    motion_rate_hz: float | None = None,
) -> IdentificationResult:
    """The §4.7 programme for one joint on ``twin``.

    Parameters
    ----------
    twin
        A powered :class:`twin.Twin`.
    joint
        ``body``, ``shoulder`` or ``elbow``.
    settings
        Experiment settings; default :func:`thesis_settings` for the joint.
    window, p0
        RLS window factor δ and initial P = p0·I (θ0 = 0, as §4.7).
    step_test
        Also measure the step-test velocity constant on a separate arm (§5.2).
    progress
        ``progress(done, total)``; total is the sample count plus 3 (estimation,
        refinement, conversion and comparison).
    coulomb
        Fit the reported model with the Coulomb-friction nuisance term of
        :func:`identification.validate.refine_integrator_model` (default off: see the
        module docstring).
    method, greybox_start
        As :func:`analyse_record` (the grey-box starts from the twin's own model).
    validation_rotation
        Run a second experiment with this PRBS rotation (same settings otherwise) and
        report the model's fit on it (MATLAB's ``compare``); None for none.
    motion_rate_hz
        Also keep the arm's motion during the experiment at this rate (Hz) as the result's
        ``motion`` (it replaces any trace the twin was recording); None for none.
    """
    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    settings = settings if settings is not None else thesis_settings(joint)
    if settings.joint != joint:
        raise ValueError(f"settings are for {settings.joint!r}, not {joint!r}")
    total = settings.samples + 3
    t0 = time.perf_counter()
    sim0 = twin.time

    def exp_progress(done: float, _total: float) -> None:
        if progress is not None:
            progress(done, total)

    record, motion = _run_with_motion(twin, settings, exp_progress, motion_rate_hz)
    fresh = None
    if validation_rotation is not None:
        fresh = run_experiment(twin, replace(settings, rotation=int(validation_rotation)))
    result = analyse_record(
        record,
        settings=settings,
        window=window,
        p0=p0,
        step_test=step_test,
        progress=progress,
        simulated_s=twin.time - sim0,
        coulomb=coulomb,
        method=method,
        validation_record=fresh,
        greybox_start=greybox_start,
        _t0=t0,
    )
    result.motion = motion
    return result


def _run_with_motion(
    twin, settings: ExperimentSettings, progress: Progress, rate_hz: float | None
) -> tuple[ExperimentRecord, ArmMotion | None]:
    """The experiment, with the arm's qpos traced at ``rate_hz`` from its first sample."""
    if rate_hz is None:
        return run_experiment(twin, settings, progress=progress), None
    starts: list[float] = []

    def on_start(t_first: float) -> None:
        starts.append(t_first)
        twin.start_trace(rate_hz)

    record = run_experiment(twin, settings, progress=progress, on_start=on_start)
    trace = twin.stop_trace()
    last_s = (record.samples - 1) * record.sample_interval_s
    return record, ArmMotion.from_trace(trace, starts[0], starts[0] + last_s)


class SavedExperiment(NamedTuple):
    """A saved experiment ready for :func:`analyse_record` (:func:`load_saved`)."""

    record: ExperimentRecord
    #: The model's joint parameters
    #: (:meth:`twin.modelling.joint_parameters.JointParameters.to_dict`), or None to use
    #: the record's own.
    model_parameters: dict | None
    #: A second experiment on the same joint, for the fit on fresh data, or None.
    validation_record: ExperimentRecord | None


def load_saved(path, joint: str, *, model=None, validation_path=None) -> SavedExperiment:
    """A record (``.npz`` or CSV, :func:`identification.record_file.load_any`) to analyse: at
    least :data:`MIN_SAMPLES` samples; the joint's parameters from ``model`` (an MJCF
    scene, default the project's; at the record's own pose when it names one) when given
    or when the record carries none (a bench CSV), which the record then takes as its
    ``twin_parameters``."""
    from identification.record_file import load_any
    from twin.mjcf.paths import scene_path
    from twin.modelling.joint_parameters import model_joint_parameters

    record = load_any(path, joint)
    if record.samples < MIN_SAMPLES:
        raise ValueError(
            f"{path} has {record.samples} samples; identification needs at least {MIN_SAMPLES}"
        )
    params = None
    if model is not None or not record.twin_parameters:
        # the model's parameters at the record's own pose, when the record has one
        pose = (record.twin_parameters or {}).get("joint_angles_rad") or None
        params = model_joint_parameters(
            model or scene_path(), joint, joint_angles_rad=pose
        ).to_dict()
        if not record.twin_parameters:
            record.twin_parameters = params
    fresh = load_any(validation_path, joint) if validation_path is not None else None
    return SavedExperiment(record, params, fresh)


def analyse_record(
    record: ExperimentRecord,
    *,
    settings: ExperimentSettings | None = None,
    window: float = 1.0,
    p0: float = 100.0,
    step_test: bool = True,
    progress: Progress | None = None,
    simulated_s: float | None = None,
    coulomb: bool = False,
    method: str = "thesis",
    validation_record: ExperimentRecord | None = None,
    model_parameters: dict | None = None,
    greybox_start=None,
    _t0: float | None = None,
) -> IdentificationResult:
    """Everything after the experiment: estimation, refinement, conversion, comparison.

    Works on a saved :class:`~identification.record_file.ExperimentRecord` as well (its
    ``twin_parameters`` give the linearised model); ``settings`` default to the record's.

    ``method``: ``"thesis"`` (the black-box of §4.7 with its uncertainty and residual
    tests), ``"greybox"`` or ``"both"`` (also the friction-aware grey-box of
    :mod:`identification.greybox`, started from ``model_parameters`` — a
    :meth:`twin.modelling.joint_parameters.JointParameters.to_dict` dict, default the record's — and
    ``greybox_start``, optional :class:`twin.modelling.single_joint.GreyboxValues`; default
    the black-box
    model's J, b, L). ``validation_record``: a second experiment on the same joint, on
    which the reported model's fit is measured (MATLAB's ``compare``).
    """
    _check_inputs(record, method, validation_record)
    t0 = time.perf_counter() if _t0 is None else _t0
    joint = record.joint
    settings = settings if settings is not None else _record_settings(record)
    total = settings.samples + 3
    simulated = record.samples * record.sample_interval_s if simulated_s is None else simulated_s
    fit = _fit_models(record, window, p0, coulomb, progress, settings.samples, total)
    x = record.input_codes.astype(float)
    y = record.output_codes.astype(float)
    dt = record.sample_interval_s
    form, model = fit.form, fit.refinement.model
    lin = linearised_model(record.twin_parameters)
    k_step = _step_test_k(joint) if step_test else None
    assessment = assess_blackbox(x, y, dt, form.k, form.T3, form.T4)
    gb, fresh = _greybox_and_fresh(
        record, method, model_parameters, greybox_start, form, model, validation_record
    )
    if progress is not None:
        progress(total, total)
    return IdentificationResult(
        joint=joint,
        settings=settings,
        record=record,
        rls=fit.rls,
        validation_rls=fit.validation_rls,
        refinement=fit.refinement,
        validation=fit.validation,
        discrete=model,
        continuous=fit.continuous,
        form=form,
        rls_form=fit.rls_form,
        rls_conversion_error=fit.rls_error,
        arx_refinement=fit.arx_oe,
        arx_form=fit.arx_form,
        arx_conversion_error=fit.arx_error,
        position_refinement=fit.position,
        position_form=fit.position_form,
        linearised=lin,
        step_test_k=k_step,
        thesis=thesis_reference(joint),
        conversion_note=fit.note,
        wall_s=time.perf_counter() - t0,
        simulated_s=simulated,
        window=window,
        p0=p0,
        method=method,
        assessment=assessment,
        fresh_validation=fresh,
        greybox=gb,
    )


def _greybox_and_fresh(
    record, method, model_parameters, greybox_start, form, model, validation_record
):
    """The grey-box when ``method`` asks for it, and the fit on a fresh record if given."""
    gb = None
    if method != "thesis":
        gb = _run_greybox(record, model_parameters, greybox_start, form)
    fresh = None
    if validation_record is not None:
        fresh = _fresh_validation(model, validation_record, gb, model_parameters)
    return gb, fresh


def _step_test_k(joint: str) -> float:
    """The velocity constant from §5.2's saturated-ramp step test, on a separate arm."""
    from lab.characterise import step_test
    from twin.arm import Arm

    return float(step_test(Arm(), joint).k)


class _Fit(NamedTuple):
    """SYSID3's estimates of one record and the models made from them."""

    rls: arx.RlsResult
    validation_rls: Any
    arx_oe: validate.OutputErrorRefinement
    arx_form: Any
    arx_error: Any
    rls_form: Any
    rls_error: Any
    refinement: Any
    continuous: Any
    validation: Any
    form: Any
    position: Any
    position_form: Any
    note: Any


def _fit_models(record, window, p0, coulomb, progress, samples: int, total: int) -> _Fit:
    """RLS and the output-error refinement, the reported fit and its thesis form, and
    beside it the position-output-error fit of eq. 4.7-4."""
    rls, refinement = estimate(record, window=window, p0=p0)
    if progress is not None:
        progress(samples + 1, total)
    x = record.input_codes.astype(float)
    y = record.output_codes.astype(float)
    val_rls = validate.validate(rls.model, x, y)
    val = validate.validate(refinement.model, x, y)
    if progress is not None:
        progress(samples + 2, total)
    arx_oe = refinement
    arx_form, arx_error = _thesis_form_or_error(arx_oe.model)
    rls_form, rls_error = _thesis_form_or_error(rls.model)
    dt = record.sample_interval_s
    refinement, continuous = _reported_fit(x, y, dt, arx_oe.model, rls.model, coulomb)
    val = validate.validate(refinement.model, x, y)
    form = d2c.thesis_form(continuous)
    # Beside it, the same class fitted on the position output error of eq. 4.7-4, from the
    # reported model: how far the accumulated drift pulls the T3/T4 split.
    start = (form.k, form.T3, form.T4) if form.T3 is not None else (1.0, dt / 4, dt)
    position = validate.refine_integrator_model(
        x, y, dt, start=start, reference=rls.model, coulomb=coulomb
    )
    position_form, _ = _thesis_form_or_error(position.model)
    note = _conversion_note(refinement, position, position_form, arx_oe, arx_form, arx_error)
    return _Fit(rls, val_rls, arx_oe, arx_form, arx_error, rls_form, rls_error, refinement,
                continuous, val, form, position, position_form, note)  # fmt: skip


def _check_inputs(record: ExperimentRecord, method: str, validation_record) -> None:
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if record.samples < MIN_SAMPLES:
        raise ValueError(
            f"the record has {record.samples} samples; identification needs at least {MIN_SAMPLES}"
        )
    if validation_record is not None and validation_record.joint != record.joint:
        raise ValueError("the validation record is for another joint")


def _record_settings(record: ExperimentRecord) -> ExperimentSettings:
    """The settings a saved record was taken with."""
    return ExperimentSettings(
        joint=record.joint,
        level_v=record.level_v,
        clock_s=record.sample_interval_s,
        samples=max(1, min(thesis.SYSID_MAX_SAMPLES, record.requested_samples or record.samples)),
        rotation=record.rotation,
        output_limit_code=record.output_limit_code,
        dac_channel=record.dac_channel,
        identification_gain=record.twin_parameters.get(
            "identification_gain", DEFAULT_IDENTIFICATION_GAIN
        ),
        analog_rate_hz=record.twin_parameters.get("analog_rate_hz"),
    )


def _reported_fit(x, y, dt: float, arx_model, rls_model, coulomb: bool):
    """The reported model: output error inside the thesis's class (eq. 5.2-5), from the best
    of three starts (the refined ARX, the RLS estimate, a generic guess)."""
    starts = {_start_guess(arx_model), _start_guess(rls_model), (1.0, dt / 4.0, dt)}
    fits = [
        validate.refine_integrator_model(
            x, y, dt, start=st, reference=rls_model, coulomb=coulomb, error="increments"
        )
        for st in starts
    ]
    # A start can run a time constant to ~0 (a pole at z = 0, no ZOH pre-image): such
    # fits are dropped; the generic start always leaves at least one candidate in practice.
    usable = []
    for fit in fits:
        try:
            usable.append((fit, d2c.d2c(fit.model.tf(), integrator=True)))
        except ValueError:
            continue
    if not usable:
        raise ValueError("no structured output-error fit has a real ZOH pre-image")
    return max(usable, key=lambda fc: fc[0].increment_fit_percent)


def _conversion_note(refinement, position, position_form, arx_oe, arx_form, arx_error) -> str:
    return (
        "reported model: output-error fit of k/(s(T3 s+1)(T4 s+1)) (eq. 5.2-5; §5.1 treats "
        "the zeros as parametric errors) on the sampled increments (the joint's velocity), "
        f"increment fit {refinement.increment_fit_percent:.2f} %, position fit "
        f"{refinement.fit_after_percent:.2f} %; fitted on the position output error "
        "(eq. 4.7-4) the same class gives "
        + (
            f"T3 = {position_form.T3:.4g} s, T4 = {position_form.T4:.4g} s"
            if position_form is not None and position_form.T3 is not None
            else "no real pair of time constants"
        )
        + f" (fit {position.fit_after_percent:.2f} %); the free ARX(3,3,1) output-error "
        f"model fits {arx_oe.fit_after_percent:.2f} % and "
        + (
            f"converts to {arx_form}"
            if arx_form is not None
            else f"has no usable ZOH pre-image ({arx_error})"
        )
    )


def _run_greybox(record: ExperimentRecord, model_parameters, start, form: d2c.ThesisForm):
    """The grey-box fit, started from the black-box model's J, b, L unless told; when its
    residual tests fail, fitted again from the model's own values and the better kept
    (:func:`identification.greybox.fit_greybox_restarting`)."""
    from identification import greybox
    from twin.modelling.joint_parameters import JointParameters

    params = JointParameters.from_dict(model_parameters or record.twin_parameters)
    if start is None and form.T3 is not None:
        start = greybox.start_from_linear(params, form.k, form.T3, form.T4)
    return greybox.fit_greybox_restarting(record, params, start_values=start)


def _fresh_validation(
    model: arx.ArxModel, rec: ExperimentRecord, gb, model_parameters
) -> FreshValidation:
    """The reported (and grey-box) model simulated on a second record."""
    x = rec.input_codes.astype(float)
    y = rec.output_codes.astype(float)
    val = validate.validate(model, x, y)
    gb_fit = None
    if gb is not None:
        from identification.greybox import grey_values
        from twin.modelling.single_joint import JointPlant

        sim = JointPlant(gb.fitted).simulate(
            [grey_values(gb.fitted)], rec.input_codes,
            sample_interval_s=rec.sample_interval_s, codes_per_volt=CODES_PER_VOLT,
        )[0]  # fmt: skip
        gb_fit = validate.fit_percent(y, sim + y[0])
    return FreshValidation(rec.rotation, val.fit_percent, gb_fit, rec, val.simulated)


def _thesis_form_or_error(model: arx.ArxModel) -> tuple[d2c.ThesisForm | None, str | None]:
    """The thesis form of ``model``'s ZOH conversion with an integrator, or why there is none."""
    try:
        return d2c.thesis_form(d2c.d2c(model.tf(), integrator=True)), None
    except ValueError as exc:
        return None, str(exc)


def _start_guess(model: arx.ArxModel) -> tuple[float, float, float]:
    """Starting ``(k, T3, T4)`` for the structured fit from an ARX estimate.

    k: the velocity constant ``N(1)/(q(1)·T)`` with ``q`` the denominator with its pole
    nearest 1 divided out (App. C's F1/T, defined whatever the other poles are); T3, T4:
    from the other two poles when they are real and in (0, 1), else T/4 and T.
    """
    num, den = model.filter_coefficients()
    poles = np.roots(den)
    i = int(np.argmin(np.abs(poles - 1.0)))
    rest = np.delete(poles, i)
    q1 = float(np.real(np.prod(1.0 - rest)))
    k = float(np.sum(model.b)) / (q1 * model.dt) if q1 != 0.0 else 1.0
    dt = model.dt
    if np.all(np.abs(rest.imag) < 1e-12) and np.all((rest.real > 0) & (rest.real < 1)):
        t3, t4 = np.sort(-dt / np.log(rest.real))
        return k, float(t3), float(t4)
    return k, dt / 4.0, dt


def _identify_in_worker(
    joint: str,
    overrides: dict,
    window: float,
    p0: float,
    results: bool,
    motion_rate_hz: float | None = None,
) -> dict | IdentificationResult:
    from twin.system import Twin

    twin = Twin()
    settings = thesis_settings(joint, **overrides)
    res = identify_joint(
        twin, joint, settings=settings, window=window, p0=p0, motion_rate_hz=motion_rate_hz
    )
    return res if results else res.to_dict()


def identify_joints(
    joints: Sequence[str] = DC_JOINTS,
    *,
    overrides: dict | None = None,
    window: float = 1.0,
    p0: float = 100.0,
    workers: int = 2,
    progress: Callable[[str], None] | None = None,
    results: bool = False,
    motion_rate_hz: float | None = None,
) -> dict:
    """Identify several joints, each on a fresh default twin.

    Returns ``{joint: result.to_dict()}``, or ``{joint: IdentificationResult}`` with
    ``results=True`` (for :func:`log_to_recording`).

    ``workers`` > 1 spreads the joints over that many processes (longest first);
    ``progress(joint)`` is called as each finishes. ``overrides`` are passed to
    :func:`thesis_settings` for every joint (e.g. ``{"samples": 600}``).
    ``motion_rate_hz``: each result also keeps the arm's motion at that rate (as
    :func:`identify_joint`; with ``results=True``, for :func:`log_to_recording`).
    """
    joints = list(joints)
    for j in joints:
        if j not in DC_JOINTS:
            raise ValueError(f"joints must be drawn from {DC_JOINTS}, got {j!r}")
    overrides = dict(overrides or {})
    order = sorted(joints, key=lambda j: -thesis_settings(j, **overrides).simulated_s)
    out: dict = {}
    if workers <= 1 or len(joints) == 1:
        for j in order:
            out[j] = _identify_in_worker(j, overrides, window, p0, results, motion_rate_hz)
            if progress is not None:
                progress(j)
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(joints))) as pool:
            futures = {
                j: pool.submit(
                    _identify_in_worker, j, overrides, window, p0, results, motion_rate_hz
                )
                for j in order
            }
            for j in order:
                out[j] = futures[j].result()
                if progress is not None:
                    progress(j)
    return {j: out[j] for j in joints}


def log_to_recording(
    result: IdentificationResult, rec, prefix: str | None = None, model=None
) -> None:
    """Log a result to a :class:`viz.recording.Recording` (as Figs 4.7-1 and 4.7-2 show it).

    Entities under ``identification/<joint>/``: ``excitation_v``, ``measured_v``,
    ``modelled_v`` (refined model) and ``modelled_rls_v``, ``equation_error_v`` (RLS
    a-priori), ``output_error_v``, ``theta/<name>`` (the RLS histories, Fig. 4.7-1) and
    ``p_diag/<name>`` (log10 of P's diagonal); with an assessment the residual tests as
    ``residuals/autocorrelation``, ``residuals/autocorrelation_bound``,
    ``residuals/cross_correlation`` and ``residuals/cross_correlation_bound`` against the
    lag in seconds (lag × T on the time axis: the Recording's one timeline); with a
    grey-box fit ``modelled_greybox_v``; with the result's ``motion`` and the twin's
    ``model`` (a MuJoCo ``MjModel``, from the caller) the 3D arm in the §4.5 fixture as
    ``arm`` (without ``model`` the motion is not drawn).
    """
    base = prefix or f"identification/{result.joint}"
    record = result.record
    t = record.times_s
    scale = 1.0 / CODES_PER_VOLT
    rec.series(f"{base}/excitation_v", t, record.input_v)
    rec.series(f"{base}/measured_v", t, record.output_v)
    rec.series(f"{base}/modelled_v", t, result.validation.simulated * scale)
    rec.series(f"{base}/modelled_rls_v", t, result.validation_rls.simulated * scale)
    rec.series(f"{base}/equation_error_v", t, result.rls.equation_error * scale)
    rec.series(f"{base}/output_error_v", t, result.validation.output_error * scale)
    names = ["B1", "B2", "B3", "A1", "A2", "A3"]
    th_t = result.rls.sample_index * record.sample_interval_s
    for i, name in enumerate(names):
        rec.series(f"{base}/theta/{name}", th_t, result.rls.theta_history[:, i])
        pd = np.log10(np.maximum(result.rls.p_diag_history[:, i], 1e-300))
        rec.series(f"{base}/p_diag/{name}", th_t, pd, name=f"log10 P[{name}]")
    if result.greybox is not None:
        rec.series(f"{base}/modelled_greybox_v", t, result.greybox.simulated * scale)
    if result.assessment is not None:
        _log_residuals(rec, f"{base}/residuals", result.assessment.residuals, result.dt)
    if result.motion is not None and model is not None:
        rec.log_arm(model, result.motion.times_s, result.motion.qpos, entity=f"{base}/arm")


def _log_residuals(rec, base: str, r, dt: float) -> None:
    """MATLAB ``resid``'s two plots as series against lag × T (s), with the 99 % bounds."""
    lag_s, cross_s = r.lags * dt, r.cross_lags * dt
    rec.series(f"{base}/autocorrelation", lag_s, r.autocorrelation, points=True)
    rec.series(f"{base}/autocorrelation_bound", lag_s, np.full(lag_s.size, r.bound))
    rec.series(f"{base}/cross_correlation", cross_s, r.cross_correlation, points=True)
    rec.series(f"{base}/cross_correlation_bound", cross_s, np.full(cross_s.size, r.bound))
