"""Tests of tasrobot.demo.stages: the stages run as library calls, in order, into one
recording; the command's stage names are the library's."""

from __future__ import annotations

import numpy as np
import pytest

from tasrobot.commands import demo as demo_command
from tasrobot.demo.stages import (
    STAGES,
    design_table_markdown,
    record_demo,
    trace_joint_angles_deg,
)
from twin.system import Twin
from twin.trace import qpos_of


def test_the_command_names_the_librarys_stages() -> None:
    assert demo_command.STAGES == STAGES


def test_trace_joint_angles_are_the_qpos_columns_in_degrees() -> None:
    twin = Twin()
    trace = twin.start_trace(50.0)
    twin.host.positn([400, -300, 200])
    twin.advance(0.3)
    twin.stop_trace()
    angles = trace_joint_angles_deg(twin, trace)
    q = qpos_of(trace, twin.arm.model.nq)
    for joint in ("body", "shoulder", "elbow", "pitch", "roll"):
        adr = int(twin.arm.model.joint(joint).qposadr[0])
        np.testing.assert_array_equal(angles[joint], np.degrees(q[:, adr]))
    assert np.ptp(angles["body"]) > 0.1  # the arm moved: the columns are not all alike


def test_exercise_stage_alone_with_progress_and_hook() -> None:
    seen, ends = [], []

    class Bar:
        def __init__(self, stage):
            self.stage = stage

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def set(self, fraction):
            seen.append((self.stage, fraction))

    rec, summary = record_demo(
        ["exercise"], True, progress=Bar, after_stage=lambda: ends.append(len(seen))
    )
    assert summary["stages"] == ["exercise"]
    assert summary["exercise"]["events"] > 0 and summary["exercise"]["wall_s"] >= 0
    assert seen and all(stage == "exercise" and 0 <= f <= 1 for stage, f in seen)
    assert ends == [len(seen)]
    assert rec.end_time == pytest.approx(summary["exercise"]["sim_time_s"], abs=0.05)


def test_unknown_stage_is_refused() -> None:
    with pytest.raises(ValueError, match="stages must be among"):
        record_demo(["exercise", "dance"], True)


def test_design_table_lists_each_compensated_joint() -> None:
    summary = {
        "elbow": {
            "gain": 4.0,
            "lag": {"T1": 0.5, "T2": 1.5},
            "phase_margin_deg": 48.04,
            "gain_margin_db": None,
            "twin_step": {"overshoot_pct": 12.34, "rise_time_s": 0.456},
        },
        "wall_s": 1.0,
    }
    table = design_table_markdown(summary)
    assert "| elbow | 4 | 0.5 | 1.5 | 48.0 | n/a | 12.3 | 0.46 |" in table
    assert table.count("\n| ") == 2  # header and one row; wall_s is no joint
