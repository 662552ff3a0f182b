"""``tasrobot design``: margins, network and steps of model and twin beside the thesis (ch. 5).

    tasrobot design --joint body|shoulder|elbow [--plant thesis|identified|MODEL.json] [--gain A]
                    [--lag T1 T2] [--target-pm DEG] [--step V] [--no-twin]
                    [--id-samples N] [--json]

``--plant thesis`` uses eqs 5.2-9..11 with Tables 5.2-2 and 5.4-1; ``identified``
identifies the joint on the twin first; ``MODEL.json`` takes the plant of a model file
(``tasrobot identify --save``: its time constants, and its gain over the identification
gain it was measured with).  ``--lag`` and ``--target-pm`` are exclusive; with
neither the thesis's network (Table 5.5-4) is used.
"""

from __future__ import annotations

import math

from tasrobot.commands import options
from tasrobot.output import print_json
from thesis import SYSID_MAX_SAMPLES

__all__ = ["HELP", "add_arguments", "run", "step_notes"]


#: The command's line in ``tasrobot --help``.
HELP = "compensator design: margins, lag network, model and twin steps (ch. 5)"


def add_arguments(p) -> None:
    options.add_dc_joint(p)
    _add_design_arguments(p)
    _add_output_arguments(p)


def _add_design_arguments(p) -> None:
    """The plant, gain, network and step the design uses."""
    p.add_argument(
        "--plant",
        default="thesis",
        metavar="thesis|identified|MODEL.json",
        help="the thesis's plant (eqs 5.2-9..11), one identified on the twin, or a model file",
    )
    options.add_gain(p)
    g = p.add_mutually_exclusive_group()
    options.add_lag(g, help="lag network, s, each >= 0 (default: the thesis's, Table 5.5-4)")
    g.add_argument(
        "--target-pm",
        type=float,
        default=None,
        metavar="DEG",
        help="design the lag network for this phase margin",
    )
    p.add_argument(
        "--step",
        type=float,
        default=5.0,
        metavar="V",
        help="reference step, V, non-zero, |V| <= 9.99 (default 5)",
    )
    p.add_argument("--no-twin", action="store_true", help="skip the step on the twin")
    p.add_argument(
        "--id-samples",
        type=int,
        default=None,
        metavar="N",
        help=f"PRBS samples for --plant identified, 1..{SYSID_MAX_SAMPLES} "
        "(default: the thesis's experiment)",
    )


def _add_output_arguments(p) -> None:
    """Where the design goes: a Rerun recording, JSON."""
    p.add_argument(
        "--rrd",
        default=None,  # a string: a trailing separator must reach the write policy
        metavar="FILE",
        help="write a Rerun recording: the steps of model and twin, the arm, the margins",
    )
    options.add_overwrite(p, "--rrd file")
    options.add_json(p, help="print JSON")


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        if not math.isfinite(x):
            return "inf" if x > 0 else "nan"
        return f"{x:.3g}" if abs(x) < 1000 else f"{x:.0f}"
    return str(x)


def run(args) -> int:
    from files import claim

    if not (math.isfinite(args.step) and 0 < abs(args.step) <= 9.99):
        raise ValueError(f"--step must be non-zero and within ±9.99 V, got {args.step}")
    top = SYSID_MAX_SAMPLES
    if args.id_samples is not None and not 1 <= args.id_samples <= top:
        raise ValueError(f"--id-samples must be in 1..{top}, got {args.id_samples}")
    with options.named_as_options(args):
        if args.rrd is None:
            return _run(args)
        plant = () if args.plant in (None, "thesis", "identified") else (args.plant,)
        with claim(args.rrd, overwrite=args.overwrite, what="--rrd recording", reads=plant):
            return _run(args)  # claimed before the work


def _run(args) -> int:
    from controllers.compensation.design import design
    from tasrobot.progress import Progress
    from tasrobot.recordings import save_design_recording

    with Progress(1.0, f"design {args.joint}", enabled=not args.json) as bar:
        res = design(
            args.joint,
            plant=args.plant,
            gain=args.gain,
            lag=tuple(args.lag) if args.lag else None,
            target_pm_deg=args.target_pm,
            step_v=args.step,
            run_twin=not args.no_twin,
            identification_samples=args.id_samples,
            progress=bar.set,
        )
    if args.rrd is not None:
        save_design_recording(args.rrd, res, overwrite=args.overwrite)
    d = res.to_dict()
    if args.json:
        print_json(d)
        return 0
    _print_plant(d)
    print()
    _print_margins(d["margins"], d["thesis"])
    print()
    _print_steps(d, args.step)
    for w in d["warnings"]:
        print(f"warning: {w}")
    for note in step_notes(d, args.step):
        print(f"note: {note}")
    return 0


def step_notes(d: dict, step_v: float) -> list[str]:
    """Why the step's thesis columns are not like for like, when they are not.

    Tables 5.5-5/5.5-6 hold the +5 V step of the thesis's plant at Table 5.5-1's gain and
    Table 5.5-4's network; Table 5.5-5 is the simulation (the model's column), Table
    5.5-6 the arm (the twin's), and Table 5.5-6 prints no velocity or acceleration.

    Parameters
    ----------
    d
        ``design --json``'s document.
    step_v
        The step, V.

    Returns
    -------
    list of str
        The notes (none for the thesis's own design).
    """
    th, notes = d["thesis"], []
    if step_v != 5.0:
        notes.append(f"the thesis's tables hold the +5 V step, this is {step_v:+g} V")
    if d["gain"] != th["gain"] or (d["lag"]["T1"], d["lag"]["T2"]) != (
        th["lag"]["T1"],
        th["lag"]["T2"],
    ):
        notes.append(
            "not the thesis's gain and network (Tables 5.5-1, 5.5-4): the thesis columns "
            "are its design's, not this one's"
        )
    if d["plant"]["source"] != "thesis":
        notes.append("an identified plant: the thesis columns are eqs 5.2-9..11's")
    notes.append(
        "thesis sim is Table 5.5-5 (beside the model), thesis meas Table 5.5-6 (beside the "
        "twin); Table 5.5-6 prints no velocity or acceleration"
    )
    return notes


_STEP_ROWS = (
    ("overshoot (%)", "overshoot_pct"),
    ("rise time (s)", "rise_time_s"),
    ("oscillation time (s)", "oscillation_time_s"),
    ("peak velocity (deg/s)", "peak_velocity_deg_s"),
    ("acceleration (deg/s^2)", "acceleration_deg_s2"),
    ("retardation (deg/s^2)", "retardation_deg_s2"),
)


def _print_plant(d: dict) -> None:
    """The plant, gain, network and steady-state error beside the thesis's."""
    print(
        f"joint {d['joint']}  plant {d['plant']['source']}  k={_fmt(d['plant']['k'])} "
        f"Ta={_fmt(d['plant']['ta_s'])} Tb={_fmt(d['plant']['tb_s'])}"
        + (
            f" wn={_fmt(d['plant']['wn_rad_s'])} zeta={_fmt(d['plant']['zeta'])}"
            if d["plant"]["wn_rad_s"] is not None
            else ""
        )
    )
    print(
        f"gain A = {_fmt(d['gain'])}   lag ({d['lag']['source']}): "
        f"T1 = {_fmt(d['lag']['T1'])} s, T2 = {_fmt(d['lag']['T2'])} s"
    )
    ss = d["steady_state"]
    print(
        f"steady-state error bound {ss['total_error_deg']:.2f} deg "
        f"(thesis {ss['thesis_total_error_deg']:.2f}); min gain for dead-space "
        f"{ss['min_gain_deadspace']:.0f} "
        f"(thesis prints {ss['thesis_min_gain_deadspace']:.0f})"
    )


def _print_margins(m: dict, th: dict) -> None:
    """Exact and asymptotic margins beside Table 5.5-4's."""
    print(f"{'margins':<28}{'exact':>10}{'asymptotic':>12}{'thesis':>10}")
    print(
        f"{'  gain margin (dB)':<28}{_fmt(m['gain_margin_db']):>10}"
        f"{_fmt(m['asymptotic_gain_margin_db']):>12}"
        f"{_fmt(th['margins_table_5_5_4']['gain_margin_db']):>10}"
    )
    print(
        f"{'  phase margin (deg)':<28}{_fmt(m['phase_margin_deg']):>10}"
        f"{_fmt(m['asymptotic_phase_margin_deg']):>12}"
        f"{_fmt(th['margins_table_5_5_4']['phase_margin_deg']):>10}"
    )


def _print_steps(d: dict, step_v: float) -> None:
    """The model's and the twin's step beside Tables 5.5-5 and 5.5-6."""
    twin = d["twin_step"] or {}
    th = d["thesis"]
    sim, meas = th["simulated_table_5_5_5"], th["measured_table_5_5_6"]
    step_label = f"+{step_v:g} V step"
    print(f"{step_label:<28}{'model':>10}{'twin':>10}{'thesis sim':>12}{'thesis meas':>12}")
    for label, key in _STEP_ROWS:
        print(
            f"  {label:<26}{_fmt(d['model_step'][key]):>10}{_fmt(twin.get(key)):>10}"
            f"{_fmt(sim.get(key)):>12}{_fmt(meas.get(key)):>12}"
        )
