"""Tests of controllers.trajectory.replay: teach the example, compile it, replay 5 cycles on the
twin.

The issue's acceptance figures: at every goal point each DC joint within 1 degree of the
taught position and the wrist registers at the taught codes; cycle-to-cycle spread of
each joint's path at most 0.2 degree RMS; the gripper opens and closes at the right goal
points; no string damage; the largest tracking error reported per joint.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from controllers.trajectory.jobfile import read_job, read_recording
from controllers.trajectory.replay import replay


@pytest.fixture
def run(example_replay):
    """(work, learned, job, report, result, twin) of the run's shared example replay."""
    return tuple(example_replay)


def test_teach_and_compile(run) -> None:
    work, learned, job, report, _, _ = run
    assert learned.status == "done" and learned.n_taught == 8
    sets = read_recording(work / "PICK.DAT").sets
    assert np.array_equal(sets[0, :5], sets[-1, :5])  # end point replaced by the start
    assert list(sets[:, 5] > 0) == [False, False, False, True, False, False, False, False]
    assert report.cyclic and report.n_inserted == 2
    assert [s.n_points for s in job.sections] == [5, 2, 5]
    assert read_job(work / "BUFFER.JOB").to_dict() == job.to_dict()


def test_goal_points_and_wrist(run) -> None:
    s = run[4].summary
    assert s.cycles == 5 and s.status == "done"
    assert s.n_goal_visits == 15
    assert max(s.goal_error_deg) < 1.0
    assert s.wrist_ok and s.wrist_register_error == [0, 0]


def test_gripper_and_damage(run) -> None:
    s = run[4].summary
    assert s.gripper_ok
    assert s.gripper_events[0].startswith("open (")
    assert s.gripper_events[0].endswith("at goal 1 of cycle 1")
    reached = int(s.gripper_events[0].split("(")[1].split(")")[0])
    assert run[2].sections[1].gripper <= reached <= run[2].sections[1].gripper + 30
    assert s.gripper_events[1] == "close (0) at goal 2 of cycle 1"
    assert len(s.gripper_events) == 10
    assert not s.damage


def test_every_closed_move_starts_closed(run) -> None:
    """SELFADJ, the closed sections and GO's end: the gripper pot reads 0 at their start."""
    result = run[4]
    for seg in result.log.segments:
        if result.job.sections[seg.section].gripper == 0:
            i = np.searchsorted(result.times, seg.t_start_s)
            assert result.gripper_pot_v[i] * 204.8 < 1.0
    assert result.gripper_pot_v[-1] * 204.8 < 1.0


def test_repeatability(run) -> None:
    s = run[4].summary
    assert all(np.isfinite(s.first_cycle_rms_deg))
    assert max(s.repeatability_rms_deg) <= 0.2


def test_tracking_error_reported(run) -> None:
    result = run[4]
    s = result.summary
    assert len(s.max_tracking_error_deg) == 3 and all(v > 0 for v in s.max_tracking_error_deg)
    # the figure is the largest |planned - executed| over the moving samples
    err = np.abs(result.planned_deg - result.executed_deg)[result.moving].max(axis=0)
    np.testing.assert_allclose(s.max_tracking_error_deg, err, rtol=1e-12)
    assert json.loads(json.dumps(s.to_dict()))["cycles"] == 5


def test_replay_rejects_bad_cycles(run) -> None:
    with pytest.raises(ValueError, match="cycles"):
        replay(run[2], cycles=0)


def test_a_wrist_target_past_its_stop_is_a_hazard_in_the_summary() -> None:
    from controllers.trajectory.compiler import smooth_sets
    from twin.host import HazardWarning

    sets = np.array([[0, 0, 0, 100, 150, 0], [100, 0, 0, 100, 150, 0]])
    job, _ = smooth_sets(sets, cyclic=False)
    job.sections[0].wrist[:] = (300, 150)  # past pitch's stop (0..242), as a hand edit
    with pytest.warns(HazardWarning, match="pitch target 300"):
        result, _ = replay(job, cycles=1, dwell_s=0.0)
    (hazard,) = result.summary.hazards
    assert hazard.startswith("pitch target 300 is past the stop (0..242)")
    assert result.summary.to_dict()["hazards"] == [hazard]
