"""Tests of viz.recording: what is logged reads back equal, with a blueprint, from the .rrd."""

import mujoco
import numpy as np
import pytest
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from twin.trace import Trace
from viz.recording import Recording, read_back

XML = """<mujoco><worldbody><geom type="plane" size="1 1 .1"/><site name="s0"/>
<body name="upper" pos="0 0 .1"><joint name="j0" axis="0 0 1"/>
<geom type="capsule" fromto="0 0 0 .2 0 0" size=".02"/><site name="s1" pos=".2 0 0"/>
<body name="lower" pos=".2 0 0"><joint name="j1" axis="0 1 0"/>
<geom type="box" size=".05 .02 .02"/><geom type="cylinder" size=".01 .03"/>
<geom type="sphere" size=".01"/><site name="s2" pos=".1 0 0"/></body></body></worldbody>
<tendon><spatial name="string"><site site="s0"/><site site="s1"/><site site="s2"/></spatial>
</tendon></mujoco>"""


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    model = mujoco.MjModel.from_xml_string(XML)
    t = np.arange(200) * 0.01
    q = np.column_stack([np.sin(t), 0.5 * np.cos(t)])
    tr = Trace(["volts", "qpos[0]"])
    for k in range(50):
        tr.append(0.02 * k, (0.1 * k, 0.0))
    rec = Recording(recording_id="test-viz")
    rec.log_arm(model, t, q)
    rec.series("joints/j0/angle_deg", t, np.degrees(q[:, 0]), name="j0")
    rec.trace("boards", tr)
    rec.events("replay/events", [0.5, 1.5], ["goal 1", "gripper open"])
    path = rec.save(tmp_path_factory.mktemp("rrd") / "viz.rrd")
    return model, t, q, RrdReader(path)


def test_series_read_back_equal(recorded):
    _, t, q, reader = recorded
    times, values = read_back(reader.store(), "/joints/j0/angle_deg", "Scalars:scalars")
    np.testing.assert_allclose(times, t, atol=1e-9)
    np.testing.assert_allclose(np.ravel(values), np.degrees(q[:, 0]), rtol=1e-12)
    times, values = read_back(reader.store(), "/boards/volts", "Scalars:scalars")
    np.testing.assert_allclose(np.ravel(values), 0.1 * np.arange(50), rtol=1e-12)
    assert "/boards/qpos_0" not in str(reader.store().schema())


def test_body_poses_match_kinematics(recorded):
    model, t, q, reader = recorded
    data = mujoco.MjData(model)
    times, trans = read_back(reader.store(), "/arm/lower", "Transform3D:translation")
    assert times.size == t.size
    for k in (0, 77, 199):
        data.qpos[:] = q[k]
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(np.ravel(trans[k]), data.xpos[2], atol=1e-6)
    _, quats = read_back(reader.store(), "/arm/lower", "Transform3D:quaternion")
    data.qpos[:] = q[77]
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(np.ravel(quats[77]), data.xquat[2][[1, 2, 3, 0]], atol=1e-6)


def test_string_path_and_static_geoms_and_blueprint(recorded):
    _, t, _, reader = recorded
    schema = str(reader.store().schema())
    for col in (
        "/arm/upper/geom_1:Capsules3D",
        "/arm/lower/geom_2:Boxes3D",
        "/arm/lower/geom_3:Cylinders3D",
        "/arm/lower/geom_4:Ellipsoids3D",
    ):
        assert col in schema
    _, strips = read_back(reader.store(), "/arm/string", "LineStrips3D:strips")
    assert len(strips) == t.size and len(strips[0][0]) == 3
    _, text = read_back(reader.store(), "/replay/events", "TextLog:text")
    assert [x[0] for x in text] == ["goal 1", "gripper open"]
    assert any(b.kind == "blueprint" for b in reader.blueprints())


def test_bad_input():
    rec = Recording()
    with pytest.raises(ValueError, match="differ in length"):
        rec.series("a/b", [0, 1], [1.0])
    with pytest.raises(ValueError, match="not under arm"):
        rec.series("arm/x", [0], [1.0])
    with pytest.raises(ValueError, match="labels"):
        rec.events("e", [0.0], [])
    model = mujoco.MjModel.from_xml_string(XML)
    with pytest.raises(ValueError, match="qpos must be"):
        rec.log_arm(model, [0.0], np.zeros((1, 3)))


def test_time_offset_lays_stages_end_to_end(tmp_path):
    rec = Recording(recording_id="offset")
    rec.series("a/x", [0.0, 1.0], [1.0, 2.0])
    assert rec.end_time == 1.0
    rec.time_offset = rec.end_time + 0.5
    rec.series("a/y", [0.0, 2.0], [3.0, 4.0])
    assert rec.end_time == 3.5
    reader = RrdReader(rec.save(tmp_path / "o.rrd"))
    times, values = read_back(reader.store(), "/a/y", "Scalars:scalars")
    np.testing.assert_allclose(times, [1.5, 3.5], atol=1e-9)


def _views(container) -> dict:
    """Every time-series view under a blueprint container, by name, with its contents."""
    out = {}
    for c in getattr(container, "contents", []):
        if isinstance(c, rrb.TimeSeriesView):
            out[c.name] = c
        else:
            out.update(_views(c))
    return out


def test_blueprint_views_list_their_own_series_only():
    from viz.layout import Panel, Stage

    bench = Stage(
        name="bench",
        prefixes=("bench",),
        joints=("body", "elbow"),
        panels=(
            Panel(
                "loops", "{j}: reference and pot (V)", ("bench/{j}/reference_v", "bench/{j}/pot_v")
            ),
            Panel("loops", "armature drive (V)", ("bench/*/armature_v",), by_joint=True),
            Panel("registers", "latch registers (code)", ("bench/register_*",)),
        ),
    )
    rec = Recording(stages=[bench])
    for path in ("bench/register_0", "bench/body/pot_v", "bench/body/armature_v"):
        rec.series(path, [0.0], [1.0])
    views = {k: list(v.contents) for k, v in _views(rec.blueprint().root_container).items()}
    assert views == {
        "body: reference and pot (V)": ["/bench/body/pot_v"],
        "armature drive (V)": ["/bench/body/armature_v"],
        "latch registers (code)": ["/bench/register_0"],
    }


def test_planes_are_left_to_the_viewer_grid(recorded):
    _, _, _, reader = recorded
    assert "/arm/geom_0" not in str(reader.store().schema())  # geom 0 is the plane


def test_each_plot_spans_its_own_samples():
    rec = Recording()
    rec.series("a/x", [1.0, 3.0], [1.0, 2.0])
    rec.series("a/y", [2.0, 5.0], [1.0, 2.0])
    rec.time_offset = 100.0
    rec.series("b/z", [0.0, 2.5], [1.0, 2.0])
    views = _views(rec.blueprint().root_container)
    spans = {
        name: views[name].properties["TimeAxis"].view_range.as_arrow_array().to_pylist()[0]
        for name in ("a (?)", "b (?)")
    }
    assert spans == {
        "a (?)": {"start": 1_000_000_000, "end": 5_000_000_000},
        "b (?)": {"start": 100_000_000_000, "end": 102_500_000_000},
    }


def test_a_series_without_a_unit_is_reported(tmp_path):
    from viz.recording import series_names, series_without_unit

    rec = Recording(recording_id="units")
    rec.series("joints/body/executed_deg", [0.0, 1.0], [1.0, 2.0], name="executed")
    rec.series("misc/thing", [0.0, 1.0], [1.0, 2.0])
    store = RrdReader(rec.save(tmp_path / "u.rrd")).store()
    assert series_names(store) == {
        "/joints/body/executed_deg": "executed (°)",
        "/misc/thing": "thing",
    }
    assert series_without_unit(store) == ["/misc/thing"]


@pytest.mark.parametrize(
    "argv",
    [
        ["step", "--joint", "elbow", "--volts", "3", "--duration", "1.5"],
        ["identify", "--joint", "elbow", "--samples", "200"],
        ["design", "--joint", "elbow"],
    ],
    ids=["step", "identify", "design"],
)
def test_every_scalar_of_a_job_recording_carries_a_unit(argv, tmp_path, capsys):
    """Each single-job recording read back: a unit on every series, its arm where it moved."""
    from tasrobot.cli import main
    from viz.recording import series_names, series_without_unit

    rrd = tmp_path / f"{argv[0]}.rrd"
    assert main([*argv, "--json", "--rrd", str(rrd)]) == 0
    capsys.readouterr()
    store = RrdReader(rrd).store()
    names = series_names(store)
    assert len(names) >= 3
    assert series_without_unit(store) == []
    if argv[0] == "identify":
        assert "/identification/elbow/theta/B1" in names
        assert "/identification/elbow/p_diag/A3" in names
    elif argv[0] == "design":
        assert set(names) == {f"/design/elbow/{n}_deg" for n in ("model", "reference", "twin")}
        assert "/design/arm/upper_arm:Transform3D" in str(store.schema())
        assert "/design/elbow/summary:TextDocument" in str(store.schema())
    else:
        assert "/arm/base:Transform3D" in str(store.schema())
        # the ADC's samples lie on the twin's pot trace (one time axis, not shifted)
        t_adc, v_adc = read_back(store, "/step/elbow/pot_v")
        t_pot, v_pot = read_back(store, "/twin/elbow/pot_v")
        gap = np.interp(t_adc, t_pot, np.ravel(v_pot)) - np.ravel(v_adc)
        assert np.max(np.abs(gap)) < 0.02  # V: a few ADC codes (2.44 mV each)
