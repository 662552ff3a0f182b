"""``tasrobot step``: the thesis's joint step test on the twin, through its host door.

    tasrobot step --joint body|shoulder|elbow --volts V [--gain A] [--lag T1 T2]
                  [--fixture] [--open-loop] [--duration S] [--rrd FILE] [--overwrite]
                  [--json] [--live] [--connect URL] [--realtime [FACTOR]]

Runs `lab.steptest.run_step_test` (§5.2, §5.3, §5.5): a closed-loop reference step of
``V`` volts on the joint, or with ``--open-loop`` the saturated ramp of eq. 5.2-8, and
prints overshoot, rise time (first reaching the target, or the peak's time when it never
does), transient oscillation time, steady-state error, ramp slope and saturation
voltage (one definition for model and twin, ``lab.steptest.step_metrics``) beside the
thesis's figures (Tables 5.5-5 simulated and 5.5-6 measured, Table 5.2-2; shown as
labelled reference columns). ``--rrd`` saves a Rerun
recording with the 3D arm and the board signals (an existing file needs ``--overwrite``;
it is checked before the test runs); ``--live`` streams the same entities to a Rerun
viewer while the test runs (``--connect URL`` for a viewer already running) and
``--realtime`` holds it to wall time. A closed-loop run too short to settle (the pot still
moving more than 2 % of the step over its last 0.5 s) shows no overshoot, oscillation
time or steady-state error and says so (``settled`` false in ``--json``).
"""

from __future__ import annotations

import math

from tasrobot.commands import options
from tasrobot.live_options import LiveRun, add_live_arguments
from tasrobot.output import print_json

__all__ = ["HELP", "add_arguments", "run"]


def references(result) -> tuple[dict, list[str]]:
    """The thesis's figures that are like for like with this run, and a note for each
    figure shown without one.

    Tables 5.5-5 (simulated) and 5.5-6 (measured) hold the compensated +5 V step in the
    normal orientation at Table 5.5-1's gains and Table 5.5-4's networks; Table 5.2-1's
    slopes and overshoots and Table 5.2-2's k the ±5 V steps in the §4.5 fixture (the ramp
    at the amplifier's saturation, eq. 5.2-8); Table 5.3-1 the shoulder's and elbow's ±5 V
    slopes in the normal orientation. Anything else has no thesis figure.

    Parameters
    ----------
    result
        The `lab.steptest.StepTestResult`.

    Returns
    -------
    tuple
        (columns: key -> (value, source) for ``sim_os``, ``meas_os``, ``sim_rise``,
        ``meas_rise``, ``sim_osc``, ``meas_osc``, ``slope``, ``k``; notes: lines of text).
    """
    import thesis

    j, notes, ref = result.joint, [], {}
    up = result.volts > 0
    d = "pos" if up else "neg"
    five = abs(abs(result.volts) - 5.0) < 1e-9
    thesis_loop = result.gain == thesis.AMPLIFIER_GAIN[j] and tuple(result.lag_s) == (
        thesis.LAG_NETWORKS[j].t1_s,
        thesis.LAG_NETWORKS[j].t2_s,
    )
    if not result.open_loop and not result.fixture and five and up and thesis_loop:
        sim, meas = thesis.TABLE_5_5_5[j], thesis.TABLE_5_5_6[j]
        for key, field in (
            ("os", "overshoot_pct"),
            ("rise", "rise_time_s"),
            ("osc", "oscillation_time_s"),
        ):
            ref[f"sim_{key}"] = (getattr(sim, field), "Table 5.5-5")
            ref[f"meas_{key}"] = (getattr(meas, field), "Table 5.5-6")
    elif not result.open_loop and result.fixture and five:
        ref["meas_os"] = (getattr(thesis.TABLE_5_2_1_OVERSHOOT_PCT[j], d), "Table 5.2-1")
        ref["sim_os"] = (getattr(thesis.TABLE_5_2_3_OVERSHOOT_PCT[j], d), "Table 5.2-3")
        notes.append(
            "overshoot beside Tables 5.2-1 (measured) and 5.2-3 (simulated): steps in the "
            "fixture, uncompensated, at Table 5.4-1's minimum gains "
            "(docs/thesis-errata.md#directional-gains)"
        )
    elif not result.open_loop:
        why = (
            "a −5 V step (§5.5 shows Fig. 5.5-10, no table)"
            if not up
            else (
                "not the thesis's ±5 V step"
                if not five
                else "not the thesis's gain and network (Tables 5.5-1, 5.5-4)"
            )
        )
        notes.append(f"no thesis figure for the overshoot, rise and oscillation time: {why}")
    if result.fixture and five or result.fixture and result.open_loop or j == "body" and five:
        ref["k"] = (getattr(thesis.TABLE_5_2_2_K[j], d), "Table 5.2-2")
        if five and not result.open_loop:
            ref["slope"] = (getattr(thesis.TABLE_5_2_1_SLOPES[j], d), "Table 5.2-1")
    elif five and not result.open_loop and j in thesis.TABLE_5_3_1_SLOPES:
        ref["slope"] = (getattr(thesis.TABLE_5_3_1_SLOPES[j], d), "Table 5.3-1")
        notes.append(
            "velocity constant: Table 5.2-2's k is read in the fixture (no gravity); in the "
            "normal orientation the slope is Table 5.3-1's (gravity's Vd adds to Q)"
        )
    else:
        notes.append("no thesis figure for the slope and k of this run")
    return ref, notes


#: The command's line in ``tasrobot --help``.
HELP = "run the thesis's step test (§5.2/5.5) on the twin through Twin.host"


def add_arguments(p) -> None:
    options.add_dc_joint(p)
    p.add_argument(
        "--volts", type=float, default=5.0, help="step size, V, non-zero, |V| <= 9.99 (default 5)"
    )
    options.add_gain(p)
    options.add_lag(
        p, help="lag network (T1 s + 1)/(T2 s + 1), s (default: the thesis's, Table 5.5-4)"
    )
    p.add_argument("--fixture", action="store_true", help="mount the joint in the §4.5 fixture")
    p.add_argument("--open-loop", action="store_true", help="saturated open-loop ramp instead")
    p.add_argument(
        "--duration",
        type=float,
        default=6.0,
        metavar="S",
        help="record S seconds after the step, 0.5..60 (default 6)",
    )
    p.add_argument("--rrd", default=None, metavar="FILE", help="save a Rerun recording")
    options.add_overwrite(p, "--rrd file")
    options.add_json(p)
    add_live_arguments(p)


def _fmt(value, spec: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, spec)


def run(args) -> int:
    from files import claim

    with options.named_as_options(args):
        if args.rrd is None:
            return _run(args, None)
        with claim(args.rrd, overwrite=args.overwrite, what="--rrd recording") as target:
            return _run(args, target)


def _run(args, rrd_target) -> int:
    result, live = _measure(args, rrd_target)
    unsettled = not result.open_loop and not result.settled
    if unsettled:
        result.overshoot_pct = math.nan
        result.steady_state_error_deg = math.nan
        result.oscillation_time_s = math.nan
    thesis, notes = references(result)
    if args.json:
        _print_json(args, result, thesis, notes, live)
    else:
        _print_table(args, result, thesis, notes, unsettled)
    return 0


def _measure(args, rrd_target):
    """The step test on a fresh twin, logged to --rrd and/or a live view."""
    from lab.steptest import log_step_test, run_step_test
    from tasrobot.layouts import new_recording
    from tasrobot.progress import Progress
    from twin.system import Twin

    twin = Twin()
    rec = new_recording(app_id="tasrobot")
    live = LiveRun(args, rec)
    try:
        live.attach(twin, prefix="twin")
        with Progress(1.0, f"step test {args.joint}", enabled=not args.json) as bar:
            live.show_on(bar)
            result = run_step_test(
                twin,
                joint=args.joint,
                volts=args.volts,
                gain=args.gain,
                lag_s=tuple(args.lag) if args.lag else None,
                fixture=args.fixture,
                open_loop=args.open_loop,
                duration_s=args.duration,
                trace_rate_hz=100.0 if (args.rrd or live.streaming) else None,
                progress=bar.set,
            )
        live.detach()
        if args.rrd or live.streaming:
            log_step_test(live.final(), twin, result)
        if rrd_target is not None:
            rec.save(rrd_target.path, overwrite=args.overwrite)
    finally:
        live.close(quiet=args.json)
    return result, live


def _print_json(args, result, thesis: dict, notes: list[str], live) -> None:
    doc = result.to_dict(omit=result.SERIES)
    names = {
        "sim_os": "overshoot_pct_simulated",
        "meas_os": "overshoot_pct_measured",
        "sim_rise": "rise_time_s_simulated",
        "meas_rise": "rise_time_s_measured",
        "sim_osc": "oscillation_time_s_simulated",
        "meas_osc": "oscillation_time_s_measured",
        "slope": "ramp_slope_v_per_s",
        "k": "velocity_constant",
    }
    doc["thesis"] = {names[k]: {"value": v, "source": src} for k, (v, src) in thesis.items()}
    doc["notes"] = notes
    if args.rrd:
        doc["rrd"] = str(args.rrd)
    if live.pace is not None:
        doc["realtime"] = live.pace.to_dict()
    print_json(doc)


def _col(thesis: dict, key: str):
    v = thesis.get(key)
    return (None, "") if v is None else v


def _print_table(args, result, thesis: dict, notes: list[str], unsettled: bool) -> None:
    mode = "open-loop saturated ramp" if result.open_loop else "closed-loop step"
    where = "fixture (§4.5)" if result.fixture else "normal orientation"
    print(
        f"Tasrobot0 twin, {args.joint} {mode} of {result.volts:+g} V, {where}; "
        f"A = {result.gain:g}, lag ({result.lag_s[0]:g}s+1)/({result.lag_s[1]:g}s+1)"
    )
    rows = [
        ("overshoot", "%", _fmt(result.overshoot_pct, ".2f"), "sim_os", "meas_os"),
        (
            "rise time (first at target)" if result.reached else "rise time (peak, short)",
            "s",
            _fmt(result.rise_time_s, ".3f"),
            "sim_rise",
            "meas_rise",
        ),
        (
            "transient oscillation time",
            "s",
            _fmt(result.oscillation_time_s, ".3f"),
            "sim_osc",
            "meas_osc",
        ),
        ("steady-state error", "deg", _fmt(result.steady_state_error_deg, ".3f"), None, None),
        ("ramp slope", "V/s", _fmt(result.ramp_slope_v_per_s, ".3f"), None, "slope"),
        ("saturation Q", "V", _fmt(result.saturation_v, ".2f"), None, None),
        ("velocity constant slope/Q", "1/s", _fmt(result.velocity_constant, ".4f"), None, "k"),
    ]
    print(f"{'quantity':<30}{'unit':<6}{'twin':>10}{'thesis sim':>12}{'thesis meas':>13}  source")
    for name, unit, value, sim, meas in rows:
        sv, ss = _col(thesis, sim) if sim else (None, "")
        mv, ms = _col(thesis, meas) if meas else (None, "")
        src = " / ".join(x for x in (ss, ms) if x)
        print(f"{name:<30}{unit:<6}{value:>10}{_fmt(sv, 'g'):>12}{_fmt(mv, 'g'):>13}  {src}")
    for note in notes:
        print(f"note: {note}")
    if unsettled:
        print(
            f"not settled: the pot still moved {result.final_change_pct:.1f} % of the step in "
            f"the last 0.5 s of {args.duration:g} s; overshoot, oscillation time and "
            "steady-state error need a "
            "longer run (--duration)"
        )
    if args.rrd:
        print(f"recording saved to {args.rrd}")
