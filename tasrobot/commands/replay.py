"""``tasrobot replay``: run a compiled job on the twin with GO and measure it (§7.2d, Fig. 8-1).

    tasrobot replay JOB [--cycles N] [--dwell S] [--rrd FILE] [--json]

A fresh twin is ALIGNed (the initializing stage), GO brings the arm to the start with
SELFADJ and repeats the job ``N`` times (default 5; a non-cyclic job runs once). The
summary gives, per DC joint (body, shoulder, elbow), the largest goal-point error, the
cycle-to-cycle repeatability (RMS, cycles 2..N) and the largest tracking error during
motion, plus the wrist registers at the goal points, the gripper events and whether
the twin reported string damage. ``--rrd`` saves a Rerun recording (3D arm, planned
against executed joints, goal and gripper markers, wrist registers, string tension).
"""

from __future__ import annotations

import argparse

from tasrobot.output import print_json
from tasrobot.progress import Progress

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "replay",
        help="replay a compiled job on the twin (GO) and summarise the motion",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("job", help="job file written by `tasrobot compile` (BUFFER.JOB)")
    p.add_argument("--cycles", type=int, default=5, help="repetitions, >= 1 (default 5)")
    p.add_argument(
        "--dwell", type=float, default=6.0, help="dwell at goal points, s (default 6; 0 = GO)"
    )
    p.add_argument("--rrd", default=None, help="save a Rerun recording to this file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _row(name: str, values, fmt: str = "{:10.3f}") -> str:
    return f"{name:28s}" + "".join(fmt.format(v) for v in values)


def run(args) -> int:
    from controllers.replay import replay

    if args.cycles < 1:
        raise ValueError(f"--cycles must be >= 1, got {args.cycles}")
    if not args.dwell >= 0:
        raise ValueError(f"--dwell must be >= 0 s, got {args.dwell}")
    bar = Progress(args.cycles, "replay", enabled=not args.json)
    with bar:
        result, twin = replay(
            args.job, cycles=args.cycles, dwell_s=args.dwell, progress=lambda d, _t: bar.set(d)
        )
    s = result.summary.to_dict()
    if args.rrd:
        s["rrd"] = str(result.save_rrd(args.rrd, twin.arm.model))
    if args.json:
        print_json(s)
        return 0
    print(f"cycles {s['cycles']} ({s['status']}), {s['n_goal_visits']} goal-point visits")
    print(f"{'':28s}{'body':>10s}{'shoulder':>10s}{'elbow':>10s}")
    print(_row("goal error (deg, max)", s["goal_error_deg"]))
    print(_row("repeatability (deg RMS)", s["repeatability_rms_deg"]))
    print(_row("first cycle vs steady (RMS)", s["first_cycle_rms_deg"]))
    print(_row("tracking error (deg, max)", s["max_tracking_error_deg"]))
    print(
        f"wrist registers at goals    {'as taught' if s['wrist_ok'] else 'OFF'} "
        f"(max error pitch {s['wrist_register_error'][0]}, roll {s['wrist_register_error'][1]})"
    )
    print(f"gripper                     {'as taught' if s['gripper_ok'] else 'WRONG'}")
    for e in s["gripper_events"]:
        print(f"                            {e}")
    print(f"string damage               {'YES' if s['damage'] else 'no'}")
    print(
        f"commands                    {s['n_commands']} sets, "
        f"{s['command_sets_per_s']:.0f}/s wall, real-time factor {s['realtime_factor']:.2f}"
    )
    if args.rrd:
        print(f"recording                   {s['rrd']}")
    return 0
