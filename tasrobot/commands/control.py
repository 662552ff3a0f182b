"""``tasrobot control``: the thesis's future-work controllers on the twin (§8.2b).

    tasrobot control compare [--law NAME ...] [--joint J ...] [--period S]
                             [--host 1987|modern] [--no-replay] [--json]

``compare`` runs every law (default all of ``lag``, ``lag_host``, ``pid``,
``independent``, ``computed_torque``, ``resolved_rate``, ``self_tuning``) at the digital
control seat (:mod:`controllers.digital.seat`: the Lab Master's ADC and DACs, the
identification path into the power stage) on ±5 V steps from three starting points of
each joint, the §5.6 inertia extremes and a payload, one altered plant and the example
pick-and-place job's path, and prints one row per law and scenario: overshoot, rise and
settling time, steady-state error, tracking and goal error, drive effort and the loop
rate the host kept (:func:`controllers.digital.compare.compare`). ``--host modern``
lifts the 1987 host's limit on the loop rate; every output says which host it is.
An unknown law, a period the host cannot keep, or a bad value: one line, exit 2.
"""

from __future__ import annotations

import argparse
import math

from tasrobot.commands.options import add_json, named_as_options
from tasrobot.output import print_json, progress_enabled
from thesis import DC_JOINTS

__all__ = ["HELP", "add_arguments", "run"]


#: The command's line in ``tasrobot --help``.
HELP = "compare the §8.2b digital laws with the lag networks on the twin"


def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    c = sub.add_parser("compare", help="every law on the chs 5-7 experiments, one table")
    c.add_argument("--law", action="append", default=None, metavar="NAME", help="a law (repeat)")
    c.add_argument("--joint", action="append", default=None, choices=DC_JOINTS, help="repeat")
    c.add_argument("--period", type=float, default=0.005, metavar="S", help="base period, s")
    c.add_argument("--host", choices=("1987", "modern"), default="1987")
    c.add_argument("--no-replay", action="store_true", help="leave the job's path out")
    add_json(c)
    _rrd_arguments(c)
    c.set_defaults(func=run)
    _register_step(sub)


def _setup_compare(args):
    with named_as_options(args):
        return _setup(args)


def _setup(args):
    from controllers.digital.host_time import HOST_1987, MODERN
    from controllers.digital.law import check_period
    from controllers.digital.laws import LAW_NAMES, LawSetup

    for name in args.law or ():
        if name not in LAW_NAMES:
            raise ValueError(f"--law must be one of {', '.join(LAW_NAMES)}, got {name!r}")
    host = MODERN if args.host == "modern" else HOST_1987
    return LawSetup(period_s=check_period(args.period), host=host), host


def example_job():
    """The example session taught and compiled in a scratch folder (as `make measurements`)."""
    import tempfile
    from pathlib import Path

    from controllers.trajectory.replay import compile_recording, teach
    from twin.mjcf.paths import models_dir

    session = models_dir().parent / "examples" / "pick_and_place.session"
    with tempfile.TemporaryDirectory(prefix="tasrobot-control-") as tmp:
        recording = Path(tmp) / "PICK.DAT"
        teach(session, recording)
        job, _report, _ = compile_recording(recording, wrist_mode="K")
    return job


def _duration(seconds: float) -> str:
    """A sample's host time in ms, or in µs below 0.1 ms (a modern host's)."""
    return f"{seconds * 1e3:.2f} ms" if seconds >= 1e-4 else f"{seconds * 1e6:.2f} µs"


def _fmt(x, spec=".2f") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def run(args) -> int:
    """Run the chosen action; 0 when done."""
    if args.action == "step":
        return _run_step(args)
    return _run_compare(args)


def _register_step(sub) -> None:
    s = sub.add_parser("step", help="one law's step on one joint (PID gains may be given)")
    s.add_argument("--law", default="pid", metavar="NAME", help="the law (default pid)")
    s.add_argument("--joint", default="shoulder", choices=DC_JOINTS)
    s.add_argument("--volts", type=float, default=5.0, help="step, V")
    s.add_argument("--start", type=float, default=0.0, help="rest point, V")
    s.add_argument("--duration", type=float, default=5.0, metavar="S", help="after the step, s")
    s.add_argument(
        "--period",
        type=float,
        default=None,
        metavar="S",
        help="sample period, s (default: 5 ms or the shortest the host keeps); one the host "
        "cannot keep is refused",
    )
    s.add_argument("--host", choices=("1987", "modern"), default="1987")
    for name in ("kp", "ki", "kd"):
        s.add_argument(f"--{name}", type=float, default=None, help=f"PID {name} (with --law pid)")
    s.add_argument("--force", action="store_true", help="run a loop the check finds unstable")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    _rrd_arguments(s)
    s.set_defaults(func=run)


def _rrd_arguments(p) -> None:
    p.add_argument("--rrd", default=None, metavar="FILE", help="save the runs to a Rerun file")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --rrd file")


def log_run(rec, row, run) -> None:
    """Log one step's pot and drive under ``control/<joint>/<law>/`` (the CONTROL stage).

    Parameters
    ----------
    rec
        A :func:`tasrobot.layouts.new_recording` of ``(CONTROL,)``.
    row, run
        The :class:`controllers.digital.compare.LawRun` and its seat record.
    """
    import numpy as np

    i = DC_JOINTS.index(row.joint)
    base = f"control/{row.joint}/{row.law}"
    label = f"{row.law} ({row.loop_rate_hz:.0f} Hz)"
    rec.series(f"{base}/pot_v", run.times_s, np.asarray(run.pots_v)[:, i], name=label)
    rec.series(f"{base}/armature_v", run.times_s, np.asarray(run.armature_v)[:, i], name=label)


def _with_rrd(args, work, every: bool = False):
    """Run ``work(on_run)``; with --rrd, log the runs (``every``, or each law's +5 V step
    from 0 V per joint) and save the recording."""
    if args.rrd is None:
        return work(None)
    from files import claim
    from tasrobot.layouts import CONTROL, new_recording

    with claim(args.rrd, overwrite=args.overwrite, what="--rrd recording") as target:
        rec = new_recording(stages=(CONTROL,))
        seen: set[tuple[str, str]] = set()

        def on_run(row, run) -> None:
            first = (row.joint, row.law) not in seen and row.start_v == 0.0 and row.step_v > 0
            if every or first:
                seen.add((row.joint, row.law))
                log_run(rec, row, run)

        out = work(on_run)
        rec.save(target.path, overwrite=args.overwrite)
    return out


def _pid_override(args, setup):
    """The PID with --kp/--ki/--kd replacing the tuned gains, checked for stability."""
    from dataclasses import replace

    from controllers.compensation.plants import thesis_joint
    from controllers.digital.laws import build_law
    from controllers.digital.pid import PidLaw
    from controllers.digital.pidtune import closed_loop_radius

    law = build_law("pid", (args.joint,), setup)
    given = {k: getattr(args, k) for k in ("kp", "ki", "kd") if getattr(args, k) is not None}
    gains = replace(law.gains[0], **given)
    radius = closed_loop_radius(gains, thesis_joint(args.joint).plant(), law.period_s)
    if radius >= 1.0 and not args.force:
        raise ValueError(
            f"PID Kp={gains.kp:g} Ki={gains.ki:g} Kd={gains.kd:g} destabilises the "
            f"{args.joint}'s loop on its identified plant (closed-loop pole at |z| = "
            f"{radius:.3f}); --force runs it anyway"
        )
    return PidLaw({args.joint: gains}, law.period_s)


def _run_step(args) -> int:
    from controllers.digital.compare import step_run
    from controllers.digital.laws import LAW_NAMES
    from controllers.trajectory.jobfile import MAX_SESSION_S

    if args.volts == 0:
        raise ValueError("--volts must be a non-zero step, V")
    if not 0 < args.duration <= MAX_SESSION_S:
        raise ValueError(
            f"--duration must be in 0..{MAX_SESSION_S:g} s (a session's longest), "
            f"got {args.duration:g}"
        )
    period = 0.005 if args.period is None else args.period
    with named_as_options(args):
        setup, host = _setup(argparse.Namespace(law=[args.law], period=period, host=args.host))
    if any(getattr(args, k) is not None for k in ("kp", "ki", "kd")):
        if args.law != "pid":
            raise ValueError(
                f"--kp/--ki/--kd set the PID's gains: --law must be pid, got {args.law}"
            )
        custom = _pid_override(args, setup)
        setup.override = custom
    if args.law not in LAW_NAMES:
        raise ValueError(f"--law must be one of {', '.join(LAW_NAMES)}, got {args.law!r}")

    def work(on_run):
        row, run = step_run(
            args.law,
            args.joint,
            args.start,
            args.volts,
            setup,
            duration_s=args.duration,
            strict=args.period is not None,
        )
        if on_run is not None:
            on_run(row, run)
        return row, run

    row, run = _with_rrd(args, work, every=True)
    if args.json:
        print_json({"host": host.describe(), "row": row.to_dict(), "period_s": run.period_s})
        return 0
    print(host.describe())
    print(
        f"{row.law} on the {row.joint}: {row.step_v:+g} V from {row.start_v:+g} V, "
        f"{row.loop_rate_hz:.0f} Hz (one sample takes {_duration(row.sample_s)})"
    )
    for label, value, unit in (
        ("overshoot", row.overshoot_pct, "%"),
        ("rise time", row.rise_time_s, "s"),
        ("settling (oscillation) time", row.settling_time_s, "s"),
        ("steady-state error", row.steady_state_error_deg, "deg"),
        ("drive RMS", row.drive_rms_v, "V"),
        ("time in saturation", row.saturated_pct, "%"),
    ):
        print(f"{label:<30}{_fmt(value):>10} {unit}")
    if row.stopped:
        print(f"STOPPED: {row.stopped}")
    return 0


def _run_compare(args) -> int:
    from controllers.digital.compare import compare
    from controllers.digital.laws import LAW_NAMES
    from tasrobot.progress import Progress

    setup, host = _setup_compare(args)
    laws = tuple(args.law or LAW_NAMES)
    job = None if args.no_replay else example_job()

    def work(on_run):
        with Progress(1.0, "control compare", enabled=progress_enabled(args)) as bar:
            return compare(
                setup,
                laws=laws,
                joints=tuple(args.joint or DC_JOINTS),
                job=job,
                progress=bar.set,
                on_run=on_run,
            )

    rows = _with_rrd(args, work)
    if args.json:
        print_json({"host": host.describe(), "rows": [r.to_dict() for r in rows]})
        return 0
    print(host.describe())
    head = ("law", "scenario", "joint", "start", "step", "OS %", "rise s", "settle s")
    head += ("ess °", "track °", "goal °", "Vrms", "sat %", "Hz")
    print("".join(f"{h:>10}" if k > 2 else f"{h:<16}" for k, h in enumerate(head)))
    for r in rows:
        cells = [r.start_v, r.step_v, r.overshoot_pct, r.rise_time_s, r.settling_time_s]
        cells += [r.steady_state_error_deg, r.tracking_rms_deg, r.goal_error_deg]
        cells += [r.drive_rms_v, r.saturated_pct]
        line = f"{r.law:<16}{r.scenario:<16}{r.joint:<16}"
        line += "".join(f"{_fmt(c):>10}" for c in cells) + f"{r.loop_rate_hz:>10.0f}"
        print(line + (f"  STOPPED: {r.stopped}" if r.stopped else ""))
    return 0
