"""``tasrobot replay``: run a compiled job on the twin with GO and measure it (§7.2d, Fig. 8-1).

    tasrobot replay JOB [--cycles N] [--dwell S] [--rrd FILE] [--overwrite] [--json]

A fresh twin is ALIGNed (the initializing stage), GO brings the arm to the start with
SELFADJ and repeats the job ``N`` times (default 5; a non-cyclic job runs once). The
summary gives, per DC joint (body, shoulder, elbow), the largest goal-point error, the
cycle-to-cycle repeatability (RMS, cycles 2..N) and the largest tracking error during
motion, plus the wrist registers at the goal points, the gripper events and whether
the twin reported string damage. ``--rrd`` saves a Rerun recording (3D arm, planned
against executed joints, goal and gripper markers, wrist registers, string tension); an
existing file needs ``--overwrite`` and is checked before the replay starts. The
repeatability needs at least three cycles (cycles 2..N); with fewer, or a non-cyclic
job, it shows ``-``.
"""

from __future__ import annotations

import math

from tasrobot.commands.options import add_json, add_overwrite, check_range
from tasrobot.live_options import LiveRun, add_live_arguments
from tasrobot.output import print_json
from tasrobot.progress import Progress

__all__ = ["HELP", "add_arguments", "run"]


#: The command's line in ``tasrobot --help``.
HELP = "replay a compiled job on the twin (GO) and summarise the motion"


def add_arguments(p) -> None:
    p.add_argument("job", help="job file written by `tasrobot compile` (BUFFER.JOB)")
    p.add_argument("--cycles", type=int, default=5, help="repetitions, 1..1000 (default 5)")
    p.add_argument(
        "--dwell",
        type=float,
        default=None,
        help="dwell at goal points, 0..60 s (default GO's, docs/decisions.md#go-dwell-scan; "
        "0 = the listing's GO)",
    )
    p.add_argument("--rrd", default=None, help="save a Rerun recording to this file")
    add_overwrite(p, "--rrd file")
    add_json(p)
    add_live_arguments(p)


def _row(name: str, values, fmt: str = "{:10.3f}") -> str:
    """One table row; a value that is not a number (None, NaN) shows as ``-``."""
    cells = []
    for v in values:
        ok = isinstance(v, int | float) and math.isfinite(v)
        cells.append(fmt.format(v) if ok else f"{'-':>10s}")
    return f"{name:28s}" + "".join(cells)


def _replay_live(args, job, rrd_target, bar):
    """The replay with the live options: the arm streamed as ALIGN and GO move it, paced
    if asked (the view attaches to replay()'s fresh twin before it runs)."""
    from controllers.trajectory.replay import replay
    from tasrobot.layouts import new_recording
    from tasrobot.recordings import log_replay

    rec = new_recording(app_id="tasrobot-replay")
    live = LiveRun(args, rec)

    def attach(twin) -> None:
        live.attach(twin, prefix=None, trace_rate_hz=50.0)
        live.show_on(bar)

    try:
        with bar:
            result, twin = replay(
                job,
                cycles=args.cycles,
                dwell_s=args.dwell,
                progress=lambda d, _t: bar.set(d),
                on_twin=attach,
            )
        live.detach()
        log_replay(live.final(), result, twin.arm.model)
        s = result.summary.to_dict()
        if rrd_target is not None:
            s["rrd"] = str(rec.save(rrd_target.path, overwrite=args.overwrite))
        if live.pace is not None:
            s["realtime"] = live.pace.to_dict()
    finally:
        live.close(quiet=args.json)
    return result, twin, s


def run(args) -> int:
    from controllers.trajectory.replay import load_job
    from files import claim

    check_range("--cycles", args.cycles, 1, 1000)
    if args.dwell is None:
        from controllers.trajectory.programs.go_program import DEFAULT_DWELL_S

        args.dwell = DEFAULT_DWELL_S
    check_range("--dwell", args.dwell, 0, 60, unit=" s")
    job = load_job(args.job)
    if args.rrd is None:
        return _run(args, job, None)
    with claim(args.rrd, overwrite=args.overwrite, reads=[args.job], what="--rrd recording") as t:
        return _run(args, job, t)


def _run(args, job, rrd_target) -> int:
    from controllers.trajectory.replay import replay
    from tasrobot.recordings import save_replay_recording

    bar = Progress(args.cycles, "replay", enabled=not args.json)
    if args.live or args.connect or args.realtime is not None:
        result, twin, s = _replay_live(args, job, rrd_target, bar)
    else:
        with bar:
            result, twin = replay(
                job, cycles=args.cycles, dwell_s=args.dwell, progress=lambda d, _t: bar.set(d)
            )
        s = result.summary.to_dict()
        if rrd_target is not None:
            written = save_replay_recording(
                rrd_target.path, result, twin.arm.model, overwrite=args.overwrite
            )
            s["rrd"] = str(written)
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
    for h in s["hazards"]:
        print(f"hazard                      {h}")
    print(
        f"commands                    {s['n_commands']} sets, "
        f"{s['command_sets_per_s']:.0f}/s wall, real-time factor {s['realtime_factor']:.2f}"
    )
    if args.rrd:
        print(f"recording                   {s['rrd']}")
    return 0
