"""``tasrobot demo``: the main job — exercise, identify, design, teach and replay.

Wiring only: each stage is a library function; this module runs them in order, lays
their recordings end to end on one ``sim_time`` timeline and writes one ``.rrd``.

Stages (``--stages`` picks a subset, in this order):

``exercise``  the twin driven through ``Twin.host``: reference steps with the servo
              loops closed, a wrist move, a gripper cycle, the string coupling
              (:mod:`controllers.exercise`);
``identify``  the §4.7 identification of the three DC joints (:mod:`identification`);
``design``    from the identified models to compensators, closed-loop steps of model
              and twin (:mod:`controllers.design`);
``replay``    teach the example pick-and-place session, compile it, replay it
              (:mod:`controllers.replay`).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from tasrobot.live import LiveRun, add_live_arguments
from tasrobot.output import print_json, progress_enabled

STAGES = ("exercise", "identify", "design", "replay")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "demo",
        help="run the main job (exercise, identify, design, teach & replay) into demo.rrd",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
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
        "--overwrite", "--force", dest="overwrite", action="store_true",
        help="replace --out if it exists (a file named demo.rrd is always regenerated)",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    # --live streams each stage to the viewer as it finishes (the stages build their own
    # twins, so there is no twin to pace: no --realtime here)
    add_live_arguments(p, realtime=False)
    p.set_defaults(func=run)


def _stages(text: str) -> list[str]:
    chosen = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in chosen if s not in STAGES]
    if bad or not chosen:
        raise ValueError(f"--stages must be a comma-separated subset of {STAGES}, got {text!r}")
    return [s for s in STAGES if s in chosen]


def run(args) -> int:
    from twin.files import claim

    stages = _stages(args.stages)
    overwrite = args.overwrite or Path(args.out).name == "demo.rrd"
    with claim(args.out, overwrite=overwrite, what="--out recording") as target:
        return _run(args, stages, target)


def _run(args, stages: list[str], target) -> int:
    from twin.viz import Recording

    rec = Recording(app_id="tasrobot_demo", recording_id="tasrobot-demo")
    wall0 = time.perf_counter()
    live = LiveRun(args, rec)
    try:  # each stage's views appear in a live viewer as the stage ends
        _, summary = record_demo(
            stages, args.quick, progress=progress_enabled(args), rec=rec, after_stage=live.flush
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


def record_demo(
    stages: list[str], quick: bool, progress: bool = False, *, rec=None, after_stage=None
):
    """Run ``stages`` in order into one ``twin.viz.Recording``; return it and the summary.

    ``rec``: the recording to log into (a new one when None); ``after_stage()`` is called
    as each stage ends (a live view flushes there).
    """
    from tasrobot.progress import Progress
    from twin.viz import Recording

    if rec is None:
        rec = Recording(app_id="tasrobot_demo", recording_id="tasrobot-demo")
    summary: dict = {"stages": stages}
    results: dict = {}  # what one stage hands to the next (the identified models)
    for stage in stages:
        t_stage = time.perf_counter()
        rec.time_offset = rec.end_time + (1.0 if rec.end_time else 0.0)
        with Progress(1.0, f"{stage:9s}", enabled=progress) as bar:
            summary[stage] = STAGE_FUNCS[stage](rec, quick, bar, results)
        summary[stage]["wall_s"] = round(time.perf_counter() - t_stage, 3)
        if after_stage is not None:
            after_stage()
    return rec, summary


# --------------------------------------------------------------------------- stages
def _exercise(rec, quick: bool, bar, results: dict) -> dict:
    from controllers.exercise import run_exercise
    from twin.system import Twin
    from twin.trace import qpos_of

    twin = Twin()
    trace = twin.start_trace(50.0)
    result = run_exercise(twin, progress=bar.set)
    twin.stop_trace()
    nq = twin.arm.model.nq
    rec.log_arm(twin.arm.model, trace.times, qpos_of(trace, nq), entity="exercise/arm")
    rec.trace("exercise", trace)
    angles = trace_joint_angles_deg(twin, trace)
    for name, values in angles.items():
        rec.series(f"exercise/joints/{name}_deg", trace.times, values, name=name)
    times, labels = zip(*result.events, strict=True) if result.events else ((), ())
    rec.events("exercise/events", times, labels)
    out = result.to_dict()
    out.pop("events")
    out["events"] = len(result.events)
    out["sim_time_s"] = round(twin.time, 3)
    return out


def trace_joint_angles_deg(twin, trace) -> dict:
    """Joint angles (°) of body..roll from a trace's qpos columns."""
    import mujoco
    import numpy as np

    from twin.trace import qpos_of

    model = twin.arm.model
    q = qpos_of(trace, model.nq)
    out = {}
    for name in ("body", "shoulder", "elbow", "pitch", "roll"):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        out[name] = np.degrees(q[:, model.jnt_qposadr[jid]])
    return out


def _identify(rec, quick: bool, bar, results: dict) -> dict:
    from identification.workflow import identify_joints, log_to_recording
    from twin.system import Twin

    overrides = {"samples": 600} if quick else {}
    done = []

    def tick(joint: str) -> None:
        done.append(joint)
        bar.set(len(done) / 3)

    identified = identify_joints(
        overrides=overrides, progress=tick, results=True, motion_rate_hz=25.0
    )
    model = Twin().arm.model  # the geometry of the arm each run moved
    out = {}
    for joint, res in identified.items():
        log_to_recording(res, rec, prefix=f"identification/{joint}", model=model)
        d = res.to_dict()
        cont = d["continuous"]
        out[joint] = {
            "fit_percent": d["fit_percent"],
            "samples": d["samples"],
            "k": cont["k"],
            "T3": cont["T3"],
            "T4": cont["T4"],
        }
    results["identified"] = identified
    return out


def _design(rec, quick: bool, bar, results: dict) -> dict:
    from controllers.design import demo_stage
    from twin.system import Twin

    twin = Twin()
    summary = demo_stage(
        twin,
        rec,
        identified=results.get("identified"),
        identification_samples=600 if quick else None,
        duration_s=4.0 if quick else 6.0,
        progress=bar.set,
    )
    rec.document("design/summary", design_table_markdown(summary))
    return summary


def design_table_markdown(summary: dict) -> str:
    """The design stage's margins and twin steps as a Markdown table (for the viewer)."""
    rows = [
        "| joint | A | T1 (s) | T2 (s) | PM (°) | GM (dB) | overshoot (%) | rise (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for joint, r in summary.items():
        if not isinstance(r, dict) or "gain" not in r:
            continue
        ts = r.get("twin_step") or {}
        gm = r.get("gain_margin_db")
        rows.append(
            f"| {joint} | {r['gain']:g} | {r['lag']['T1']:g} | {r['lag']['T2']:g} "
            f"| {r['phase_margin_deg']:.1f} | {_num(gm, 1)} "
            f"| {_num(ts.get('overshoot_pct'), 1)} | {_num(ts.get('rise_time_s'), 2)} |"
        )
    return "**Compensators and the twin's +5 V steps**\n\n" + "\n".join(rows) + "\n"


def _replay(rec, quick: bool, bar, results: dict) -> dict:
    from controllers.replay import demo_stage

    with tempfile.TemporaryDirectory(prefix="tasrobot-demo-") as workdir:
        return demo_stage(
            rerun=rec,
            workdir=workdir,
            cycles=3 if quick else 5,
            progress=lambda done, total=1.0: bar.set(done / total if total else done),
        )


STAGE_FUNCS = {
    "exercise": _exercise,
    "identify": _identify,
    "design": _design,
    "replay": _replay,
}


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
