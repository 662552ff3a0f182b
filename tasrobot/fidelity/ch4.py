"""Chapter 4's items: the PRBS, the §4.5 pose, the §4.7 identification and its conversion.

The PRBS's period (§4.4), the identification pose's inertia (§4.5), the records'
lengths, the identified poles and time constants on the twin, the estimator's P and
refinement (§4.7), Fig. 4.7-1's variations and Fig. 4.7-2's drifts on the twin's own
record, and eqs 4.7-5a..c recomputed from eqs 4.7-1..3 by Appendix C
(`identification.d2c`).
"""

from __future__ import annotations

import numpy as np

import thesis
from tasrobot.fidelity import sources
from tasrobot.fidelity.item import Band, Item, item

__all__ = ["conversion", "drift_share", "PARTS", "variation_ratio"]

_IDENTIFY = "tasrobot identify --joint {j}"
_CALIBRATE = "tasrobot calibrate --check"
_CLAIM = Band("equal", 0.0, "thesis", "a claim holds or not")


def _prbs() -> list[Item]:
    from identification.prbs import register_states

    states = register_states()
    period = len({tuple(s) if np.ndim(s) else int(s) for s in states})
    return [
        item(
            "ch4.s4-4.period",
            "distinct register states of the PRBS generator before it repeats",
            "§4.4",
            "bits",
            "SECTION_4_4_PRBS.period",
            period,
            Band("equal", 0.0, "thesis", "a maximal-length sequence's period is exact"),
            "python -m identification.prbs",
        ),
        item(
            "ch4.s4-4.stages",
            "the generator's stages (log2(period + 1))",
            "§4.4",
            "",
            "SECTION_4_4_PRBS.stages",
            int(round(np.log2(period + 1))),
            Band("equal", 0.0, "thesis", "a count"),
            "python -m identification.prbs",
        ),
    ]


def pose_fraction(joint: str) -> float:
    """Where the identification pose's inertia lies between the joint's extremes.

    The pose is the one §4.7's experiment holds (every joint at mid-range, the wrist at
    its reference); the extremes are over the outer joints' ranges (for the body the
    shoulder and elbow, the shoulder the elbow, the elbow the pitch).

    Parameters
    ----------
    joint
        The DC joint whose inertia the pose sets (``body``, ``shoulder`` or ``elbow``).

    Returns
    -------
    float
        (I_pose - I_min) / (I_max - I_min); 0.5 is the average of the extremes.
    """
    from twin.arm import Arm

    arm = Arm()
    outer = {"body": ("shoulder", "elbow"), "shoulder": ("elbow",), "elbow": ("pitch",)}[joint]
    grids = [np.linspace(*arm.joint_range(o), 9) for o in outer]
    mids = {o: 0.5 * sum(arm.joint_range(o)) for o in outer}
    pose = arm.joint_inertia(joint, mids)
    values = [
        arm.joint_inertia(joint, dict(zip(outer, combo, strict=True)))
        for combo in np.array(np.meshgrid(*grids)).reshape(len(outer), -1).T
    ]
    lo, hi = min(values), max(values)
    return float((pose - lo) / (hi - lo)) if hi > lo else 0.5


def _pose() -> list[Item]:
    out = []
    for j in thesis.DC_JOINTS:
        f = pose_fraction(j)
        out.append(
            item(
                f"ch4.s4-5.average-inertia.{j}",
                f"{j}: the identification pose's inertia near the average of the extremes "
                f"(at {100 * f:.0f} % of the way from the least to the most)",
                "§4.5",
                "",
                "SECTION_4_5_AVERAGE_INERTIA_POSE",
                abs(f - 0.5) <= 0.25,
                Band(
                    "equal",
                    0.0,
                    "project",
                    "'approximately the average' read as the middle half between the extremes",
                ),
                "tasrobot fidelity --only 4",
            )
        )
    return out


def _records() -> list[Item]:
    cal, out = sources.calibration_figures(), []
    for j in thesis.DC_JOINTS:
        out.append(
            item(
                f"ch4.s4-7.samples.{j}",
                f"{j}: samples the §4.7 record holds",
                "§4.7",
                "samples",
                f"SECTION_4_7_SETTINGS.{j}.samples",
                int(cal[f"record.samples.{j}"]["twin"]),
                Band("equal", 0.0, "thesis", "a count"),
                _IDENTIFY.format(j=j),
                errata="thesis-errata.md#limit-stop-prbs",
            )
        )
        for name in ("t3", "t4"):
            fig = cal[f"{name.upper()}.{j}"]
            out.append(
                item(
                    f"ch4.eq-4-7-5.{name}.{j}",
                    f"{j}: {name.upper()} identified on the twin at §4.7's settings",
                    "eqs 4.7-5",
                    "s",
                    f"PLANTS.{j}.{name}_s",
                    fig["twin"],
                    Band("rel", 0.10, "calibration", "the calibration's band for T3, T4"),
                    _IDENTIFY.format(j=j),
                )
            )
    return out


def _estimator() -> list[Item]:
    out = []
    for j in thesis.DC_JOINTS:
        h = sources.rls_history(j)
        poles = np.roots(h["model"].den)
        p_diag = np.asarray(h["p_diag_final"])
        cal = sources.calibration_figures()
        shift = cal[f"refinement.optimum_shift.{j}"]["twin"]
        out += [
            item(
                f"ch4.s4-7.integrator-pole.{j}",
                f"{j}: the identified model's pole nearest z = 1",
                "eqs 4.7-1..3",
                "",
                f"EQ_4_7_DISCRETE.{j}.poles.0",
                float(np.max(poles.real)),
                Band("abs", 1e-3, "thesis", "'a pole very close to z = 1' (§4.7)"),
                _IDENTIFY.format(j=j),
            ),
            item(
                f"ch4.s4-7.p-diag-max.{j}",
                f"{j}: largest final diagonal element of P",
                "§4.7",
                "",
                "SECTION_4_7_P_DIAG_RANGE.1",
                float(p_diag.max()),
                Band("max", 0.0, "thesis", "'in the order of 10^-9 to 10^-5'"),
                _IDENTIFY.format(j=j),
                errata="thesis-errata.md#rls-p-diagonal",
            ),
            item(
                f"ch4.s4-7.refinement.{j}",
                f"{j}: output-error optimum's change from the least-squares estimate",
                "§4.7",
                "",
                "SECTION_4_7_REFINEMENT_CHANGE",
                None if shift is None else shift / 100.0,
                Band("abs", 0.01, "project", "'about 2 %' read as 1 % to 3 %"),
                _IDENTIFY.format(j=j),
                errata="thesis-errata.md#refinement-shift",
            ),
        ]
    return out


def variation_ratio(history: np.ndarray, last: int = 500) -> float:
    """Fig. 4.7-1's comparison: the numerator's percentage variation over the last
    ``last`` estimates against the denominator's.

    Parameters
    ----------
    history
        θ = [B1..B3, A1..A3] after each update, n × 6.
    last
        Estimates compared (the figure's 500).

    Returns
    -------
    float
        Largest (max - min)/abs(final) of B1..B3 over the largest of A1..A3; > 1 when the
        numerator varies more.
    """
    tail = np.asarray(history)[-last:]
    spread = (tail.max(axis=0) - tail.min(axis=0)) / np.abs(tail[-1])
    return float(spread[:3].max() / spread[3:].max())


def drift_share(model, x: np.ndarray, y: np.ndarray) -> float:
    """Fig. 4.7-2's drift: the model's simulated output against the record, the error's
    mean over the record's last tenth as a share of the output's span.

    Parameters
    ----------
    model
        The identified `identification.arx.ArxModel`.
    x, y
        The record's input and output, codes.

    Returns
    -------
    float
        abs(mean error over the last tenth) / (max(y) - min(y)).
    """
    from scipy.signal import lfilter

    num, den = model.filter_coefficients()
    sim = lfilter(num, den, x) + y[0]
    tail = max(1, len(y) // 10)
    return float(abs(np.mean(sim[-tail:] - y[-tail:])) / max(np.ptp(y), 1.0))


def _figures_4_7() -> list[Item]:
    h = sources.rls_history("body")
    ratio = variation_ratio(h["history"])
    out = [
        item(
            "ch4.fig-4-7-1.body",
            f"body: numerator varies more than denominator over the last 500 estimates "
            f"(ratio {ratio:.3g})",
            "Fig. 4.7-1",
            "",
            "FIG_4_7_1_NUMERATOR_VARIES_MORE",
            ratio > 1.0,
            _CLAIM,
            _IDENTIFY.format(j="body"),
            errata="thesis-errata.md#fig-4-7-1-2-on-the-twin",
        )
    ]
    for j in thesis.DC_JOINTS:
        h = sources.rls_history(j)
        share = drift_share(h["model"], h["x"], h["y"])
        out.append(
            item(
                f"ch4.fig-4-7-2.{j}",
                f"{j}: significant drift of the model's output (error over the last tenth "
                f"{100 * share:.2g} % of the span)",
                "Fig. 4.7-2",
                "",
                f"FIG_4_7_2_DRIFT.{j}",
                share > 0.05,
                Band("equal", 0.0, "project", "'significant' read as more than 5 % of the span"),
                _IDENTIFY.format(j=j),
                errata="thesis-errata.md#fig-4-7-1-2-on-the-twin",
            )
        )
    return out


def conversion(joint: str):
    """Eq. 4.7-1..3 converted by Appendix C at eq. 4.7-5's interval.

    Parameters
    ----------
    joint
        The DC joint whose eqs 4.7-1..3 model is converted.

    Returns
    -------
    identification.d2c.ThesisForm
        k (per s), b2, b1, T3, T4.
    """
    import control

    from identification import d2c

    m = thesis.EQ_4_7_DISCRETE[joint]
    gz = control.tf(list(m.num), np.real(np.poly(m.poles)), thesis.EQ_4_7_CONVERSION_DT_S)
    return d2c.thesis_form(d2c.appendix_c(gz, integrator=True))


def _conversions() -> list[Item]:
    out, band = [], Band("rel", 0.01, "thesis", "eqs 4.7-5 print 3-4 digits")
    cmd = "tasrobot fidelity --only 4"
    for j in thesis.DC_JOINTS:
        f = conversion(j)
        t3, t4 = sorted((f.T3, f.T4))
        b1_ref = "EQ_4_7_5A_B1_PRINTED" if j == "body" else f"EQ_4_7_5_CONTINUOUS.{j}.b1"
        for name, ref, value, errata in (
            ("t3", f"EQ_4_7_5_CONTINUOUS.{j}.t3_s", t3, None),
            ("t4", f"EQ_4_7_5_CONTINUOUS.{j}.t4_s", t4, None),
            ("b2", f"EQ_4_7_5_CONTINUOUS.{j}.b2", f.b2, None),
            ("b1", b1_ref, f.b1, "thesis-errata.md#appendix-c"),
            (
                "k",
                f"EQ_4_7_5_CONTINUOUS.{j}.k_printed",
                f.k,
                "thesis-errata.md#identified-k-1-over-t",
            ),
        ):
            out.append(
                item(
                    f"ch4.eq-4-7-5.conversion.{name}.{j}",
                    f"{j}: {name} of eq. 4.7-5 from eq. 4.7-{1 + thesis.DC_JOINTS.index(j)}",
                    "eqs 4.7-5",
                    "s" if name in ("t3", "t4") else "",
                    ref,
                    value,
                    band,
                    cmd.format(j=j),
                    errata=errata,
                )
            )
    return out


#: The chapter's item groups in its order (`tasrobot.fidelity.chapter_items` runs them).
PARTS = (
    _prbs,
    _pose,
    _records,
    _estimator,
    _figures_4_7,
    _conversions,
)
