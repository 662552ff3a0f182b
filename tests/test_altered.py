"""Tests of twin.modelling.altered: an altered copy changes exactly what was asked."""

import pytest

from twin.mjcf.paths import scene_path
from twin.modelling.altered import PlantChanges, write_altered_model
from twin.modelling.joint_parameters import model_joint_parameters


def test_altered_copy_changes_exactly_what_was_asked(tmp_path):
    base = model_joint_parameters(scene_path(), "body")
    path = write_altered_model(
        PlantChanges(joint="body", resistance=1.5, inductance=2.0, damping=3.0),
        tmp_path / "a.xml",
    )
    p = model_joint_parameters(path, "body")
    assert p.resistance_ohm == pytest.approx(1.5 * base.resistance_ohm, rel=1e-5)
    assert p.inductance_h == pytest.approx(2.0 * base.inductance_h, rel=1e-5)
    assert p.damping_nms_per_rad == pytest.approx(3.0 * base.damping_nms_per_rad, rel=1e-5)
    assert p.inertia_kg_m2 == pytest.approx(base.inertia_kg_m2, rel=1e-5)
    assert p.gear == base.gear
    # the friction torque is unchanged; its armature-volt equivalent scales with R
    assert p.coulomb_v / p.resistance_ohm == pytest.approx(
        base.coulomb_v / base.resistance_ohm, rel=1e-5
    )
    heavy = model_joint_parameters(
        write_altered_model(PlantChanges(joint="body", link_mass=20.0), tmp_path / "m.xml"),
        "body",
    )
    assert heavy.inertia_kg_m2 > 1.2 * base.inertia_kg_m2
    smooth = model_joint_parameters(
        write_altered_model(PlantChanges(joint="body", friction=False), tmp_path / "f.xml"),
        "body",
    )
    assert smooth.coulomb_v == 0.0 and smooth.static_v == 0.0


def test_a_factor_must_be_positive():
    with pytest.raises(ValueError, match="factor"):
        PlantChanges(joint="body", gear=0.0)
