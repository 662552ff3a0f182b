"""Chapter 5's design items: margins, simulated and measured steps, and the inertia (§5.5, §5.6).

Tables 5.5-2/5.5-4's margins as the thesis read them (off the Bode asymptotes), Tables
5.5-3/5.5-5's simulated steps against the ch. 5 loop model, Table 5.5-6's measured steps
and Table 5.5-5's against the twin, §5.5's "actual against simulated" on the twin, §5.6's
claim on eqs 5.6-1/5.6-2 and on the twin's body, Fig. 5.6-2's shoulder on the twin at
its least and most inertia, and §5.6's elbow.
"""

from __future__ import annotations

import numpy as np

import thesis
from tasrobot.fidelity import sources
from tasrobot.fidelity.item import Band, Item, item

__all__ = ["PARTS", "needed_plant", "shoulder_inertia_codes", "shoulder_variation"]

J = thesis.DC_JOINTS
_CLAIM = Band("equal", 0.0, "thesis", "a claim holds or not")
_PLOT = "read off the thesis's plots"
#: Bands for a step figure read off a plot: (kind, width, reason).
STEP_BANDS = {
    "acceleration_deg_s2": ("rel", 0.20, _PLOT + " (the slope of a velocity trace)"),
    "retardation_deg_s2": ("rel", 0.20, _PLOT + " (the slope of a velocity trace)"),
    "peak_velocity_deg_s": ("rel", 0.10, _PLOT),
    "overshoot_pct": ("abs", 1.0, _PLOT + ": one point of overshoot"),
    "rise_time_s": ("rel", 0.20, _PLOT + " (docs/thesis-errata.md#rise-time)"),
    "oscillation_time_s": ("rel", 0.50, "undefined in the thesis, a ±0.2 % band fitted"),
}
_ERRATA_5_5_6 = "thesis-errata.md#table-5-5-6-measured"


def _band(key: str, source: str = "project") -> Band:
    kind, width, reason = STEP_BANDS[key]
    return Band(kind, width, source, reason)


def _margins() -> list[Item]:
    from controllers.compensation.analysis import asymptotic_margins, joint_loop
    from controllers.compensation.plants import thesis_joint

    out, docs = [], sources.designs()
    gm = Band("abs", 3.0, "project", "read off Bode asymptotes, to a few dB")
    pm = Band("abs", 5.0, "project", "read off Bode asymptotes, to a few degrees")
    for j in J:
        m = docs[j]["margins"]
        un = asymptotic_margins(
            joint_loop(thesis_joint(j), gain=docs[j]["gain"], compensated=False)
        )
        rows = [
            ("5-5-4", "TABLE_5_5_4_MARGINS", "compensated", m["asymptotic_gain_margin_db"], m),
            ("5-5-4", "TABLE_5_5_4_MARGINS", "compensated", m["asymptotic_phase_margin_deg"], m),
        ]
        out += [
            item(
                f"ch5.table-5-5-4.gm.{j}",
                f"{j}: compensated gain margin (asymptotes)",
                "Table 5.5-4",
                "dB",
                f"TABLE_5_5_4_MARGINS.{j}.gain_margin_db",
                rows[0][3],
                gm,
                f"tasrobot design --joint {j}",
                errata="thesis-errata.md#asymptotic-margins",
            ),
            item(
                f"ch5.table-5-5-4.pm.{j}",
                f"{j}: compensated phase margin (asymptotes)",
                "Table 5.5-4",
                "deg",
                f"TABLE_5_5_4_MARGINS.{j}.phase_margin_deg",
                rows[1][3],
                pm,
                f"tasrobot design --joint {j}",
                errata="thesis-errata.md#asymptotic-margins",
            ),
        ]
        if thesis.TABLE_5_5_2_MARGINS[j].gain_margin_db is None:
            continue  # printed "unstable": no figure
        for name, value, band, unit in (
            ("gain_margin_db", un.gain_margin_db, gm, "dB"),
            ("phase_margin_deg", un.phase_margin_deg, pm, "deg"),
        ):
            out.append(
                item(
                    f"ch5.table-5-5-2.{name.split('_')[0]}.{j}",
                    f"{j}: uncompensated {name.split('_')[0]} margin (asymptotes)",
                    "Table 5.5-2",
                    unit,
                    f"TABLE_5_5_2_MARGINS.{j}.{name}",
                    value,
                    band,
                    f"tasrobot design --joint {j}",
                    errata="thesis-errata.md#asymptotic-margins",
                )
            )
    return out


def _simulated() -> list[Item]:
    out = []
    for table, ref, compensated, errata in (
        ("Table 5.5-3", "TABLE_5_5_3", False, "thesis-errata.md#table-5-5-3-with-vd"),
        ("Table 5.5-5", "TABLE_5_5_5", True, "thesis-errata.md#oscillation-time"),
    ):
        for j in J:
            step = sources.model_step(j, compensated)
            for key in STEP_BANDS:
                out.append(
                    item(
                        f"ch5.{ref.lower().replace('_', '-')}.{key}.{j}",
                        f"{j}: loop model's +5 V {'compensated' if compensated else 'bare'} "
                        f"step, {key.rsplit('_', 1)[0].replace('_', ' ')}",
                        table,
                        key.rsplit("_", 1)[-1].replace("pct", "%").replace("s2", "deg/s²"),
                        f"{ref}.{j}.{key}",
                        step[key],
                        _band(key),
                        f"tasrobot design --joint {j}" + ("" if compensated else " --lag 0 0"),
                        errata=errata,
                    )
                )
    return out


def _measured() -> list[Item]:
    out, cal = [], sources.calibration_figures()
    for j in J:
        for key, fig in (
            ("overshoot_pct", f"overshoot.{j}.up"),
            ("rise_time_s", f"rise.{j}.up"),
            ("oscillation_time_s", f"oscillation.{j}.up"),
        ):
            out.append(
                item(
                    f"ch5.table-5-5-6.{key}.{j}",
                    f"{j}: the twin's compensated +5 V step, {key.rsplit('_', 1)[0]}",
                    "Table 5.5-6",
                    cal[fig]["unit"],
                    f"TABLE_5_5_6.{j}.{key}",
                    cal[fig]["twin"],
                    _band(key),
                    f"tasrobot step --joint {j} --volts 5",
                    errata=_ERRATA_5_5_6,
                )
            )
        twin = sources.designs()[j]["twin_step"]
        for key in ("acceleration_deg_s2", "retardation_deg_s2", "peak_velocity_deg_s"):
            out.append(
                item(
                    f"ch5.table-5-5-5.twin.{key}.{j}",
                    f"{j}: the twin's compensated +5 V step, {key.rsplit('_', 2)[0]}",
                    "Table 5.5-5",
                    key.rsplit("_", 1)[-1].replace("s2", "deg/s²"),
                    f"TABLE_5_5_5.{j}.{key}",
                    twin[key],
                    _band(key),
                    f"tasrobot design --joint {j}",
                    errata="thesis-errata.md#twin-against-5-5-5",
                )
            )
    return out


def _actual_against_simulated() -> list[Item]:
    cal, out = sources.calibration_figures(), []
    for attr, fig, model_key in (
        ("less_overshoot", "overshoot", "overshoot_pct"),
        ("less_transient_time", "oscillation", "oscillation_time_s"),
        ("faster", "rise", "rise_time_s"),
    ):
        held = [cal[f"{fig}.{j}.up"]["twin"] < sources.model_step(j)[model_key] for j in J]
        out.append(
            item(
                f"ch5.s5-5.actual-against-simulated.{attr}",
                f"the twin's +5 V steps against the loop model's: {attr.replace('_', ' ')} "
                f"on every joint (body, shoulder, elbow: {', '.join(map(str, held))})",
                "§5.5",
                "",
                f"SECTION_5_5_ACTUAL_AGAINST_SIMULATED.{attr}",
                all(held),
                _CLAIM,
                "tasrobot design --joint J",
                errata=_ERRATA_5_5_6,
            )
        )
    return out


def shoulder_inertia_codes() -> dict[str, int]:
    """The elbow pot codes (±9 V of the range) that give the shoulder its least and most
    inertia.

    Returns
    -------
    dict
        ``min`` and ``max`` -> the elbow's code.
    """
    from twin.arm import Arm
    from twin.labmaster import CODES_PER_VOLT

    arm = Arm()
    lo, hi = arm.joint_range("elbow")
    vs = np.linspace(-9.0, 9.0, 19)
    inertia = [arm.joint_inertia("shoulder", {"elbow": lo + (v + 10) / 20 * (hi - lo)}) for v in vs]
    return {
        "min": round(vs[int(np.argmin(inertia))] * CODES_PER_VOLT),
        "max": round(vs[int(np.argmax(inertia))] * CODES_PER_VOLT),
    }


def shoulder_variation() -> dict[str, dict[str, float]]:
    """Fig. 5.6-2 on the twin: the shoulder's +5 V step with the elbow at the shoulder's
    least and most inertia, compensated and bare; the change between the two.

    Returns
    -------
    dict
        ``compensated``/``uncompensated`` -> `controllers.compensation.inertia.step_variation`.
    """
    from controllers.compensation.inertia import step_variation
    from controllers.compensation.steps_on_twin import _measured, twin_kb_v_per_deg
    from lab.steptest import run_step_test
    from twin.system import Twin

    codes, out = shoulder_inertia_codes(), {}
    for which, lag in (("compensated", None), ("uncompensated", (1.0, 1.0))):
        chars = {}
        for end, code in codes.items():
            tw = Twin()
            res = run_step_test(
                tw,
                joint="shoulder",
                volts=5.0,
                lag_s=lag,
                duration_s=6.0,
                hold_codes={"elbow": code},
                rest_s=3.0,
                from_rest=True,
                poll_s=0.05,
            )
            chars[end] = _measured(res, twin_kb_v_per_deg(tw, "shoulder"))[2]
        out[which] = step_variation(chars["min"], chars["max"])
    return out


def _inertia() -> list[Item]:
    from controllers.compensation.inertia import claim_holds, inertia_comparison
    from controllers.compensation.steps_on_twin import twin_inertia_comparison

    model = inertia_comparison()
    twin_body, _ = twin_inertia_comparison()
    sh = shoulder_variation()
    ref = "SECTION_5_6_COMPENSATOR_REDUCES_VARIATION"
    return [
        item(
            "ch5.s5-6.body.model",
            "body: compensator reduces the inertia variation, eqs 5.6-1/5.6-2's plants",
            "§5.6",
            "",
            f"{ref}.body",
            model.compensator_reduces_variation,
            _CLAIM,
            "tasrobot design --joint body",
            errata="thesis-errata.md#inertia-variation",
        ),
        item(
            "ch5.s5-6.body.twin",
            "body: compensator reduces the inertia variation, the twin's body at its least "
            "and most inertia",
            "§5.6",
            "",
            f"{ref}.body",
            twin_body.compensator_reduces_variation,
            _CLAIM,
            "tasrobot fidelity --only 5",
            errata="thesis-errata.md#inertia-claim-on-the-twin",
        ),
        item(
            "ch5.fig-5-6-2.shoulder.twin",
            "shoulder: compensator reduces the inertia variation, the twin's shoulder with "
            f"the elbow at its least and most inertia (compensated {sh['compensated']}, bare "
            f"{sh['uncompensated']})",
            "Fig. 5.6-2",
            "",
            f"{ref}.shoulder",
            claim_holds(sh["compensated"], sh["uncompensated"]),
            _CLAIM,
            "tasrobot fidelity --only 5",
            errata="thesis-errata.md#inertia-claim-on-the-twin",
        ),
    ]


def _elbow_inertia() -> list[Item]:
    from twin.arm import Arm

    arm = Arm()
    pitch = np.linspace(*arm.joint_range("pitch"), 9)
    elbow = [arm.joint_inertia("elbow", {"pitch": q}) for q in pitch]
    spread = (max(elbow) - min(elbow)) / min(elbow)
    return [
        item(
            "ch5.s5-6.elbow",
            f"elbow: its inertia's variation over the pitch's range is negligible "
            f"({100 * spread:.2g} % of the least)",
            "§5.6",
            "",
            "SECTION_5_6_ELBOW_VARIATION_NEGLIGIBLE",
            spread < 0.05,
            Band("equal", 0.0, "project", "'can be neglected' read as under 5 %"),
            "tasrobot fidelity --only 5",
        ),
    ]


def _loop(joint: str, k_scale: float = 1.0, tb_scale: float = 1.0) -> dict:
    from dataclasses import replace

    from controllers.compensation.loop_sim import simulate_step
    from controllers.compensation.plants import thesis_joint

    base = thesis_joint(joint)
    plant = replace(base, k=base.k * k_scale, tb_s=base.tb_s * tb_scale)
    return simulate_step(plant).characteristics.to_dict()


def _solve(f, target: float, lo: float, hi: float, steps: int = 24) -> float | None:
    """The scale in [lo, hi] where the monotone f meets target (bisection), None outside."""
    f_lo, f_hi = f(lo) - target, f(hi) - target
    if f_lo * f_hi > 0:
        return None
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if (f(mid) - target) * f_lo > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def needed_plant(joint: str) -> dict[str, float | None]:
    """What the ch. 5 loop model (thesis gain and network) needs to give Table 5.5-6.

    Parameters
    ----------
    joint
        The DC joint whose Table 5.5-6 row the loop must meet.

    Returns
    -------
    dict
        ``k``: the velocity constant whose +5 V step rises in Table 5.5-6's time (other
        constants as eqs 5.2-9..11), ``tb_s``: the larger time constant whose step
        overshoots Table 5.5-6's overshoot; None where no scale in 0.2..3 gets there.
    """
    m = thesis.TABLE_5_5_6[joint]
    p = thesis.PLANTS[joint]
    k = _solve(lambda s: -_loop(joint, k_scale=s)["rise_time_s"], -m.rise_time_s, 0.2, 3.0)
    tb = _solve(lambda s: _loop(joint, tb_scale=s)["overshoot_pct"], m.overshoot_pct, 0.2, 3.0)
    return {
        "k": None if k is None else k * p.k,
        "tb_s": None if tb is None else tb * max(p.t3_s, p.t4_s),
    }


#: What the loop model needs of the plant, beside the thesis's: the item's name, the
#: `needed_plant` key and what it is, what the loop must do, where the thesis's value
#: stands (``{j}`` the joint, ``{tb}`` its larger time constant), unit and band.
_NEEDED = (
    ("needed-k", "k", "velocity constant", "rise in Table 5.5-6's time",
     "Table 5.2-2", "PLANTS.{j}.k", "V/s/V",
     Band("rel", 0.05, "calibration", "the calibration's 5 % band for k")),
    ("needed-t4", "tb_s", "larger time constant", "overshoot Table 5.5-6's overshoot",
     "eqs 4.7-5", "PLANTS.{j}.{tb}", "s",
     Band("rel", 0.10, "calibration", "the calibration's 10 % band for T3, T4")),
)  # fmt: skip


def _trade_off() -> list[Item]:
    out = []
    for j in J:
        need, p = needed_plant(j), thesis.PLANTS[j]
        tb = "t4_s" if p.t4_s > p.t3_s else "t3_s"
        out += [
            item(
                f"ch5.table-5-5-6.{name}.{j}",
                f"{j}: the {what} the loop model needs to {goal}, against {section}'s",
                section,
                unit,
                ref.format(j=j, tb=tb),
                need[key],
                band,
                "tasrobot fidelity --only 5",
                errata="thesis-errata.md#table-5-5-6-against-5-5-5",
            )
            for name, key, what, goal, section, ref, unit, band in _NEEDED
        ]
    return out


#: §5.5-§5.6's item groups in the chapter's order (`ch5` runs them after its own).
PARTS = (
    _margins,
    _simulated,
    _measured,
    _trade_off,
    _actual_against_simulated,
    _inertia,
    _elbow_inertia,
)
