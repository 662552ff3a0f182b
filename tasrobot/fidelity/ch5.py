"""Chapter 5's items: the model analysis, the step tests, the designs and the inertia (ch. 5).

Eqs 5.1-2a/b on eqs 4.7-1..3; Tables 5.2-1..5.2-3 and 5.3-1 (the calibration's
directional figures); Fig. 5.3-3's "within 8 %" (the loop model with Vd against Table
5.3-1); §5.3's and Table 5.4-1's minimum gains and Table 5.5-1's errors from eqs 5.3-1 and
5.4-1; Tables 5.5-2/5.5-4's margins, 5.5-3/5.5-5's simulated steps (the loop model) and
5.5-6's measured steps (the twin); §5.5's comparison and negative steps; §5.6 on the body
(eqs 5.6-1/5.6-2, and the twin), the shoulder (Fig. 5.6-2, the twin) and the elbow.
"""

from __future__ import annotations

import math

import thesis
from tasrobot.fidelity import ch5_design, sources
from tasrobot.fidelity.item import Band, Item, item

__all__ = ["eq_5_1_2", "PARTS"]

J = thesis.DC_JOINTS
_CAL = "tasrobot calibrate --check"
_DESIGN = "tasrobot design --joint {j}"
_CLAIM = Band("equal", 0.0, "thesis", "a claim holds or not")
_DIRS = (("up", "pos", "+5 V"), ("down", "neg", "−5 V"))


def _cal_band(fig: dict) -> Band:
    return Band("abs", fig["scale"], "calibration", f"the calibration's band for {fig['key']}")


def _cal_item(key: str, label: str, section: str, ref: str, fig: dict, errata=None) -> Item:
    """An item of one of `sources.calibration_figures`: its twin value, unit and band."""
    unit, twin, band = fig["unit"], fig["twin"], _cal_band(fig)
    return item(key, label, section, unit, ref, twin, band, _CAL, errata=errata)


def eq_5_1_2(joint: str, printed: bool = False) -> tuple[float, float]:
    """Eqs 5.1-2a/b's imbalance on the thesis's eq. 4.7-1..3 model of a joint.

    Condition (i) as Appendix C's case 2 gives it (b2 = 0: F1 = (a2 F2 + a3 F3) T); the
    text prints a2 and a3 the other way round (docs/thesis-errata.md#eq-5-1-2a), which
    ``printed=True`` evaluates.

    Parameters
    ----------
    joint
        A DC joint.
    printed
        Evaluate condition (i) as printed.

    Returns
    -------
    tuple of float
        (lhs - rhs)/lhs of conditions (i) and (ii) at eq. 4.7-5's interval; both 0 when
        the model has no zeros.
    """
    m, dt = thesis.EQ_4_7_DISCRETE[joint], thesis.EQ_4_7_CONVERSION_DT_S
    b1, b2, b3 = m.num
    c2, c3 = m.poles[1], m.poles[2]
    f1 = (b1 + b2 + b3) / ((c2 - 1) * (c3 - 1))
    f2 = (b1 * c2**2 + b2 * c2 + b3) / ((c2 - 1) ** 2 * (c2 - c3))
    f3 = (b1 * c3**2 + b2 * c3 + b3) / ((c3 - 1) ** 2 * (c3 - c2))
    a2, a3 = -math.log(c2) / dt, -math.log(c3) / dt
    w2, w3 = (a3, a2) if printed else (a2, a3)
    first = (f1 - (w2 * f2 + w3 * f3) * dt) / f1
    second = ((a2 + a3) * f1 - a2 * a3 * (f2 + f3) * dt) / ((a2 + a3) * f1)
    return float(first), float(second)


def _eq_5_1_2_items() -> list[Item]:
    out = []
    for j in J:
        first, second = eq_5_1_2(j)
        for tag, value in (("a", first), ("b", second)):
            out.append(
                item(
                    f"ch5.eq-5-1-2{tag}.{j}",
                    f"{j}: eq. 5.1-2{tag} nearly holds on eq. 4.7-{1 + J.index(j)} "
                    f"(imbalance {100 * value:.2g} %"
                    + (f"; as printed {100 * eq_5_1_2(j, True)[0]:.3g} %)" if tag == "a" else ")"),
                    f"eq. 5.1-2{tag}",
                    "",
                    "SECTION_5_1_ZEROS_SMALL",
                    0 < abs(value) < 0.10,
                    Band("equal", 0.0, "project", "'small' read as an imbalance under 10 %"),
                    "tasrobot fidelity --only 5",
                    errata="thesis-errata.md#eq-5-1-2a",
                )
            )
    return out


def _directional() -> list[Item]:
    cal, out = sources.calibration_figures(), []
    table = (
        (
            "slope",
            "Table 5.2-1",
            "TABLE_5_2_1_SLOPES.{j}.{d}",
            "linear-portion slope",
            None,
        ),
        (
            "step_overshoot",
            "Table 5.2-1",
            "TABLE_5_2_1_OVERSHOOT_PCT.{j}.{d}",
            "overshoot",
            "thesis-errata.md#table-5-2-1-overshoot",
        ),
        ("k", "Table 5.2-2", "TABLE_5_2_2_K.{j}.{d}", "velocity constant", None),
        (
            "simulated_slope",
            "Table 5.2-3",
            "TABLE_5_2_3_SLOPES.{j}.{d}",
            "simulated slope (loop model)",
            None,
        ),
        (
            "simulated_overshoot",
            "Table 5.2-3",
            "TABLE_5_2_3_OVERSHOOT_PCT.{j}.{d}",
            "simulated overshoot (loop model)",
            None,
        ),
    )
    for j in J:
        for name, section, ref, label, errata in table:
            for key, d, step in _DIRS:
                fig = cal[f"{name}.{j}.{key}"]
                key_j = f"ch5.{section.split()[1]}.{name}.{j}.{key}"
                label_j = f"{j}: {label}, {step} step"
                out.append(_cal_item(key_j, label_j, section, ref.format(j=j, d=d), fig, errata))
    return out


def _ramp_linearity() -> list[Item]:
    out = []
    for j in J:
        for key, d, step in _DIRS:
            st = sources.fixture_step(j, 5.0 if key == "up" else -5.0)
            out.append(
                item(
                    f"ch5.table-5-2-1.line-slope.{j}.{key}",
                    f"{j}: linear-portion slope read as a straight line through 10-90 % of the "
                    f"{step} step (the steepest stretch reads {st['ramp']:.3g} V/s; the speed "
                    f"dips {100 * st['dip']:.0f} % on the way)",
                    "Table 5.2-1",
                    "V/s",
                    f"TABLE_5_2_1_SLOPES.{j}.{d}",
                    st["line"],
                    Band("rel", 0.05, "calibration", "the calibration's 5 % band for k = slope/Q"),
                    f"tasrobot step --joint {j} --volts {'5' if key == 'up' else '-5'} --fixture",
                    errata="thesis-errata.md#negative-ramp-linearity",
                )
            )
    return out


def _saturation() -> list[Item]:
    from twin.analog_board import AnalogBoard

    board, out = AnalogBoard(), []
    band = Band("abs", 1e-9, "MJCF", "the board's default saturations are Table 5.2-2's")
    for i, j in enumerate(J):
        ch = board.channels[i]
        for d, v in (("pos", ch.sat_pos_v), ("neg", ch.sat_neg_v)):
            out.append(
                item(
                    f"ch5.table-5-2-2.saturation.{j}.{d}",
                    f"{j}: amplifier saturation, {'+' if d == 'pos' else '−'}Q magnitude",
                    "Table 5.2-2",
                    "V",
                    f"SATURATION_V.{j}.{d}",
                    v,
                    band,
                    "tasrobot info",
                )
            )
        out.append(
            item(
                f"ch5.table-5-2-2.modelled-k.{j}",
                f"{j}: modelled velocity constant against eq. 4.7-5's printed gain",
                "Table 5.2-2",
                "V/s/V",
                f"TABLE_5_2_2_MODELLED_K.{j}",
                thesis.EQ_4_7_5_CONTINUOUS[j].k_printed,
                Band("abs", 5e-4, "thesis", "the two print three digits"),
                "tasrobot fidelity --only 5",
                errata="thesis-errata.md#identified-body-k",
            )
        )
    return out


#: Table 5.3-1's figures of a joint in the normal position: (item, calibration figure,
#: what it is, thesis ref).
_GRAVITY = (
    ("slope", "gravity_slope", "slope in the normal position", "TABLE_5_3_1_SLOPES.{j}.{d}"),
    ("vd", "Vd", "gravity's equivalent voltage Vd", "DISTURBANCE_V.{j}.{d}"),
)


def _gravity() -> list[Item]:
    cal, out = sources.calibration_figures(), []
    for j in ("shoulder", "elbow"):
        errata = "thesis-errata.md#table-5-3-1-elbow" if j == "elbow" else None
        for key, d, step in _DIRS:
            for name, figure, what, ref in _GRAVITY:
                fig = cal[f"{figure}.{j}.{key}"]
                key_j, label = f"ch5.table-5-3-1.{name}.{j}.{key}", f"{j}: {what}, {step} step"
                out.append(
                    _cal_item(key_j, label, "Table 5.3-1", ref.format(j=j, d=d), fig, errata)
                )
    return out


def _fig_5_3_3() -> list[Item]:
    out = []
    for j in ("shoulder", "elbow"):
        for key, d, step in _DIRS:
            volts = 5.0 if key == "up" else -5.0
            predicted = sources.model_step(j, False, volts)["ramp_slope_v_per_s"]
            actual = getattr(thesis.TABLE_5_3_1_SLOPES[j], d)
            out.append(
                item(
                    f"ch5.fig-5-3-3.{j}.{key}",
                    f"{j}: the bare loop model's slope with Vd against Table 5.3-1's, {step} step "
                    f"(predicted {predicted:.3g} V/s, actual {actual:g} V/s)",
                    "Fig. 5.3-3",
                    "",
                    "SECTION_5_3_SLOPE_ACCURACY",
                    abs(predicted - actual) / abs(actual),
                    Band("max", 0.0, "thesis", "'accurate to within 8%'"),
                    f"tasrobot design --joint {j} --lag 0 0",
                    errata="thesis-errata.md#table-5-3-1-elbow" if j == "elbow" else None,
                )
            )
    return out


def _gains_and_errors() -> list[Item]:
    chars, out = sources.characterised(), []
    tol = thesis.SECTION_5_3_ERROR_TOLERANCE_DEG
    whole = Band("abs", 0.5, "thesis", "gains printed as whole numbers")
    for j in ("shoulder", "elbow"):
        vd = max(abs(thesis.DISTURBANCE_V[j].pos), abs(thesis.DISTURBANCE_V[j].neg))
        out.append(
            item(
                f"ch5.s5-3.min-gain.{j}",
                f"{j}: minimum gain for Vd within 1° (eq. 5.3-1, Table 5.3-1's larger Vd)",
                "§5.3",
                "",
                f"SECTION_5_3_MIN_GAIN.{j}",
                vd / (thesis.DEAD_SPACE[j].kb_v_per_deg * tol),
                whole,
                "tasrobot design --joint " + j,
            )
        )
    for j in J:
        out += _joint_gain_items(j, chars[j]["pot_v_per_deg"], whole)
    return out


def _joint_gain_items(j: str, kb_twin: float, whole: Band) -> list[Item]:
    """Table 5.4-1's D, Kb and minimum gain and Table 5.5-1's errors of one joint."""
    tol = thesis.SECTION_5_3_ERROR_TOLERANCE_DEG
    ds = thesis.DEAD_SPACE[j]
    cmd = "tasrobot design --joint " + j
    cal = sources.calibration_figures()
    return [
        item(
            f"ch5.table-5-4-1.d.{j}",
            f"{j}: dead-space voltage D (largest breakaway)",
            "Table 5.4-1",
            "V",
            f"DEAD_SPACE.{j}.deadspace_v",
            cal[f"D.{j}"]["twin"],
            _cal_band(cal[f"D.{j}"]),
            "tasrobot info",
        ),
        item(
            f"ch5.table-5-4-1.kb.{j}",
            f"{j}: feedback constant Kb",
            "Table 5.4-1",
            "V/deg",
            f"DEAD_SPACE.{j}.kb_printed_v_per_deg",
            kb_twin,
            Band("abs", 5e-5, "thesis", "printed to five digits"),
            "tasrobot info",
            errata="thesis-errata.md#kb-body",
        ),
        item(
            f"ch5.table-5-4-1.min-gain.{j}",
            f"{j}: minimum gain for D within 1° (eq. 5.4-1 at the twin's Kb)",
            "Table 5.4-1",
            "",
            f"TABLE_5_4_1_MIN_GAIN.{j}",
            ds.deadspace_v / (kb_twin * tol),
            whole,
            cmd,
            errata="thesis-errata.md#min-gain-36",
        ),
    ] + _table_5_5_1_items(j, kb_twin)


def _table_5_5_1_items(j: str, kb_twin: float) -> list[Item]:
    """Table 5.5-1's errors of one joint from eqs 5.3-1 and 5.4-1 at the twin's Kb."""
    a = thesis.AMPLIFIER_GAIN[j]
    vd = max(abs(thesis.DISTURBANCE_V[j].pos), abs(thesis.DISTURBANCE_V[j].neg))
    e2, e1 = thesis.DEAD_SPACE[j].deadspace_v / (a * kb_twin), vd / (a * kb_twin)
    err = Band("abs", 0.01, "thesis", "errors printed to 0.01°")
    cmd = "tasrobot design --joint " + j
    return [
        item(
            f"ch5.table-5-5-1.e2.{j}",
            f"{j}: dead-space error ε2 = D/(A Kb) at Table 5.5-1's A",
            "Table 5.5-1",
            "deg",
            f"TABLE_5_5_1_ERRORS_DEG.{j}.deadspace_error_deg",
            e2,
            err,
            cmd,
        ),
        item(
            f"ch5.table-5-5-1.e1.{j}",
            f"{j}: disturbance error ε1 = Vd/(A Kb), Table 5.3-1's larger Vd",
            "Table 5.5-1",
            "deg",
            f"TABLE_5_5_1_ERRORS_DEG.{j}.disturbance_error_deg",
            e1,
            err,
            cmd,
        ),
        item(
            f"ch5.table-5-5-1.total.{j}",
            f"{j}: total ε1 + ε2",
            "Table 5.5-1",
            "deg",
            f"TABLE_5_5_1_ERRORS_DEG.{j}.total_error_deg",
            e1 + e2,
            err,
            cmd,
        ),
    ]


def _steady_state() -> list[Item]:
    cal, out = sources.calibration_figures(), []
    for j in J:
        for key, _d, step in _DIRS:
            out.append(
                item(
                    f"ch5.s5-3.steady-state.{j}.{key}",
                    f"{j}: the twin's steady-state error after a compensated {step} step",
                    "§5.3",
                    "deg",
                    "SECTION_5_3_ERROR_TOLERANCE_DEG",
                    abs(cal[f"steady_state.{j}.{key}"]["twin"]),
                    Band("max", 0.0, "thesis", "the error tolerance 'about 1 degree'"),
                    f"tasrobot step --joint {j} --volts {'5' if key == 'up' else '-5'}",
                )
            )
        down = cal[f"steady_state.{j}.down"]["twin"]
        out.append(
            item(
                f"ch5.s5-5.negative-step-stable.{j}",
                f"{j}: the compensated −5 V step settles (steady state within 1°)",
                "§5.5",
                "",
                "SECTION_5_5_NEGATIVE_STEPS_STABLE",
                abs(down) <= thesis.SECTION_5_3_ERROR_TOLERANCE_DEG,
                _CLAIM,
                f"tasrobot step --joint {j} --volts -5",
            )
        )
    return out


#: The chapter's item groups in its order (`tasrobot.fidelity.chapter_items` runs them).
PARTS = (
    _eq_5_1_2_items,
    _directional,
    _ramp_linearity,
    _saturation,
    _gravity,
    _fig_5_3_3,
    _gains_and_errors,
    _steady_state,
    *ch5_design.PARTS,
)
