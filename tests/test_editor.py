"""Tests of twin.mjcf.editor: each quantity moves exactly its MJCF numbers in the compiled
model, absolute values and factors, and the two user vocabularies agree through it."""

import mujoco
import numpy as np
import pytest

from twin.mjcf.editor import QUANTITIES, Edit, edited_spec
from twin.mjcf.paths import scene_path
from twin.modelling.altered import ALL_JOINTS, PlantChanges, altered_spec


@pytest.fixture(scope="module")
def base() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(scene_path()))


def _compiled(*edits: Edit) -> mujoco.MjModel:
    return edited_spec(edits).compile()


def test_no_edit_compiles_to_the_file(base):
    m = _compiled()
    for name in ("actuator_gainprm", "actuator_dynprm", "actuator_biasprm", "body_mass"):
        np.testing.assert_array_equal(getattr(m, name), getattr(base, name))


def test_resistance_keeps_the_inductance_and_inductance_keeps_the_resistance(base):
    a = base.actuator("shoulder").id
    m = _compiled(Edit("resistance", "shoulder", scale=1.5))
    assert m.actuator_gainprm[a, 0] == pytest.approx(1.5 * base.actuator_gainprm[a, 0], rel=1e-15)
    ind = base.actuator_dynprm[a, 0] * base.actuator_gainprm[a, 0]
    assert m.actuator_dynprm[a, 0] * m.actuator_gainprm[a, 0] == pytest.approx(ind, rel=1e-14)
    m = _compiled(Edit("inductance", "shoulder", value=0.2))
    assert m.actuator_gainprm[a, 0] == base.actuator_gainprm[a, 0]
    assert m.actuator_dynprm[a, 0] * m.actuator_gainprm[a, 0] == pytest.approx(0.2, rel=1e-14)


def test_value_then_scale_on_the_named_joint_only(base):
    m = _compiled(Edit("gear", "elbow", value=200.0, scale=2.0), Edit("armature", "body", 3.0))
    el, bo, sh = (base.actuator(j).id for j in ("elbow", "body", "shoulder"))
    assert m.actuator_gear[el, 0] == 400.0
    assert m.actuator_gear[sh, 0] == base.actuator_gear[sh, 0]
    assert m.actuator_armature[bo] == pytest.approx(3.0 * base.actuator_armature[bo], rel=1e-15)
    assert m.actuator_armature[el] == base.actuator_armature[el]


def test_link_mass_scales_every_body_the_joint_moves(base):
    m = _compiled(Edit("link_mass", "shoulder", scale=2.0))
    moved = {int(base.jnt_bodyid[base.joint("shoulder").id])}
    for b in range(base.nbody):  # descendants of the shoulder's body
        if base.body_parentid[b] in moved:
            moved.add(b)
    for b in range(base.nbody):
        factor = 2.0 if b in moved else 1.0
        assert m.body_mass[b] == pytest.approx(factor * base.body_mass[b], rel=1e-12), b


def test_static_lifts_the_profile_peak_never_below_the_static_level(base):
    a = base.actuator("body").id
    spec = edited_spec([Edit("static", "body", scale=3.0)])
    m = spec.compile()
    assert m.actuator_biasprm[a, 4] == pytest.approx(3.0 * base.actuator_biasprm[a, 4])
    peak = m.numeric("static_profile_body").data[3]
    assert peak == pytest.approx(3.0 * base.numeric("static_profile_body").data[3])
    low = _compiled(Edit("static", "body", scale=2.0), Edit("coulomb", "body", value=0.0))
    level = low.actuator_biasprm[a, 4]
    flat = edited_spec([Edit("static", "body", value=10.0)]).compile()
    assert flat.numeric("static_profile_body").data[3] == 10.0  # lifted to the level
    assert low.actuator_biasprm[a, 3] == 0.0 and level > 0.0


def test_friction_removal_takes_the_bristles_and_the_spot(base):
    m = _compiled(Edit("friction", "elbow", value=0.0))
    a = base.actuator("elbow").id
    assert np.all(m.actuator_biasprm[a, 3:5] == 0.0)
    assert np.all(m.actuator_dynprm[a, 5:7] == 0.0)
    assert m.actuator_actnum[a] == 1
    assert m.numeric("static_profile_elbow").data[3] == 0.0
    b = base.actuator("body").id
    np.testing.assert_array_equal(m.actuator_biasprm[b], base.actuator_biasprm[b])


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(quantity="mass", joint="body"), "unknown"),
        (dict(quantity="gear", joint="pitch"), "joint"),
        (dict(quantity="gear", joint="body", scale=0.0), "factor"),
        (dict(quantity="friction", joint="body", scale=2.0), "removed"),
    ],
)
def test_bad_edits_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        Edit(**kw)
    assert "friction" in QUANTITIES


def test_a_change_to_all_joints_edits_each_joint_and_the_shared_numbers_once():
    """All three DC joints (a sweep's variant) in the one vocabulary: a per-joint factor on
    each joint; the link mass on the body joint (which moves every link: the same model as
    the body's own change), the pots' one span and the payload once; factors of 1 and
    zero shifts edit nothing."""
    changes = PlantChanges(
        joint=ALL_JOINTS, armature=2.0, link_mass=1.5, pot_span=0.8, payload_kg=0.3
    )
    assert changes.edits() == [
        *(Edit("armature", j, scale=2.0) for j in ("body", "shoulder", "elbow")),
        Edit("link_mass", "body", scale=1.5),
        Edit("pot_span", "body", scale=0.8),
        Edit("payload", "body", value=0.3),
    ]
    by_all = altered_spec(PlantChanges(joint=ALL_JOINTS, link_mass=1.5)).compile()
    by_body = altered_spec(PlantChanges(joint="body", link_mass=1.5)).compile()
    np.testing.assert_array_equal(by_all.body_mass, by_body.body_mass)
    np.testing.assert_array_equal(by_all.body_inertia, by_body.body_inertia)
    assert PlantChanges(joint=ALL_JOINTS).nominal and PlantChanges(joint="elbow").edits() == []
    assert not changes.nominal and not PlantChanges(friction=False).nominal


def test_pot_span_zero_payload_and_drive_offset(base):
    from twin.mjcf.numerics import numeric_values

    spec = edited_spec(
        [
            Edit("pot_span", "body", scale=0.8),
            Edit("pot_zero", "shoulder", value=0.1),
            Edit("payload", "elbow", value=0.3),
            Edit("drive_offset", "elbow", value=0.2),
        ]
    )
    m = spec.compile()
    assert numeric_values(m, "pot_span_v")[0] == pytest.approx(
        0.8 * numeric_values(base, "pot_span_v")[0]
    )
    sh = base.joint("shoulder").id
    np.testing.assert_allclose(m.jnt_range[sh], base.jnt_range[sh] + 0.1, rtol=0, atol=1e-12)
    assert m.body_mass.sum() == pytest.approx(base.body_mass.sum() + 0.3, rel=1e-12)
    assert list(numeric_values(m, "drive_offset_v")) == pytest.approx([0.0, 0.0, 0.2])
    assert PlantChanges(joint="elbow", payload_kg=0.3).edits()[-1] == Edit(
        "payload", "elbow", value=0.3
    )
