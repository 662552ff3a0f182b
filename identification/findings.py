"""What one joint's identification tells its user beside the figures (thesis §4.7, §5.2).

* :func:`time_constant_errors` — the reported T3, T4 against the twin's linear model and
  the thesis's converted eqs 4.7-5;
* :func:`gain_comparison` and :func:`dead_space_note` — the identified k against the
  linear k and G_id × the step test's k (Table 5.2-2), and the drive the dry friction
  (the dead-space) takes from each experiment;
* :func:`warnings` — everything the user should not miss: the T3/T4 split, the residual
  tests, a clipped drive, a record stopped by the output limit, the grey-box's verdict on
  the black-box's k, T3, T4 (:func:`blackbox_against_greybox`), the body's tight spot and
  the fit on a fresh record.

The dead-space explanation is measured, not assumed: dry friction costs a moving joint
roughly a constant part ``V_f`` of its drive, so a gain measured with drive ``V`` is about
``k_linear·(1 − V_f/V)``. The step test drives with the saturation ``Q`` and the PRBS with
``G_id·V1``, and each gives its own ``V_f``; both are reported. A level whose ``G_id·V1``
exceeds the amplifier's saturation (the analog board clips the drive) is flagged in the
note with the largest linear level, and ``V_f`` is then taken against the clipped
armature voltage.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from records import Record

if TYPE_CHECKING:
    from identification.result import IdentificationResult

__all__ = [
    "BLACKBOX_DISAGREE",
    "TimeConstantErrors",
    "GainComparison",
    "time_constant_errors",
    "gain_comparison",
    "dead_space_note",
    "warnings",
    "blackbox_against_greybox",
]

#: A black-box k, T3 or T4 this far (relative) from the grey-box's, and outside its 95 %
#: interval, is warned as unreliable (docs/decisions.md#identification-split-warning).
BLACKBOX_DISAGREE = 0.02


@dataclass(frozen=True)
class TimeConstantErrors(Record):
    """Relative errors (fractions) of the reported T3, T4; None where a side has none."""

    T3_vs_twin: float | None
    T4_vs_twin: float | None
    T3_vs_thesis: float | None
    T4_vs_thesis: float | None


@dataclass(frozen=True)
class GainComparison(Record):
    """The identified k against the linear and the step-test k, and the friction voltages.

    Gains in pot V/s per DAC V (``k_*``, ``gid_times_step_k``); voltages in V. The
    ``step_*`` values are present only when the step test was run.
    """

    k_identified: float
    k_linearised: float
    identified_over_linearised: float
    prbs_drive_v: float
    prbs_saturation_v: list[float] | None
    prbs_drive_clipped: bool
    prbs_armature_v: float
    prbs_friction_v: float
    step_test_k: float | None = None
    step_test_q_v: float | None = None
    gid_times_step_k: float | None = None
    identified_over_gid_step_k: float | None = None
    step_friction_v: float | None = None

    json_omit_none = (
        "step_test_k",
        "step_test_q_v",
        "gid_times_step_k",
        "identified_over_gid_step_k",
        "step_friction_v",
    )


def _relative(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None else a / b - 1.0


def time_constant_errors(result: IdentificationResult) -> TimeConstantErrors:
    """Relative errors of T3, T4 against the twin's linear model and the thesis.

    Parameters
    ----------
    result : IdentificationResult
        One joint's identification.

    Returns
    -------
    TimeConstantErrors
        ``T/T_ref − 1`` for each pair.
    """
    lin, th, f = result.linearised, result.thesis, result.form
    return TimeConstantErrors(
        T3_vs_twin=_relative(f.T3, lin.T3),
        T4_vs_twin=_relative(f.T4, lin.T4),
        T3_vs_thesis=_relative(f.T3, th["T3"]),
        T4_vs_thesis=_relative(f.T4, th["T4"]),
    )


def gain_comparison(result: IdentificationResult) -> GainComparison:
    """Identified k against G_id × step-test k and the linear k; friction voltages.

    Parameters
    ----------
    result : IdentificationResult
        One joint's identification.

    Returns
    -------
    GainComparison
        The gains, their ratios and the voltage the friction takes from each drive.
    """
    lin = result.linearised
    g_id = lin.identification_gain
    ratio = result.form.k / lin.k
    drive = g_id * abs(result.settings.level_v)
    # The amplifier clips G_id·V1 at its saturations (analog board): the armature then
    # sees less than the DAC code says, and the gain falls by the clipping too.
    sat = result.record.twin_parameters.get("saturation_v")
    if sat:
        armature = 0.5 * (min(drive, abs(sat[0])) + min(drive, abs(sat[1])))
    else:
        armature = drive
    step = {}
    if result.step_test_k is not None:
        from lab.characterise import THESIS_STEP_VOLTAGE

        q = THESIS_STEP_VOLTAGE[result.joint]
        step = {
            "step_test_k": result.step_test_k,
            "step_test_q_v": q,
            "gid_times_step_k": g_id * result.step_test_k,
            "identified_over_gid_step_k": result.form.k / (g_id * result.step_test_k),
            "step_friction_v": q * (1.0 - result.step_test_k / lin.motor_k),
        }
    return GainComparison(
        k_identified=result.form.k,
        k_linearised=lin.k,
        identified_over_linearised=ratio,
        prbs_drive_v=drive,
        prbs_saturation_v=None if not sat else [abs(sat[0]), abs(sat[1])],
        prbs_drive_clipped=bool(armature < drive),
        prbs_armature_v=armature,
        prbs_friction_v=armature - drive * ratio,
        **step,
    )


def dead_space_note(result: IdentificationResult) -> str:
    """One paragraph: how far the dead-space moved the gain, and why.

    Parameters
    ----------
    result : IdentificationResult
        One joint's identification.

    Returns
    -------
    str
        The note (gains, voltages in V, shares in per cent).
    """
    g = gain_comparison(result)
    text = (
        f"identified k = {g.k_identified:.4g} is"
        f" {100 * g.identified_over_linearised:.1f}%"
        f" of the twin's linear k = {g.k_linearised:.4g}: moving under the PRBS drive"
        f" of ±{g.prbs_armature_v:.3g} V the joint behaves as if dry friction (the"
        f" dead-space) took {g.prbs_friction_v:.3g} V of it."
    )
    if g.prbs_drive_clipped:
        text += _clipping_note(g, result.linearised.identification_gain)
    if g.step_test_k is not None:
        text += (
            f" The step test drives with Q = {g.step_test_q_v:.4g} V and loses"
            f" {g.step_friction_v:.3g} V, so its k = {g.step_test_k:.4g} is"
            f" {100 * (1 - g.step_test_k / result.linearised.motor_k):.1f}% below"
            f" linear; identified/(G_id·k_step) = {g.identified_over_gid_step_k:.3f}."
            " The two gains differ because the friction's share of the drive differs"
            " between the experiments (and with position along the range)."
        )
    return text


def _clipping_note(g: GainComparison, identification_gain: float) -> str:
    """The warning sentence of a PRBS drive beyond the amplifier's saturation."""
    qp, qn = g.prbs_saturation_v
    return (
        f" Warning: the PRBS asks for ±{g.prbs_drive_v:.3g} V (G_id × V1), beyond"
        f" the amplifier's saturation (+{qp:.4g} / −{qn:.4g} V), so the armature saw"
        f" ±{g.prbs_armature_v:.3g} V: the record is not linear in the DAC code and"
        f" the gain is {100 * (1 - g.prbs_armature_v / g.prbs_drive_v):.0f}%"
        f" lower from the clipping alone; a level up to"
        f" {min(qp, qn) / identification_gain:.3g} V keeps it linear."
    )


def warnings(result: IdentificationResult) -> list[str]:
    """Everything the user should not miss: the split, the residuals, the data.

    Parameters
    ----------
    result : IdentificationResult
        One joint's identification.

    Returns
    -------
    list of str
        One sentence per warning, the black-box assessment's first.
    """
    out = list(result.assessment.warnings) if result.assessment is not None else []
    if result.assessment is None:
        out.append("the reported model has no real T3, T4: no intervals")
    if result.record.stopped_by_limit:
        out.append(
            f"the output limit stopped the record at {result.record.samples} of "
            f"{result.record.requested_samples} samples"
        )
    if gain_comparison(result).prbs_drive_clipped:
        out.append("the PRBS drive is clipped by the amplifier (see the dead-space note)")
    out.extend(_greybox_warnings(result))
    fv = result.fresh_validation
    if fv is not None and fv.fit_percent < result.validation.fit_percent - 5.0:
        out.append(
            f"the model fits the fresh record {fv.fit_percent:.1f} % against "
            f"{result.validation.fit_percent:.1f} % on its own: it does not generalise"
        )
    return out


def _greybox_warnings(result: IdentificationResult) -> list[str]:
    """The grey-box's warnings: its residual tests, its verdict on the black-box's k, T3,
    T4 and the record's visit to the tight spot."""
    gb = result.greybox
    if gb is None:
        return []
    out = []
    if not (gb.residuals.autocorrelation_ok and gb.residuals.cross_correlation_ok):
        out.append(
            "grey-box residuals fail the 99 % whiteness or input-correlation test: the "
            "physical model misses part of this plant (or the fit stopped in a local "
            "minimum); its intervals may not hold the plant's k, T3, T4 — read them as "
            "indicative (docs/decisions.md#identification-coverage)"
        )
    disagree = blackbox_against_greybox(result)
    if disagree:
        names = ", ".join(name for name, _ in disagree)
        shifts = ", ".join(f"{name} {100 * d:+.0f} %" for name, d in disagree)
        out.append(
            f"black-box {names} unreliable: {shifts} from the grey-box's, outside its 95 % "
            "intervals — read them from the grey-box (the black-box's model class has no "
            "dry friction)"
        )
    ts = gb.tight_spot
    if ts is not None and ts.entered:
        out.append(
            f"the record took the joint to {ts.lo_rad:.3f}..{ts.hi_rad:.3f} rad, "
            f"{100 * ts.share:.0f} % of its samples where the model's static friction "
            f"rises with position (to {ts.highest_v:.3g} V against {ts.base_v:.3g} V): "
            "the grey-box follows the MJCF's profile of it, the black-box cannot; if "
            "the arm's tight spot differs from the model's, expect a bias — another "
            "PRBS rotation or a start further from that spot avoids it"
        )
    return out


def blackbox_against_greybox(result: IdentificationResult) -> list[tuple[str, float]]:
    """The black-box's k, T3, T4 that lie outside the grey-box's 95 % intervals and differ
    from the grey-box's value by more than ``BLACKBOX_DISAGREE`` (a difference the
    intervals resolve but a user need not act on is not warned).

    Parameters
    ----------
    result : IdentificationResult
        One joint's identification.

    Returns
    -------
    list of (str, float)
        Each such parameter's name and its relative difference from the grey-box's; none
        without both models.
    """
    gb, f = result.greybox, result.form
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
