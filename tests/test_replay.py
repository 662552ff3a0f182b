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
from controllers.trajectory.replay import EXAMPLE_SESSION, compile_recording, replay, teach
from viz.recording import read_back


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    work = tmp_path_factory.mktemp("replay")
    learned, _ = teach(EXAMPLE_SESSION, work / "PICK.DAT", overwrite=True)
    job, report, job_path = compile_recording(work / "PICK.DAT")
    result, twin = replay(job_path, cycles=5)
    return work, learned, job, report, result, twin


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


def test_rerun_recording(run, tmp_path) -> None:
    """Planned and executed joints, wrist registers and tension read back as logged."""
    from rerun.chunk import RrdReader

    result, twin = run[4], run[5]
    store = RrdReader(result.save_rrd(tmp_path / "replay.rrd", twin.arm.model)).store()
    for j, name in enumerate(("body", "shoulder", "elbow")):
        t, v = read_back(store, f"/joints/{name}/executed_deg", "Scalars:scalars")
        np.testing.assert_allclose(t, result.times, atol=1e-9)
        np.testing.assert_allclose(np.ravel(v), result.executed_deg[:, j], rtol=1e-12)
        t, v = read_back(store, f"/joints/{name}/planned_deg", "Scalars:scalars")
        ok = np.isfinite(result.planned_deg[:, j])
        np.testing.assert_allclose(np.ravel(v)[ok], result.planned_deg[ok, j], rtol=1e-12)
    _, v = read_back(store, "/wrist/roll_register", "Scalars:scalars")
    np.testing.assert_array_equal(np.ravel(v), result.wrist_counters[:, 1])
    _, v = read_back(store, "/gripper/string_tension_n", "Scalars:scalars")
    assert len(v) == result.times.size
    t, labels = read_back(store, "/gripper/events", "TextLog:text")
    assert len(labels) == 10
    assert [x[0].split()[0] for x in labels[:2]] == ["open", "close"]


def test_replay_recording_holds_goal_points_and_3d_paths(run, tmp_path) -> None:
    """Goal points, planned and executed gripper paths, a cycle timeline; units on every plot."""
    import mujoco
    from rerun.chunk import RrdReader

    from viz.recording import series_without_unit

    result, twin = run[4], run[5]
    model = twin.arm.model
    store = RrdReader(result.save_rrd(tmp_path / "replay.rrd", model)).store()
    assert series_without_unit(store) == []
    schema = str(store.schema())
    assert "/replay/paths/executed:LineStrips3D:strips" in schema
    assert "/replay/paths/gripper:Points3D:positions" in schema

    # one goal point per taught section, at the jaws' centre of the taught angles
    _, goals = read_back(store, "/replay/paths/goals", "Points3D:positions")
    goals = np.array(goals[0])
    assert goals.shape == (len(result.job.sections), 3)
    data = mujoco.MjData(model)
    site = model.site("grip_centre").id
    row = next(r for r in result.goal_rows if r["cycle"] == 0 and r["section"] == 0)
    i = int(np.searchsorted(result.times, row["t_leave_s"]))
    data.qpos[:] = result.qpos[i]
    for j, name in enumerate(("body", "shoulder", "elbow")):
        adr = model.jnt_qposadr[model.joint(name).id]
        data.qpos[adr] += np.radians(row["taught_deg"][j] - row["executed_deg"][j])
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(goals[0], data.site_xpos[site], atol=1e-6)
    # the executed path passes within 1 cm of every goal point (the goal errors are < 1°)
    _, strips = read_back(store, "/replay/paths/executed", "LineStrips3D:strips")
    pts = np.vstack([np.array(s[0]) for s in strips if s and len(s[0])])
    for g in goals:
        assert np.min(np.linalg.norm(pts - g, axis=1)) < 0.01

    # the planned path is static and near the executed one (tracking errors of a few °)
    _, planned = read_back(store, "/replay/paths/planned", "LineStrips3D:strips")
    planned = np.array(planned[0][0])
    assert planned.shape[0] > 100
    gap = [np.min(np.linalg.norm(planned - p, axis=1)) for p in pts[::25]]
    assert np.median(gap) < 0.01

    # the last executed strip ends where the jaws are at its time
    t_ex, _ = read_back(store, "/replay/paths/executed", "LineStrips3D:strips")
    k = int(np.argmin(np.abs(result.times - t_ex[-1])))
    data.qpos[:] = result.qpos[k]
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(np.array(strips[-1][0])[-1], data.site_xpos[site], atol=1e-6)

    # the cycle timeline numbers the cycles 1..N, one "cycle k starts" marker each
    _, labels = read_back(store, "/replay/cycles/events", "TextLog:text")
    assert [x[0] for x in labels] == [f"cycle {c + 1} starts" for c in range(5)]
    cyc_schema = [c for c in store.stream().filter(content="/replay/paths/executed")]
    cycles = set()
    for chunk in cyc_schema:
        rb = chunk.to_record_batch()
        if "cycle" in rb.schema.names:
            cycles |= set(rb.column(rb.schema.names.index("cycle")).to_pylist())
    assert cycles == {1, 2, 3, 4, 5}
    # the arm is on the cycle timeline too (else it would fall apart when a cycle is picked)
    arm_cycles = set()
    for chunk in store.stream().filter(content="/replay/arm/upper_arm"):
        rb = chunk.to_record_batch()
        if "cycle" in rb.schema.names:
            arm_cycles |= set(rb.column(rb.schema.names.index("cycle")).to_pylist())
    assert arm_cycles == {1, 2, 3, 4, 5}
    # the gripper's marker says open and closed
    _, states = read_back(store, "/replay/paths/gripper", "Points3D:labels")
    assert {s[0] for s in states} == {"gripper open", "gripper closed"}


def test_replay_rejects_bad_cycles(run) -> None:
    with pytest.raises(ValueError, match="cycles"):
        replay(run[2], cycles=0)


def test_demo_stage(tmp_path) -> None:
    from controllers.trajectory.replay import demo_stage

    steps = []
    out = demo_stage(
        workdir=tmp_path,
        cycles=3,
        rrd=tmp_path / "demo.rrd",
        progress=lambda d, t: steps.append((d, t)),
    )
    assert out["teach"]["n_taught"] == 8
    assert out["compile"]["points_per_section"] == [5, 2, 5]
    rep = out["replay"]
    assert rep["cycles"] == 3 and not rep["damage"] and rep["gripper_ok"]
    assert max(rep["goal_error_deg"]) < 1.0
    assert (tmp_path / "demo.rrd").exists() and (tmp_path / "BUFFER.JOB").exists()
    assert steps[-1] == (5.0, 5.0)
    json.dumps(out)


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
