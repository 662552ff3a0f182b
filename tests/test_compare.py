"""The comparison: the planned path of a job, one step's row, a stopped run's row."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.digital.compare import LawRun, planned_path, step_run
from controllers.digital.laws import LawSetup
from controllers.trajectory.jobfile import JobSection


class _Job:
    def __init__(self, sections):
        self.sections = sections


def test_planned_path_is_the_sections_polynomials_with_dwells():
    coef = np.zeros((1, 3, 6))
    coef[0, :, 0] = [0.0, 100.0, -50.0]
    coef[0, :, 1] = [0.2, 0.0, 0.1]  # codes per ms
    sec = JobSection(gripper=0, wrist=np.zeros((1, 2)), coef=coef, times_ms=np.array([1000.0]))
    ref, duration, goals = planned_path(_Job([sec]), dwell_s=0.5)
    assert duration == pytest.approx(1.5)
    assert np.allclose(ref(0.5) * 204.8, [100.0, 100.0, 0.0])
    assert np.allclose(ref(1.2) * 204.8, [200.0, 100.0, 50.0])  # the dwell holds the end
    assert goals[0][0] == pytest.approx(1.5)
    assert np.allclose(goals[0][1] * 204.8, [200.0, 100.0, 50.0])


def test_a_step_row_has_the_step_metrics_and_the_host_rate():
    row, run = step_run("lag_host", "elbow", 0.0, 2.0, LawSetup(), duration_s=1.5)
    assert isinstance(row, LawRun) and row.stopped == ""
    assert row.loop_rate_hz == pytest.approx(200.0)
    assert math.isfinite(row.overshoot_pct) and row.rise_time_s < 1.5
    assert 0.0 < row.drive_rms_v <= 13.0 and row.host == "1987"
