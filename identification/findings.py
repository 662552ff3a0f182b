"""What one joint's identification tells its user beside the figures (thesis §4.7, §5.2).

* :func:`time_constant_errors` — the reported T3, T4 against the twin's linear model and
  the thesis's converted eqs 4.7-5;
* :func:`gain_comparison` and :func:`dead_space_note` — the identified k against the
  linear k and G_id × the step test's k (Table 5.2-2), and the drive the dry friction
  (the dead-space) takes from each experiment;
* :func:`warnings` — everything the user should not miss, each naming the model
  (black-box or grey-box) and the figures it is about, no two saying the same: a record
  stopped by the output limit, a clipped drive, the black-box's figures the grey-box's
  intervals exclude (:func:`blackbox_against_greybox`) or its residual tests put in
  doubt, the T3/T4 split, a complex pole pair (:mod:`identification.second_order`), the
  grey-box's residual tests (:func:`greybox_residuals`), the body's tight spot, a fresh
  record of another plant and a model that does not generalise
  (docs/decisions.md#identification-warnings).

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
    "greybox_residuals",
    "FIGURE_NAMES",
]

#: A black-box k, T3, T4, T3+T4 or T3·T4 this far (relative) from the grey-box's, and
#: outside its 95 % interval, is warned as unreliable
#: (docs/decisions.md#identification-split-warning).
BLACKBOX_DISAGREE = 0.02
#: The figures of the second-order form, as the warnings name them.
FIGURE_NAMES = {"k": "k", "T3": "T3", "T4": "T4", "T3_plus_T4": "T3+T4", "T3_times_T4": "T3*T4"}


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
        The identification whose T3 and T4 are compared (its reported form, the
        twin's linear model and the thesis's converted values).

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
        The identification whose k is compared (its record's saturations, its
        settings' level and its step test, if one ran).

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
        The identification the note is on (its gains, drive, saturations and step
        test).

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
    """Everything the user should not miss, one claim per sentence (module docstring).

    Parameters
    ----------
    result : IdentificationResult
        The identification to warn about.

    Returns
    -------
    list of str
        One sentence per warning: the record's, the black-box's, the grey-box's, the
        fresh data's.
    """
    out = _record_warnings(result)
    out.extend(_blackbox_warnings(result))
    out.extend(_greybox_warnings(result))
    out.extend(_fresh_warnings(result))
    return out


def _record_warnings(result: IdentificationResult) -> list[str]:
    """A model that is not the record's plant, a record cut short by the output limit, a
    drive clipped by the amplifier."""
    out = _provenance_warnings(result)
    gb = result.greybox is not None
    if result.record.stopped_by_limit:
        models = "black-box and grey-box" if gb else "black-box"
        out.append(
            f"the output limit stopped the record at {result.record.samples} of "
            f"{result.record.requested_samples} samples: the {models} k, T3+T4 and T3*T4 "
            "rest on the shorter record"
        )
    if gain_comparison(result).prbs_drive_clipped:
        tail = "; the grey-box models the clip" if gb else ""
        out.append(
            "black-box k low from the clipped PRBS drive (the amplifier saturates, see the "
            f"dead-space note){tail}"
        )
    return out


def _provenance_warnings(result: IdentificationResult) -> list[str]:
    """``--model`` is not the plant the record names: the grey-box holds R, K, N, the pot
    gain and the board of the model, the linear column is the record's plant."""
    from identification.saved import record_plant, same_model

    given = (result.model_parameters or {}).get("model_path")
    named = record_plant(result.record)
    if given is None or same_model(given, named) is not False:
        return []
    who = (
        "grey-box fixed R, K, N, pot gain and board are the model's"
        if result.greybox is not None
        else "the black-box's linear column is the record's plant, no grey-box ran to use it"
    )
    return [f"--model {given} is not the plant the record names ({named}): {who}"]


def _blackbox_warnings(result: IdentificationResult) -> list[str]:
    """The black-box's figures the grey-box excludes or its residuals put in doubt, its
    T3/T4 split and its complex alternative (one sentence each, none repeating)."""
    a = result.assessment
    so = (result.second_order or {}).get("blackbox")
    if a is None:
        return ["black-box poles complex: no T3, T4 and no intervals"]
    white = a.residuals.autocorrelation_ok and a.residuals.cross_correlation_ok
    failed = [
        name
        for name, ok in (
            ("whiteness", a.residuals.autocorrelation_ok),
            ("input-residual", a.residuals.cross_correlation_ok),
        )
        if not ok
    ]
    resid = f"its residuals fail the {' and '.join(failed)} test (99 %)" if failed else ""
    disagree = blackbox_against_greybox(result)
    out = []
    if disagree:
        names = ", ".join(FIGURE_NAMES[n] for n, _ in disagree)
        shifts = ", ".join(f"{FIGURE_NAMES[n]} {100 * d:+.0f} %" for n, d in disagree)
        out.append(
            f"black-box {names} unreliable: {shifts} from the grey-box's, outside the "
            f"grey-box's 95 % intervals ({_class_lacks(result)})" + (f"; {resid}" if resid else "")
        )
    elif resid:
        advice = (
            "the grey-box's intervals hold them"
            if result.greybox is not None
            else "run --method both for the friction-aware grey-box"
        )
        out.append(
            "black-box k, T3, T4, T3+T4, T3*T4 may carry a bias its intervals do not show: "
            f"{resid}, so its class misses part of the plant; {advice}"
        )
    if so is not None and white and not disagree:
        out.extend(_split_warning("black-box", so, a.uncertainty.log_t_correlation))
    if a.complex_better:
        out.append(
            "black-box T3, T4: a free second-order denominator fits this record better "
            "with complex poles, so the two time constants are an artefact of the model "
            "class; its T3+T4 and T3*T4 describe the pair"
        )
    return out


#: A grey-box Coulomb level above this share of the PRBS armature drive is dry friction
#: the black-box's class leaves out (a frictionless plant's fit lands far below it).
FRICTION_SHARE = 0.01


def _class_lacks(result: IdentificationResult) -> str:
    """What the black-box's class lacks that the grey-box found on this record: a complex
    pole pair (the class has real poles only) and dry friction (a Coulomb level above
    ``FRICTION_SHARE`` of the drive)."""
    gb, so = result.greybox, (result.second_order or {}).get("greybox")
    lacks = []
    if so is not None and so.complex_poles:
        lacks.append("real poles only, the grey-box's are a complex pair")
    fc = gb.parameters["coulomb_v"].value
    if fc > FRICTION_SHARE * gain_comparison(result).prbs_armature_v:
        lacks.append(f"no dry friction, the grey-box's Coulomb level is {fc:.3g} V")
    if not lacks:
        return "the black-box's class misses part of this plant"
    return "the black-box's class has " + "; ".join(lacks)


def _split_warning(model: str, so, correlation: float | None = None) -> list[str]:
    """The T3/T4 split of ``model``'s second-order form not resolved: their intervals
    overlap or ln T3, ln T4 are correlated beyond the limit; gives the sum and product
    with their intervals (it vouches for nothing)."""
    from identification.uncertainty import CORRELATION_LIMIT

    t3, t4 = so.interval("T3"), so.interval("T4")
    if so.complex_poles or t3 is None or t4 is None:
        return []
    overlap = t3.ci95[1] >= t4.ci95[0]
    tied = correlation is not None and abs(correlation) > CORRELATION_LIMIT
    if not (overlap or tied):
        return []
    why = (
        "their 95 % intervals overlap" if overlap else f"ln T3, ln T4 correlated {correlation:+.3f}"
    )
    return [
        f"{model} T3, T4 not separately identifiable ({why}): the record determines "
        f"{_figure(so, 'T3_plus_T4', 's')} and {_figure(so, 'T3_times_T4', 's^2')}"
    ]


def _figure(so, key: str, unit: str) -> str:
    """``T3+T4 = v s [lo, hi]`` of a second-order form."""
    iv = so.interval(key)
    value = getattr(so, key)
    text = f"{FIGURE_NAMES[key]} = {value:.4g} {unit}"
    return text if iv is None else text + f" [{iv.ci95[0]:.4g}, {iv.ci95[1]:.4g}]"


def _greybox_warnings(result: IdentificationResult) -> list[str]:
    """The grey-box's complex pair or unresolved split, its residual tests and the
    record's visit to the tight spot."""
    gb = result.greybox
    if gb is None:
        return []
    out = []
    so = (result.second_order or {}).get("greybox")
    if so is not None and so.complex_poles:
        wn, zeta = so.interval("wn"), so.interval("zeta")
        ivs = (
            ""
            if wn is None
            else (
                f" (95 %: wn [{wn.ci95[0]:.4g}, {wn.ci95[1]:.4g}], "
                f"zeta [{zeta.ci95[0]:.3g}, {zeta.ci95[1]:.3g}])"
            )
        )
        out.append(
            f"grey-box poles a complex pair: wn = {so.wn:.4g} rad/s, zeta = {so.zeta:.3f}"
            f"{ivs}; grey-box T3, T4 do not exist, its "
            f"{_figure(so, 'T3_plus_T4', 's')} and {_figure(so, 'T3_times_T4', 's^2')}"
        )
    elif so is not None:
        out.extend(_split_warning("grey-box", so))
    if not greybox_residuals(result):
        out.append(
            "grey-box k, T3+T4, T3*T4 intervals may not hold the plant: its increment "
            "residuals fail the 99 % whiteness or input-correlation test, so the physical "
            "model misses part of this plant (or the fit stopped in a local minimum) "
            "(docs/decisions.md#identification-coverage)"
        )
    ts = gb.tight_spot
    if ts is not None and ts.entered:
        out.append(
            f"grey-box k, T3+T4, T3*T4 rest on the MJCF's tight spot: the record took the "
            f"joint to {ts.lo_rad:.3f}..{ts.hi_rad:.3f} rad, {100 * ts.share:.0f} % of its "
            f"samples where the static friction rises with position (to {ts.highest_v:.3g} V "
            f"against {ts.base_v:.3g} V); an arm whose tight spot differs biases them, the "
            "black-box cannot follow it at all — another PRBS rotation or a start further "
            "from that spot avoids it"
        )
    return out


def greybox_residuals(result: IdentificationResult) -> bool:
    """Do the grey-box's increment residuals pass the residual tests the black-box's pass
    (:func:`identification.assess.assess_blackbox`'s: the ADC's quantisation whitened,
    99 %)? The grey-box's own position residual of an integrating plant is coloured by
    any small error and is no test (docs/decisions.md#identification-warnings).

    Parameters
    ----------
    result : IdentificationResult
        One joint's identification with a grey-box fit.

    Returns
    -------
    bool
        True when both tests pass (True without a grey-box).
    """
    import numpy as np

    from identification import assess
    from identification import uncertainty as unc

    gb = result.greybox
    if gb is None:
        return True
    x = result.record.input_codes.astype(float)
    y = result.record.output_codes.astype(float)
    e = np.diff(y) - np.diff(gb.simulated)
    v, _ = assess.whiten_ma1(e)
    order = assess.quantiser_order(e.size)
    w = assess.whiten_quantised(v, gb.simulated - gb.simulated[0], order)
    ra = unc.residual_analysis(w, x[order:-1], cross_residual=e[order:])
    return bool(ra.autocorrelation_ok and ra.cross_correlation_ok)


def _fresh_warnings(result: IdentificationResult) -> list[str]:
    """A fresh record of another plant; a black-box whose prediction fit falls on fresh
    data by more than the margin (docs/decisions.md#identification-fresh-fit)."""
    from identification.fresh_validation import GENERALISATION_MARGIN

    fv = result.fresh_validation
    if fv is None:
        return []
    out = []
    if fv.same_plant is False:
        models = "black-box and grey-box" if fv.greybox_fresh is not None else "black-box"
        out.append(
            f"{models} fresh-data fits are on a record of another plant "
            f"({fv.fresh_plant}) than the estimation record's ({fv.estimation_plant}): "
            "they validate nothing about this one"
        )
    # The verdict is the black-box's alone: the grey-box has no predictor of its own (its
    # friction state is not measured), and the linear model it implies leaves out the
    # friction it fitted (docs/decisions.md#identification-fresh-fit).
    fresh, own = fv.blackbox_fresh, fv.blackbox_own
    if fresh.prediction < own.prediction - GENERALISATION_MARGIN:
        out.append(
            f"black-box {fv.horizon}-step prediction fit {fresh.prediction:.1f} % on the "
            f"fresh record against {own.prediction:.1f} % on its own: the black-box does "
            "not generalise"
        )
    return out


def blackbox_against_greybox(result: IdentificationResult) -> list[tuple[str, float]]:
    """The black-box's figures (k, T3, T4, T3+T4, T3·T4) that lie outside the grey-box's
    95 % intervals and differ from the grey-box's value by more than
    ``BLACKBOX_DISAGREE`` (a difference the intervals resolve but a user need not act on
    is not warned). T3 and T4 are compared only when both models have real poles.

    Parameters
    ----------
    result : IdentificationResult
        The identification whose black-box is compared with its grey-box.

    Returns
    -------
    list of (str, float)
        Each such figure's key and its relative difference from the grey-box's; none
        without both models or without the grey-box's intervals.
    """
    forms = result.second_order or {}
    bb, gb = forms.get("blackbox"), forms.get("greybox")
    if bb is None or gb is None or gb.intervals is None:
        return []
    out = []
    for key in ("k", "T3", "T4", "T3_plus_T4", "T3_times_T4"):
        value, iv = getattr(bb, key), gb.interval(key)
        if value is None or iv is None:
            continue
        d = value / iv.value - 1.0
        if abs(d) > BLACKBOX_DISAGREE and not iv.contains(value):
            out.append((key, d))
    return out
