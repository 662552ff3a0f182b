"""What ``design --rrd``, ``replay --rrd`` and the demo log to a Rerun recording.

The libraries hand their results up (:class:`controllers.compensation.design.DesignResult`,
:class:`controllers.trajectory.replay.ReplayResult`); this module turns them into entities
of a :class:`viz.recording.Recording`:

- a design's +5 V steps of the model and the twin in degrees (§5.5, Tables 5.5-5/5.5-6),
  the twin's arm as the step moved it, and its margins as a table;
- a replay (§7.2, Fig. 8-1): the 3D arm, planned against executed joint angles, the
  tracking error, the wrist registers, the gripper pot and the string tension, the goal
  points and gripper events, and the gripper's planned and executed paths in 3D.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from thesis import DC_JOINTS

__all__ = [
    "log_design",
    "log_replay",
    "save_design_recording",
    "save_replay_recording",
]


def log_design(recording: Any, res: Any, twin: Any = None) -> None:
    """Log one design's steps (degrees, on the twin's clock).

    Parameters
    ----------
    recording
        A :class:`viz.recording.Recording`.
    res
        The :class:`controllers.compensation.design.DesignResult`.
    twin
        Any twin of the arm's model, for its geometry (``None``: no 3D arm).

    Returns
    -------
    None
        Logs ``design/<joint>/model_deg``, ``reference_deg`` and ``twin_deg`` (°, s);
        the arm's motion under ``design/arm`` when the twin's step carried its qpos.
    """
    name = res.joint.name
    tr = res.twin_response
    t0 = tr.step_time_s if (tr is not None and math.isfinite(tr.step_time_s)) else 0.0
    m = res.model_response
    kb = res.joint.kb_v_per_deg
    recording.series(f"design/{name}/model_deg", m.t + t0, m.c / kb)
    recording.series(f"design/{name}/reference_deg", m.t + t0, m.r / kb)
    if tr is not None:
        recording.series(f"design/{name}/twin_deg", tr.t + t0, tr.c / kb)
        if twin is not None and tr.qpos is not None and tr.qpos_times is not None:
            recording.log_arm(twin.arm.model, tr.qpos_times, tr.qpos, entity="design/arm")


def save_design_recording(path: str | os.PathLike, res: Any, *, overwrite: bool = False) -> None:
    """Write a design as a recording of its own: its steps and its margins as a table.

    Parameters
    ----------
    path
        The ``.rrd`` file to write.
    res
        The :class:`controllers.compensation.design.DesignResult`.
    overwrite
        Replace an existing file.

    Returns
    -------
    None
        The arm is drawn with a fresh twin's geometry (the step ran on the design's own
        twin); the table gives A, T1, T2 (s), PM (°), GM (dB) and both overshoots (%).
    """
    from tasrobot.layouts import new_recording
    from twin.system import Twin

    rec = new_recording(app_id="tasrobot")
    log_design(rec, res, Twin())
    ex = res.exact
    ts = res.twin_step
    rec.document(
        f"design/{res.joint.name}/summary",
        "| A | T1 (s) | T2 (s) | PM (°) | GM (dB) | model overshoot (%) | twin overshoot (%) |\n"
        "|---|---|---|---|---|---|---|\n"
        f"| {res.gain:g} | {res.t1_s:g} | {res.t2_s:g} | {ex.phase_margin_deg:.1f} "
        f"| {ex.gain_margin_db:.1f} | {res.model_step.overshoot_pct:.1f} "
        f"| {'-' if ts is None else f'{ts.overshoot_pct:.1f}'} |\n",
    )
    rec.save(path, overwrite=overwrite)


def save_replay_recording(
    path: str | os.PathLike, result: Any, model: Any, *, overwrite: bool = False
) -> Path:
    """Write a replay as a recording of its own (:func:`log_replay`).

    Parameters
    ----------
    path, overwrite
        As `save_design_recording`.
    result
        The :class:`controllers.trajectory.replay.ReplayResult`.
    model
        The compiled MuJoCo model the replay's qpos rows belong to.

    Returns
    -------
    Path
        The file written.
    """
    from tasrobot.layouts import new_recording

    rec = new_recording(app_id="tasrobot-replay")
    log_replay(rec, result, model)
    return rec.save(path, overwrite=overwrite)


def log_replay(rec: Any, result: Any, model: Any) -> None:
    """Log a replay: the 3D arm, planned against executed motion, markers, wrist, tension.

    Parameters
    ----------
    rec
        A :class:`viz.recording.Recording`.
    result
        The :class:`controllers.trajectory.replay.ReplayResult` (times in s, angles in °).
    model
        The compiled MuJoCo model the replay's qpos rows belong to.

    Returns
    -------
    None
        Joint angles under ``joints/<joint>/`` (°), ``wrist/`` (counts), ``gripper/`` (V,
        N), the goal and gripper events, the arm under ``replay/arm`` and the 3D paths
        under ``replay/paths``.
    """
    _log_arm_on_cycles(rec, result, model)
    t = result.times
    for j, name in enumerate(DC_JOINTS):
        rec.series(f"joints/{name}/planned_deg", t, result.planned_deg[:, j], name="planned")
        rec.series(f"joints/{name}/executed_deg", t, result.executed_deg[:, j], name="executed")
        err = np.where(result.moving, result.planned_deg[:, j] - result.executed_deg[:, j], 0.0)
        rec.series(f"joints/{name}/tracking_error_deg", t, err, name="error")
    rec.series("wrist/pitch_register", t, result.wrist_counters[:, 0], name="pitch")
    rec.series("wrist/roll_register", t, result.wrist_counters[:, 1], name="roll")
    rec.series("gripper/pot_v", t, result.gripper_pot_v, name="gripper pot")
    rec.series("gripper/string_tension_n", t, result.tension_n, name="string tension")
    _log_goals(rec, result.goal_rows)
    ev = result.log.gripper
    rec.events("gripper/events", [e.t_s for e in ev], [f"{e.action} ({e.pot_code})" for e in ev])
    _log_paths_3d(rec, result, model)


def _log_arm_on_cycles(rec: Any, result: Any, model: Any) -> None:
    """The 3D arm at <= 50 frames a second (smooth to the eye, a quarter of the file),
    also on the ``cycle`` timeline."""
    t = result.times
    every = max(1, int(round(0.02 / np.median(np.diff(t))))) if t.size > 1 else 1
    t_arm = t[::every]
    starts = result.cycle_starts()
    cycle = np.clip(np.searchsorted(starts, t_arm, side="right"), 1, None) if starts else None
    rec.log_arm(model, t_arm, result.qpos[::every], entity="replay/arm", cycle=cycle)


def _log_goals(rec: Any, goal_rows: list[dict]) -> None:
    """Each goal-point visit as a marker event and as the taught angle (°) of each joint."""
    times = [r["t_leave_s"] for r in goal_rows]
    rec.events(
        "goals/events",
        times,
        [f"goal: cycle {r['cycle'] + 1} section {r['section'] + 1}" for r in goal_rows],
    )
    for j, name in enumerate(DC_JOINTS):
        taught = [r["taught_deg"][j] for r in goal_rows]
        rec.series(f"joints/{name}/goal_deg", times, taught, name="taught goal", points=True)


def _log_paths_3d(rec: Any, result: Any, model: Any) -> None:
    """Goal points, the gripper's planned and executed paths, a ``cycle`` timeline."""
    from viz.recording import GoalPoint

    offset = np.radians(result.planned_deg - result.executed_deg)
    goals = [
        GoalPoint(
            time_s=r["t_leave_s"],
            cycle=r["cycle"],
            section=r["section"],
            offset_rad=np.radians(np.subtract(r["taught_deg"], r["executed_deg"])),
        )
        for r in result.goal_rows
    ]
    rec.log_replay_paths(
        model,
        result.times,
        result.qpos,
        offset,
        cycle_starts_s=result.cycle_starts(),
        goals=goals,
        gripper_events=[(e.t_s, e.action) for e in result.log.gripper],
        entity="replay/paths",
        cycle_events="replay/cycles/events",
    )
