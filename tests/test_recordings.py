"""Tests of tasrobot.recordings: a replay and a design read back from their recordings."""

from __future__ import annotations

import numpy as np
import pytest
from rerun.chunk import RrdReader

from tasrobot.recordings import save_design_recording, save_replay_recording
from viz.recording import read_back


@pytest.fixture
def run(example_replay):
    """The example session taught, compiled and replayed 5 cycles: the result and the twin
    (the run's shared replay)."""
    return example_replay.result, example_replay.twin


def test_rerun_recording(run, tmp_path) -> None:
    """Planned and executed joints, wrist registers and tension read back as logged."""
    result, twin = run
    store = RrdReader(
        save_replay_recording(tmp_path / "replay.rrd", result, twin.arm.model)
    ).store()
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

    from viz.recording import series_without_unit

    result, twin = run
    model = twin.arm.model
    store = RrdReader(save_replay_recording(tmp_path / "replay.rrd", result, model)).store()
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


def test_design_recording_reads_back_the_steps_in_degrees(tmp_path) -> None:
    """Model, reference and twin steps in degrees (volts over the pot's V/°), the arm, a table."""
    from controllers.compensation.design import design

    res = design("elbow", duration_s=3.0)
    path = tmp_path / "design.rrd"
    save_design_recording(path, res)
    store = RrdReader(path).store()
    kb = res.joint.kb_v_per_deg
    tr = res.twin_response
    t, v = read_back(store, "/design/elbow/model_deg")
    np.testing.assert_allclose(np.ravel(v), res.model_response.c / kb, rtol=1e-12)
    np.testing.assert_allclose(t, res.model_response.t + tr.step_time_s, atol=1e-9)
    _, v = read_back(store, "/design/elbow/twin_deg")
    np.testing.assert_allclose(np.ravel(v), tr.c / kb, rtol=1e-12)
    _, v = read_back(store, "/design/elbow/reference_deg")
    assert np.nanmax(np.ravel(v)) == pytest.approx(5.0 / kb, rel=1e-9)
    _, doc = read_back(store, "/design/elbow/summary", "TextDocument:text")
    assert f"| {res.gain:g} | {res.t1_s:g} | {res.t2_s:g} |" in doc[0][0]
    assert "/design/arm/upper_arm:Transform3D:translation" in str(store.schema())
