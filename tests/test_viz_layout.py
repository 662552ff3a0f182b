"""Tests of viz.layout: units, roles and blueprints from what was logged and the declared stages."""

import numpy as np
import pytest
import rerun.blueprint as rrb
from conftest import blueprint_plots as _plots
from conftest import walk_blueprint as _walk

import thesis
from viz.layout import _OTHER as OTHER_COLOURS
from viz.layout import (
    CLASS_COLOURS,
    JOINT_COLOURS,
    ROLE_COLOURS,
    Panel,
    Stage,
    colour_for,
    role_of,
    series_label,
    short_name,
    stage_of,
    unit_of,
)
from viz.recording import Recording

#: Two stages as a caller would declare them; nothing in viz knows these names.
TUNING = Stage(
    name="tuning",
    prefixes=("tuning", "probe"),
    joints=("body", "elbow"),
    panels=(
        Panel(
            "loops", "{j}: reference and pot (V)", ("tuning/{j}/reference_v", "tuning/{j}/pot_v")
        ),
        Panel("loops", "drive (V)", ("tuning/*/drive_v",), by_joint=True),
    ),
    units={"/gains/": "–"},
    colours={"/gains/": {"kp": (1, 2, 3)}},
    names={"*/pot_v": "pot reading"},
    event_titles={"marks": "marked points"},
)
CUSTOM = Stage(name="custom", prefixes=("custom",), layout=lambda paths, logged: rrb.Grid())


def test_units_from_the_suffix_and_from_the_stage():
    assert unit_of("a/b/speed_deg_s") == "°/s"
    assert unit_of("a/b/angle_deg") == "°"
    assert unit_of("a/register_3") == "code"
    assert unit_of("a/pitch_counter") == "counts"
    assert unit_of("tuning/gains/kp") is None  # undeclared: no unit
    assert unit_of("tuning/gains/kp", [TUNING]) == "–"
    assert unit_of("other/gains/kp", [TUNING]) is None  # not the stage's path
    assert series_label("tuning/gains/kp", None, [TUNING]) == "kp (–)"
    assert series_label("x/y/pot_v", "pot (V)") == "pot (V)"  # the unit once


def test_colours_by_role_unless_the_stage_gives_one():
    assert colour_for("a/b/planned_deg") == ROLE_COLOURS["planned"]
    assert colour_for("a/b/tracking_error_deg") == ROLE_COLOURS["error"]
    assert colour_for("tuning/gains/kp", [TUNING]) == (1, 2, 3)
    assert colour_for("tuning/gains/ki", [TUNING]) is None  # the stage's table, no fallback
    assert colour_for("tuning/gains/kp") is None


def test_stages_and_names_as_declared():
    assert stage_of("/tuning/body/pot_v", [TUNING]) == "tuning"
    assert stage_of("probe/x", [TUNING]) == "tuning"
    assert stage_of("tuning/body/pot_v") == "other"
    assert short_name("tuning/body/pot_v", stages=[TUNING]) == "pot reading (V)"
    assert short_name("tuning/body/pot_v") == "pot (V)"
    assert short_name("tuning/elbow/drive_v", True, [TUNING]) == "elbow (V)"


def _logged_in_both(rec: Recording) -> Recording:
    t = np.linspace(0.0, 1.0, 11)
    for j in ("body", "elbow"):
        rec.series(f"tuning/{j}/reference_v", t, np.ones_like(t))
        rec.series(f"tuning/{j}/pot_v", t, t)
        rec.series(f"tuning/{j}/drive_v", t, t)
    rec.events("tuning/marks/events", [0.5], ["half way"])
    rec.series("elsewhere/level_v", t, t)
    return rec


def test_tabs_in_declared_order_with_the_stage_panels_and_the_rest_as_other():
    rec = _logged_in_both(Recording(stages=[TUNING]))
    root = rec.blueprint().root_container
    assert [c.name for c in root.contents] == ["tuning", "other"]
    plots = _plots(root.contents[0])
    assert list(plots["elbow: reference and pot (V)"].contents) == [
        "/tuning/elbow/reference_v",
        "/tuning/elbow/pot_v",
    ]
    assert list(plots["drive (V)"].contents) == ["/tuning/body/drive_v", "/tuning/elbow/drive_v"]
    logs = [v for v in _walk(root.contents[0]) if isinstance(v, rrb.TextLogView)]
    assert [v.name for v in logs] == ["marked points"]
    assert list(_plots(root.contents[1])) == ["elsewhere (V)"]
    with pytest.raises(ValueError, match="no tab 'custom'"):
        rec.blueprint(active="custom")


def test_undeclared_the_same_paths_are_one_generic_layout():
    rec = _logged_in_both(Recording())
    root = rec.blueprint().root_container
    assert not isinstance(root, rrb.Tabs)  # one stage: other
    titles = set(_plots(root))
    assert "tuning/body (V)" in titles and "elbow: reference and pot (V)" not in titles


def test_a_stage_with_a_layout_of_its_own_and_a_later_declaration():
    rec = Recording(stages=[TUNING])
    rec.declare(CUSTOM)
    rec.series("custom/x_v", [0.0, 1.0], [0.0, 1.0])
    rec.series("tuning/body/pot_v", [0.0, 1.0], [0.0, 1.0])
    root = rec.blueprint(active="custom").root_container
    assert [c.name for c in root.contents] == ["tuning", "custom"]
    assert root.active_tab == 1
    custom = root.contents[1]
    assert any(isinstance(v, rrb.Grid) and not v.contents for v in _walk(custom))


def test_the_palette_read_from_its_data_file_covers_every_role_and_joint() -> None:
    """viz/colours.toml: a colour for each role a series can take, for each field of a
    data set and for each fitted class of the Bode figure (named, in its legend's order),
    every one an RGB tuple."""
    leaves = ("x_bound", "equation_error", "error_deg", "modelled_rls", "goal", "planned_deg")
    leaves += ("executed_deg", "twin_v", "model_deg", "excitation_v", "pot_v")
    roles = {role_of(f"a/b/{leaf}") for leaf in leaves}
    assert roles == set(ROLE_COLOURS)
    assert set(JOINT_COLOURS) == set(thesis.DATA_SET_FIELDS)
    assert list(CLASS_COLOURS) == ["thesis", "arx", "armax", "oe", "bj", "n4sid"]
    assert len({name for name, _ in CLASS_COLOURS.values()}) == len(CLASS_COLOURS)
    classes = [rgb for _, rgb in CLASS_COLOURS.values()]
    assert len(set(classes)) == len(classes)
    for rgb in (*ROLE_COLOURS.values(), *JOINT_COLOURS.values(), *OTHER_COLOURS, *classes):
        assert isinstance(rgb, tuple) and len(rgb) == 3
        assert all(isinstance(c, int) and 0 <= c <= 255 for c in rgb)
