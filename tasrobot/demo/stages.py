"""The main job's four stages as library functions, laid end to end on one ``sim_time``
timeline in one ``viz.recording.Recording`` (the thesis's work in its order: §5.5 servo steps
and the §2.1 wrist and gripper, §4.7 identification, §5.5 design, §7.2 teach and replay).

* :func:`exercise_stage` — the twin driven through ``Twin.host``
  (:func:`tasrobot.demo.exercise.run_exercise`), traced and logged;
* :func:`identify_stage` — the §4.7 identification of the three DC joints
  (:func:`identification.workflow.identify_joints`);
* :func:`design_stage` — from the identified models to compensators
  (:func:`tasrobot.demo.compensators.design_joints`) and their table;
* :func:`replay_stage` — teach, compile and replay the example session
  (:func:`tasrobot.demo.teach_replay.teach_compile_replay`);
* :func:`record_demo` — the chosen stages in order, each handing the next what it needs.

Every stage takes ``(rec, quick, set_progress, results)``: the recording, the short
variant's flag, a callable given the stage's fraction done, and the dict one stage hands
to the next (the identified models). ``tasrobot demo`` only parses, calls and prints.
"""

from __future__ import annotations

import contextlib
import tempfile
import time
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = [
    "STAGES",
    "STAGE_FUNCS",
    "record_demo",
    "exercise_stage",
    "identify_stage",
    "design_stage",
    "replay_stage",
    "trace_joint_angles_deg",
    "design_table_markdown",
]

STAGES = ("exercise", "identify", "design", "replay")


class _NoBar:
    def set(self, fraction: float) -> None:
        pass


def record_demo(
    stages: list[str],
    quick: bool,
    *,
    rec=None,
    progress: Callable[[str], Any] | None = None,
    after_stage: Callable[[], None] | None = None,
):
    """Run ``stages`` in order into one ``viz.recording.Recording``; return it and the summary.

    ``rec``: the recording to log into (a new one when None); ``progress(stage)``: a
    context manager whose value has ``set(fraction)`` (a progress bar), or None for none;
    ``after_stage()`` is called as each stage ends (a live view flushes there).
    """
    from tasrobot.layouts import new_recording

    bad = [s for s in stages if s not in STAGES]
    if bad:
        raise ValueError(f"stages must be among {STAGES}, got {bad}")
    if rec is None:
        rec = new_recording(app_id="tasrobot_demo", recording_id="tasrobot-demo")
    summary: dict = {"stages": list(stages)}
    results: dict = {}  # what one stage hands to the next (the identified models)
    for stage in stages:
        t_stage = time.perf_counter()
        rec.time_offset = rec.end_time + (1.0 if rec.end_time else 0.0)
        bar_cm = progress(stage) if progress is not None else contextlib.nullcontext(_NoBar())
        with bar_cm as bar:
            summary[stage] = STAGE_FUNCS[stage](rec, quick, bar.set, results)
        summary[stage]["wall_s"] = round(time.perf_counter() - t_stage, 3)
        if after_stage is not None:
            after_stage()
    return rec, summary


def exercise_stage(rec, quick: bool, set_progress, results: dict) -> dict:
    """The exercise on a fresh twin, traced at 50 Hz: arm, trace, joint angles, events."""
    from tasrobot.demo.exercise import run_exercise
    from twin.system import Twin
    from twin.trace import qpos_of

    twin = Twin()
    trace = twin.start_trace(50.0)
    result = run_exercise(twin, progress=set_progress)
    twin.stop_trace()
    rec.log_arm(twin.arm.model, trace.times, qpos_of(trace, twin.arm.nq), entity="exercise/arm")
    rec.trace("exercise", trace)
    angles = trace_joint_angles_deg(twin, trace)
    for name, values in angles.items():
        rec.series(f"exercise/joints/{name}_deg", trace.times, values, name=name)
    rec.events("exercise/events", [e.t_s for e in result.events], [e.label for e in result.events])
    out = result.to_dict()
    out.pop("events")
    out["events"] = len(result.events)
    out["sim_time_s"] = round(twin.time, 3)
    return out


def trace_joint_angles_deg(twin, trace) -> dict[str, np.ndarray]:
    """Joint angles (°) of body..roll from a trace's qpos columns."""
    from twin.trace import qpos_of

    q = qpos_of(trace, twin.arm.nq)
    return {name: np.degrees(a) for name, a in twin.arm.angles_of_qpos(q).items()}


def identify_stage(rec, quick: bool, set_progress, results: dict) -> dict:
    """SYSID on the three DC joints; fit and continuous model per joint, and each joint's
    arm as the PRBS moved it."""
    from identification.workflow import identify_joints, log_to_recording
    from twin.system import Twin

    overrides = {"samples": 600} if quick else {}
    identified = identify_joints(
        overrides=overrides, fraction=set_progress, results=True, motion_rate_hz=25.0
    )
    model = Twin().arm.model  # the geometry of the arm each run moved (§4.5 fixture)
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


def design_stage(rec, quick: bool, set_progress, results: dict) -> dict:
    """Compensators from the identified models (or the thesis's), model and twin steps."""
    from tasrobot.demo.compensators import design_joints
    from twin.system import Twin

    twin = Twin()
    summary = design_joints(
        twin,
        rec,
        identified=results.get("identified"),
        identification_samples=600 if quick else None,
        duration_s=4.0 if quick else 6.0,
        progress=set_progress,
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


def replay_stage(rec, quick: bool, set_progress, results: dict) -> dict:
    """Teach the example session, compile it and replay it (3 cycles quick, else 5)."""
    from tasrobot.demo.teach_replay import teach_compile_replay

    with tempfile.TemporaryDirectory(prefix="tasrobot-demo-") as workdir:
        return teach_compile_replay(
            rerun=rec,
            workdir=workdir,
            cycles=3 if quick else 5,
            progress=lambda done, total=1.0: set_progress(done / total if total else done),
        )


STAGE_FUNCS = {
    "exercise": exercise_stage,
    "identify": identify_stage,
    "design": design_stage,
    "replay": replay_stage,
}


def _num(x, digits: int) -> str:
    return "n/a" if x is None else f"{x:.{digits}f}"
