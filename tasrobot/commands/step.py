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


def _thesis_columns(joint: str) -> dict[str, float]:
    """Labelled reference columns: Tables 5.5-5 (simulated), 5.5-6 (measured), 5.2-2 (k)."""
    import thesis

    sim, meas = thesis.TABLE_5_5_5[joint], thesis.TABLE_5_5_6[joint]
    return {
        "sim_os": sim.overshoot_pct,
        "sim_rise": sim.rise_time_s,
        "meas_os": meas.overshoot_pct,
        "meas_rise": meas.rise_time_s,
        "sim_osc": sim.oscillation_time_s,
        "meas_osc": meas.oscillation_time_s,
        "k": thesis.PLANTS[joint].k,
    }


#: The command's line in ``tasrobot --help``.
HELP = "run the thesis's step test (§5.2/5.5) on the twin through Twin.host"


def add_arguments(p) -> None:
    options.add_dc_joint(p)
    p.add_argument(
        "--volts", type=float, default=5.0, help="step size, V, non-zero, |V| <= 9.99 (default 5)"
    )
    options.add_gain(p)
    p.add_argument(
        "--lag",
        type=float,
        nargs=2,
        default=None,
        metavar=("T1", "T2"),
        help="lag network (T1 s + 1)/(T2 s + 1), s (default: the thesis's, Table 5.5-4)",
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
    thesis = _thesis_columns(args.joint)
    if result.open_loop:  # the compensated-step figures do not apply to the open-loop ramp
        for key in ("sim_os", "sim_rise", "meas_os", "meas_rise", "sim_osc", "meas_osc"):
            thesis[key] = None
    if args.json:
        _print_json(args, result, thesis, live)
    else:
        _print_table(args, result, thesis, unsettled)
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


def _print_json(args, result, thesis: dict, live) -> None:
    doc = result.to_dict(omit=result.SERIES)
    doc["thesis"] = {
        "overshoot_pct_simulated_table_5_5_5": thesis["sim_os"],
        "rise_time_s_simulated_table_5_5_5": thesis["sim_rise"],
        "overshoot_pct_measured_table_5_5_6": thesis["meas_os"],
        "rise_time_s_measured_table_5_5_6": thesis["meas_rise"],
        "oscillation_time_s_simulated_table_5_5_5": thesis["sim_osc"],
        "oscillation_time_s_measured_table_5_5_6": thesis["meas_osc"],
        "velocity_constant_table_5_2_2": thesis["k"],
    }
    if args.rrd:
        doc["rrd"] = str(args.rrd)
    if live.pace is not None:
        doc["realtime"] = live.pace.to_dict()
    print_json(doc)


def _print_table(args, result, thesis: dict, unsettled: bool) -> None:
    mode = "open-loop saturated ramp" if result.open_loop else "closed-loop step"
    where = "fixture (§4.5)" if result.fixture else "normal orientation"
    print(
        f"Tasrobot0 twin, {args.joint} {mode} of {result.volts:+g} V, {where}; "
        f"A = {result.gain:g}, lag ({result.lag_s[0]:g}s+1)/({result.lag_s[1]:g}s+1)"
    )
    rows = [
        ("overshoot", "%", _fmt(result.overshoot_pct, ".2f"), thesis["sim_os"], thesis["meas_os"]),
        (
            "rise time (first at target)" if result.reached else "rise time (peak, short)",
            "s",
            _fmt(result.rise_time_s, ".3f"),
            thesis["sim_rise"],
            thesis["meas_rise"],
        ),
        (
            "transient oscillation time",
            "s",
            _fmt(result.oscillation_time_s, ".3f"),
            thesis["sim_osc"],
            thesis["meas_osc"],
        ),
        ("steady-state error", "deg", _fmt(result.steady_state_error_deg, ".3f"), None, None),
        ("ramp slope", "V/s", _fmt(result.ramp_slope_v_per_s, ".3f"), None, None),
        ("saturation Q", "V", _fmt(result.saturation_v, ".2f"), None, None),
        (
            "velocity constant slope/Q",
            "1/s",
            _fmt(result.velocity_constant, ".4f"),
            None,
            thesis["k"],
        ),
    ]
    print(f"{'quantity':<30}{'unit':<6}{'twin':>10}{'thesis sim':>12}{'thesis meas':>13}")
    for name, unit, value, sim, meas in rows:
        print(f"{name:<30}{unit:<6}{value:>10}{_fmt(sim, 'g'):>12}{_fmt(meas, 'g'):>13}")
    print("(thesis sim: Table 5.5-5; thesis meas: Table 5.5-6, and Table 5.2-2 for k)")
    if unsettled:
        print(
            f"not settled: the pot still moved {result.final_change_pct:.1f} % of the step in "
            f"the last 0.5 s of {args.duration:g} s; overshoot, oscillation time and "
            "steady-state error need a "
            "longer run (--duration)"
        )
    if args.rrd:
        print(f"recording saved to {args.rrd}")
