"""Tests of tasrobot.layouts: the application's stages, their units, colours and tabs."""

import numpy as np
import pytest
import rerun.blueprint as rrb
from conftest import blueprint_plots as _plots
from conftest import walk_blueprint as _walk

from tasrobot.layouts import PARAMETER_COLOURS, STAGES, new_recording
from viz.layout import (
    JOINT_COLOURS,
    ROLE_COLOURS,
    colour_for,
    has_unit,
    series_label,
    short_name,
    stage_of,
    unit_of,
)


@pytest.mark.parametrize(
    "path, unit",
    [
        ("joints/body/executed_deg", "°"),
        ("joints/body/speed_deg_s", "°/s"),
        ("exercise/body/pot_v", "V"),
        ("design/elbow/rise_s", "s"),
        ("gripper/string_tension_n", "N"),
        ("wrist/pitch_register", "counts"),
        ("twin/wrist/roll_counter", "counts"),
        ("exercise/register_3", "code"),
        ("identification/body/theta/B1", "–"),
        ("identification/body/p_diag/A3", "–"),
        ("identification/body/residuals/autocorrelation_bound", "–"),
        ("a/b/something", None),
    ],
)
def test_unit_from_the_path(path, unit):
    assert unit_of(path, STAGES) == unit


def test_series_names_carry_their_unit_once():
    assert series_label("joints/body/executed_deg", "executed", STAGES) == "executed (°)"
    assert series_label("step/body/pot_v", "pot (V)", STAGES) == "pot (V)"  # not "pot (V) (V)"
    assert series_label("design/body/model_deg", None, STAGES) == "model (°)"
    assert series_label("identification/body/modelled_rls_v", None, STAGES) == "model, RLS (V)"
    assert not has_unit(series_label("a/b/something", None, STAGES))
    assert short_name("joints/shoulder/tracking_error_deg", True, STAGES) == "shoulder (°)"


def test_one_colour_per_role_and_the_roles_apart():
    assert colour_for("joints/body/planned_deg", STAGES) == colour_for(
        "exercise/x/planned_deg", STAGES
    )
    assert colour_for("design/body/model_deg", STAGES) == ROLE_COLOURS["model"]
    assert colour_for("identification/body/modelled_v", STAGES) == ROLE_COLOURS["model"]
    assert colour_for("identification/body/measured_v", STAGES) == ROLE_COLOURS["executed"]
    assert colour_for("design/body/twin_deg", STAGES) == ROLE_COLOURS["executed"]
    assert colour_for("design/body/reference_deg", STAGES) == ROLE_COLOURS["reference"]
    assert colour_for("joints/body/tracking_error_deg", STAGES) == ROLE_COLOURS["error"]
    # equation and output errors share a plot: two reds apart
    assert colour_for("identification/body/equation_error_v", STAGES) != colour_for(
        "identification/body/output_error_v", STAGES
    )
    # the five main roles: pairwise at least 80 apart in RGB
    main = [ROLE_COLOURS[r] for r in ("reference", "planned", "executed", "model", "error")]
    for i, a in enumerate(main):
        for b in main[i + 1 :]:
            assert np.linalg.norm(np.subtract(a, b)) > 80
    # a parameter has one colour in its history and in P's diagonal
    for name, colour in PARAMETER_COLOURS.items():
        assert colour_for(f"identification/body/theta/{name}", STAGES) == colour
        assert colour_for(f"identification/body/p_diag/{name}", STAGES) == colour
    # joint colours do not reuse the planned and executed colours
    assert not {ROLE_COLOURS["planned"], ROLE_COLOURS["executed"]} & set(JOINT_COLOURS.values())


def test_stages_from_the_prefix():
    assert stage_of("/exercise/body/pot_v", STAGES) == "exercise"
    assert stage_of("joints/body/planned_deg", STAGES) == "replay"
    assert stage_of("replay/paths/goals", STAGES) == "replay"
    assert stage_of("identification/body/theta/B1", STAGES) == "identification"
    assert stage_of("twin/body/pot_v", STAGES) == "step"
    assert stage_of("nowhere/x", STAGES) == "other"


def _demo_like():
    rec = new_recording()
    t = np.linspace(0.0, 2.0, 50)
    rec.series("exercise/body/reference_v", t, np.ones_like(t))
    rec.series("exercise/body/pot_v", t, t / 2)
    rec.time_offset = 3.0
    for name in ("measured_v", "modelled_v", "theta/B1", "theta/A1", "p_diag/B1"):
        rec.series(f"identification/body/{name}", t, np.exp(-t))
    rec.time_offset = 6.0
    rec.series("joints/body/planned_deg", t, t)
    rec.series("joints/body/executed_deg", t, t * 0.98)
    rec.series("joints/body/tracking_error_deg", t, t * 0.02)
    return rec


def test_several_stages_open_as_tabs_with_their_own_plots():
    rec = _demo_like()
    root = rec.blueprint().root_container
    assert isinstance(root, rrb.Tabs)
    assert [c.name for c in root.contents] == ["exercise", "identification", "replay"]
    # the tracking error in a plot of its own, every title with its unit
    plots = _plots(root)
    assert list(plots["tracking error (°)"].contents) == ["/joints/body/tracking_error_deg"]
    assert all(has_unit(name) for name in plots), list(plots)
    # each parameter on its own scale, log10 P apart
    assert list(plots["θ B1 (–)"].contents) == ["/identification/body/theta/B1"]
    assert list(plots["θ A1 (–)"].contents) == ["/identification/body/theta/A1"]
    assert list(plots["body: log10 P diagonal (–)"].contents) == ["/identification/body/p_diag/B1"]
    # the replay plot's time axis is the replay's own
    span = plots["body angle (°)"].properties["TimeAxis"].view_range.as_arrow_array()
    assert span.to_pylist()[0] == {"start": 6_000_000_000, "end": 8_000_000_000}


def test_active_tab_and_an_unknown_one():
    rec = _demo_like()
    assert rec.blueprint(active="replay").root_container.active_tab == 2
    with pytest.raises(ValueError, match="no tab 'design'"):
        rec.blueprint(active="design")


def test_a_single_job_opens_on_its_own_layout():
    rec = new_recording()
    rec.series("step/elbow/pot_v", [0.0, 1.0], [0.0, 1.0], name="pot (ADC)")
    rec.series("twin/elbow/reference_v", [0.0, 1.0], [1.0, 1.0])
    rec.series("twin/elbow/pot_v", [0.0, 1.0], [0.0, 1.0])
    rec.series("twin/body/pot_v", [0.0, 1.0], [0.0, 0.0])
    root = rec.blueprint().root_container
    # no tab per stage: the step's own sections (the stepped joint first)
    assert [c.name for c in root.contents] == ["step", "other channels"]
    plots = _plots(root)
    assert list(plots["elbow: reference and pot (V)"].contents) == [
        "/twin/elbow/reference_v",
        "/twin/elbow/pot_v",
        "/step/elbow/pot_v",
    ]
    assert list(plots["DC joints: pot (V)"].contents) == ["/twin/body/pot_v"]


def test_residual_correlations_get_their_own_plot_when_logged():
    rec = new_recording()
    lag = np.arange(20.0)
    rec.series("identification/body/measured_v", lag, lag)
    assert not any("correlation" in n for n in _plots(rec.blueprint().root_container))
    for name in ("autocorrelation", "autocorrelation_bound"):
        rec.series(f"identification/body/residuals/{name}", lag, np.exp(-lag))
    plots = _plots(rec.blueprint().root_container)
    assert list(plots["body: resid. autocorr. (–)"].contents) == [
        "/identification/body/residuals/autocorrelation",
        "/identification/body/residuals/autocorrelation_bound",
    ]


def test_legends_only_where_several_series_share_a_plot():
    rec = _demo_like()
    plots = _plots(rec.blueprint().root_container)

    def legend_visible(view) -> bool:
        return bool(view.properties["PlotLegend"].visible.as_arrow_array().to_pylist()[0])

    assert legend_visible(plots["body angle (°)"])
    assert not legend_visible(plots["tracking error (°)"])


def test_a_parameter_history_is_scaled_to_where_it_settles():
    rec = new_recording()
    t = np.linspace(0.0, 100.0, 1001)
    theta = 0.5 + 10.0 * np.exp(-t)  # a large early transient, settling at 0.5
    rec.series("identification/body/theta/B1", t, theta)
    view = _plots(rec.blueprint().root_container)["θ B1 (–)"]
    lo, hi = view.properties["ScalarAxis"].range.as_arrow_array().to_pylist()[0]
    assert lo < 0.5 < hi and hi < 2.0  # not stretched to the transient's 10.5


def test_each_identification_sub_tab_shows_its_joint_arm_in_the_fixture():
    import mujoco

    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body name="link" pos="0 0 .1"><joint name="j" axis="0 1 0"/>'
        '<geom type="capsule" fromto="0 0 0 .3 0 0" size=".02"/></body></worldbody></mujoco>'
    )
    rec = _demo_like()
    rec.time_offset = 3.0
    t = np.linspace(0.0, 2.0, 50)
    for joint in ("body", "shoulder"):
        rec.series(f"identification/{joint}/measured_v", t, np.sin(t))
        rec.log_arm(model, t, np.sin(t)[:, None], entity=f"identification/{joint}/arm")
    root = rec.blueprint().root_container
    ident = next(c for c in root.contents if c.name == "identification")
    tabs = next(v for v in _walk(ident) if isinstance(v, rrb.Tabs))
    assert [c.name for c in tabs.contents] == ["body", "shoulder"]
    for joint, tab in zip(("body", "shoulder"), tabs.contents, strict=True):
        views = [v for v in _walk(tab) if isinstance(v, rrb.Spatial3DView)]
        assert len(views) == 1, joint
        assert views[0].name == f"arm ({joint} in the §4.5 fixture)"
        assert list(views[0].contents) == [f"/identification/{joint}/arm/**"]
        assert "EyeControls3D" in views[0].properties  # framed on the arm it swept
        assert f"{joint}: pot, measured and model (V)" in _plots(tab)
    # no stage-wide 3D view holding all the joints' arms at once
    assert sum(isinstance(v, rrb.Spatial3DView) for v in _walk(ident)) == 2


def test_the_control_stage_puts_each_laws_step_side_by_side_per_joint():
    from tasrobot.layouts import CONTROL, new_recording

    rec = new_recording(recording_id="control-test", stages=(CONTROL,))
    t = [0.0, 0.1, 0.2]
    for law in ("lag", "pid"):
        rec.series(f"control/elbow/{law}/pot_v", t, [0.0, 1.0, 2.0], name=law)
        rec.series(f"control/elbow/{law}/armature_v", t, [12.0, 6.0, 1.0], name=law)
    plots = _plots(rec.blueprint().root_container)
    assert sorted(plots["elbow: pot under each law (V)"].contents) == [
        "/control/elbow/lag/pot_v",
        "/control/elbow/pid/pot_v",
    ]
    assert "elbow: armature drive under each law (V)" in plots
    # each law its own legend name and colour, the same in both plots
    from tasrobot.layouts import CONTROL
    from viz.layout import colour_for, short_name

    for law in ("lag", "pid"):
        for leaf in ("pot_v", "armature_v"):
            path = f"control/elbow/{law}/{leaf}"
            assert short_name(path, stages=(CONTROL,)) == f"{law} (V)"
    lag, pid = (colour_for(f"control/elbow/{law}/pot_v", (CONTROL,)) for law in ("lag", "pid"))
    assert lag is not None and pid is not None and lag != pid
    assert colour_for("control/elbow/pid/armature_v", (CONTROL,)) == pid
