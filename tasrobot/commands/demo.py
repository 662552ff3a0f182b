"""``tasrobot demo``: the main job — exercise, identify, design, teach and replay.

Wiring only: each stage is a library function of :mod:`tasrobot.demo.stages`, which
runs them in order and lays their recordings end to end on one ``sim_time`` timeline;
this module parses, calls it, writes the one ``.rrd`` and prints the summary.

Stages (``--stages`` picks a subset, in this order):

``exercise``  the twin driven through ``Twin.host``: reference steps with the servo
              loops closed, a wrist move, a gripper cycle, the string coupling
              (:mod:`tasrobot.demo.exercise`);
``identify``  the §4.7 identification of the three DC joints (:mod:`identification`);
``design``    from the identified models to compensators, closed-loop steps of model
              and twin (:mod:`controllers.compensation.design`);
``replay``    teach the example pick-and-place session, compile it, replay it
              (:mod:`controllers.trajectory.replay`).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from tasrobot.live_options import LiveRun, add_live_arguments
from tasrobot.output import print_json, progress_enabled

# the stages' names, without importing the library at parse time (the CLI loads lazily);
# tests/test_demo.py checks they are tasrobot.demo.stages.STAGES
STAGES = ("exercise", "identify", "design", "replay")


#: The command's line in ``tasrobot --help``.
HELP = "run the main job (exercise, identify, design, teach & replay) into demo.rrd"


def add_arguments(p) -> None:
    p.add_argument("--out", default="demo.rrd", help="recording to write (default demo.rrd)")
    p.add_argument(
        "--stages",
        default=",".join(STAGES),
        help=f"comma-separated subset of {','.join(STAGES)} (default: all)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="shorter experiments and three replay cycles (for tests and a first look)",
    )
    p.add_argument(
        "--overwrite",
        "--force",
        dest="overwrite",
        action="store_true",
        help="replace --out if it exists (a file named demo.rrd is always regenerated)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    # --live streams each stage to the viewer as it finishes (the stages build their own
    # twins, so there is no twin to pace: no --realtime here)
    add_live_arguments(p, realtime=False)


def _stages(text: str) -> list[str]:
    chosen = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in chosen if s not in STAGES]
    if bad or not chosen:
        raise ValueError(f"--stages must be a comma-separated subset of {STAGES}, got {text!r}")
    return [s for s in STAGES if s in chosen]


def run(args) -> int:
    from files import claim

    stages = _stages(args.stages)
    overwrite = args.overwrite or Path(args.out).name == "demo.rrd"
    with claim(args.out, overwrite=overwrite, what="--out recording") as target:
        return _run(args, stages, target)


def _run(args, stages: list[str], target) -> int:
    from tasrobot.demo.stages import record_demo
    from tasrobot.layouts import new_recording
    from tasrobot.progress import Progress

    rec = new_recording(app_id="tasrobot_demo", recording_id="tasrobot-demo")
    wall0 = time.perf_counter()
    live = LiveRun(args, rec)
    try:  # each stage's views appear in a live viewer as the stage ends
        enabled = progress_enabled(args)
        _, summary = record_demo(
            stages,
            args.quick,
            rec=rec,
            progress=lambda stage: Progress(1.0, f"{stage:9s}", enabled=enabled),
            after_stage=live.flush,
        )
    finally:
        live.close(quiet=True)
    path = rec.save(target.path, overwrite=target.overwrite)
    summary["recording"] = str(path.resolve())
    summary["wall_s"] = round(time.perf_counter() - wall0, 3)
    summary["sim_time_s"] = round(rec.end_time, 3)
    if args.json:
        print_json(summary)
    else:
        _print_summary(summary)
    return 0


def _num(x, digits: int) -> str:
    return "n/a" if x is None else f"{x:.{digits}f}"


def _print_summary(summary: dict) -> None:
    w = sys.stdout.write
    w(f"tasrobot demo: wrote {summary['recording']}\n")
    w(f"  stages {', '.join(summary['stages'])}; {summary['sim_time_s']:.1f} s simulated ")
    w(f"in {summary['wall_s']:.1f} s wall\n")
    if "exercise" in summary:
        ex = summary["exercise"]
        a, b = ex["jaw_opening_rad"]
        w(f"  exercise: {ex['events']} stages; jaw opening {a * 57.29578:.2f}° -> ")
        w(f"{b * 57.29578:.2f}° when the elbow moved with the gripper open; ")
        w(f"damage {'YES' if ex['damaged'] else 'no'}\n")
    if "identify" in summary:
        for joint, r in summary["identify"].items():
            if joint == "wall_s":
                continue
            w(f"  identify {joint:8s}: fit {r['fit_percent']:5.1f} %  gain {r['k']:.4g} V/s/V ")
            w(f"(through the x16 identification path)  T3 {r['T3']:.4g} s  T4 {r['T4']:.4g} s\n")
    if "design" in summary:
        for joint, r in summary["design"].items():
            if not isinstance(r, dict) or "gain" not in r:
                continue
            ts = r.get("twin_step") or {}
            w(f"  design   {joint:8s}: A {r['gain']:g}  lag ({r['lag']['T1']:g}, ")
            w(f"{r['lag']['T2']:g}) s  PM {r['phase_margin_deg']:.1f}°  twin overshoot ")
            w(f"{ts.get('overshoot_pct', float('nan')):.1f} %  rise ")
            w(f"{ts.get('rise_time_s', float('nan')):.2f} s\n")
    if "replay" in summary:
        r = summary["replay"].get("replay", {})
        goal = ", ".join(_num(x, 2) for x in r.get("goal_error_deg", []))
        spread = ", ".join(_num(x, 3) for x in r.get("repeatability_rms_deg", []))
        w(f"  replay: {r.get('cycles')} cycles; largest goal error (°) {goal}; ")
        w(f"spread RMS (°) {spread}; damage {'YES' if r.get('damage') else 'no'}\n")
    w("  open it with: .venv/bin/rerun " + summary["recording"] + "\n")
