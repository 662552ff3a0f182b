"""End-to-end tests of ``tasrobot demo``: the recording holds what the simulation did."""

import contextlib
import io
import json

import numpy as np
import pytest
from rerun.chunk import RrdReader

from tasrobot.cli import main
from tasrobot.demo.exercise import run_exercise
from tasrobot.demo.stages import trace_joint_angles_deg
from twin.system import Twin
from viz.recording import read_back, series_without_unit


def _scalars(store, entity):
    times, values = read_back(store, entity)
    return times, np.array([v[0] for v in values])


def test_logged_joint_angles_equal_the_simulation(tmp_path, capsys):
    out = tmp_path / "demo.rrd"
    assert main(["demo", "--quick", "--stages", "exercise", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["stages"] == ["exercise"]
    assert summary["exercise"]["damaged"] is False
    # the string coupling: the jaws moved while the gripper motor stood still
    before, after = summary["exercise"]["jaw_opening_rad"]
    assert abs(after - before) > np.radians(0.5)
    pot_before, pot_after = summary["exercise"]["gripper_pot_codes"]
    assert pot_before == pot_after

    # the same exercise again on a fresh, identically seeded twin
    twin = Twin()
    trace = twin.start_trace(50.0)
    run_exercise(twin)
    twin.stop_trace()
    expected = trace_joint_angles_deg(twin, trace)

    store = RrdReader(out).store()
    for name, values in expected.items():
        times, logged = _scalars(store, f"/exercise/joints/{name}_deg")
        np.testing.assert_allclose(times, trace.times, atol=1e-9)
        np.testing.assert_allclose(logged, values, rtol=0, atol=1e-9)
    schema = str(store.schema())
    for entity in (
        "/exercise/arm/upper_arm:Transform3D",
        "/exercise/arm/string:LineStrips3D",
        "/exercise/body/reference_v",
        "/exercise/register_0",
        "/exercise/events",
    ):
        assert entity in schema


@pytest.fixture(scope="module")
def quick_demo(tmp_path_factory):
    """``tasrobot demo --quick --json``, run once: (its summary, its recording's path)."""
    out = tmp_path_factory.mktemp("demo") / "all.rrd"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["demo", "--quick", "--out", str(out), "--json"]) == 0
    return json.loads(printed.getvalue()), out


def test_quick_demo_runs_every_stage(quick_demo):
    summary, out = quick_demo
    assert summary["stages"] == ["exercise", "identify", "design", "replay"]
    for joint in ("body", "shoulder", "elbow"):
        assert 0.0 < summary["identify"][joint]["fit_percent"] <= 100.0
        assert summary["design"][joint]["twin_step"]["overshoot_pct"] is not None
        # the design stage starts from the identification stage's models
        assert summary["design"][joint]["plant_source"].startswith("identified on the twin")
    assert summary["replay"]["replay"]["damage"] is False
    store = RrdReader(out).store()
    schema = str(store.schema())
    for entity in ("/identification/body", "/design/elbow/twin_deg", "/joints/body/planned_deg"):
        assert entity in schema
    # every stage's plots read at a glance: a unit on every series; each stage its own arm;
    # the replay's goal points and gripper paths; the design's margins as a table
    assert series_without_unit(store) == []
    for entity in (
        "/exercise/arm/upper_arm:Transform3D",
        "/design/arm/upper_arm:Transform3D",
        "/replay/arm/upper_arm:Transform3D",
        "/replay/paths/goals:Points3D",
        "/replay/paths/planned:LineStrips3D",
        "/replay/paths/executed:LineStrips3D",
        "/design/summary:TextDocument",
    ):
        assert entity in schema
    # stages are laid end to end on one timeline
    t_ex, _ = _scalars(store, "/exercise/joints/body_deg")
    t_rep, _ = _scalars(store, "/joints/body/executed_deg")
    assert t_rep.min() > t_ex.max()


def test_the_identification_stage_draws_each_joint_arm_on_its_timeline(quick_demo):
    store = RrdReader(quick_demo[1]).store()
    for joint in ("body", "shoulder", "elbow"):
        t_pot, _ = _scalars(store, f"/identification/{joint}/measured_v")
        times, poses = read_back(
            store, f"/identification/{joint}/arm/upper_arm", "Transform3D:translation"
        )
        assert len(times) > 100, joint
        # the arm moves on the plots' timeline, within the experiment's span
        assert t_pot.min() <= times.min() and times.max() <= t_pot.max() + 1e-9, joint
        assert times.max() - times.min() > 0.9 * (t_pot.max() - t_pot.min()), joint


def test_existing_output_is_not_overwritten_without_force(tmp_path):
    out = tmp_path / "mine.rrd"
    out.write_bytes(b"keep me")
    assert main(["demo", "--stages", "exercise", "--out", str(out)]) == 2
    assert out.read_bytes() == b"keep me"
    assert main(["demo", "--stages", "nonsense"]) == 2
