"""Tests of twin.modelling.joint: joint parameters, altered copies, the true linear model, the
one-joint grey-box plant against the twin."""

import numpy as np
import pytest

from identification.experiment import run_experiment, thesis_settings
from identification.record_file import CODES_PER_VOLT
from identification.workflow import linearised_model
from twin.modelling.joint import (
    JointParameters,
    JointPlant,
    PlantChanges,
    altered_spec,
    check_model_file,
    joint_parameters,
    linear_model_fd,
    model_joint_parameters,
    write_altered_model,
)
from twin.system import Twin


@pytest.mark.parametrize("joint", ["body", "shoulder", "elbow"])
def test_finite_differences_of_the_mjcf_agree_with_the_motor_formula(joint):
    fd = linear_model_fd(None, joint)
    formula = linearised_model(model_joint_parameters(None or _scene(), joint).to_dict())
    assert fd.k == pytest.approx(formula.k, rel=1e-4)
    assert fd.T3 == pytest.approx(formula.T3, rel=1e-3)
    assert fd.T4 == pytest.approx(formula.T4, rel=1e-3)


def _scene():
    from twin.mjcf.paths import scene_path

    return scene_path()


def test_altered_copy_changes_exactly_what_was_asked(tmp_path):
    base = model_joint_parameters(_scene(), "body")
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


def test_parameters_round_trip_through_the_record_dict():
    p = joint_parameters(Twin(), "shoulder")
    assert JointParameters.from_dict(p.to_dict()) == p
    with pytest.raises(ValueError, match="lack"):
        JointParameters.from_dict({"joint": "body"})


def test_bad_model_files_are_one_line_errors(tmp_path):
    bad = tmp_path / "x.xml"
    bad.write_text("not xml at all")
    with pytest.raises(ValueError, match="not an MJCF"):
        check_model_file(bad)
    with pytest.raises(ValueError, match="does not exist"):
        check_model_file(tmp_path / "none.xml")
    with pytest.raises(ValueError, match="factor"):
        PlantChanges(joint="body", gear=0.0)


def test_one_joint_plant_reproduces_the_twin_record_to_the_quantisation():
    """The grey-box model at the twin's own parameters: the residual is the ADC's ±½ code
    (1/√12 = 0.289 codes RMS), and the drive delay of one physics step is the best."""
    twin = Twin()
    rec = run_experiment(twin, thesis_settings("body", samples=1200))
    p = JointParameters.from_dict(rec.twin_parameters)
    y = rec.output_codes - rec.output_codes[0]
    rms = {}
    for delay in (0, 1, 2):
        plant = JointPlant(p, delay_steps=delay)
        sim = plant.simulate(
            [plant.start_values()], rec.input_codes,
            sample_interval_s=rec.sample_interval_s, codes_per_volt=CODES_PER_VOLT,
        )[0]  # fmt: skip
        rms[delay] = float(np.sqrt(np.mean((y - sim) ** 2)))
    assert rms[1] < 0.33
    assert rms[1] < rms[0] and rms[1] < rms[2]


def test_the_truth_is_taken_at_the_records_pose(tmp_path):
    """A link mass × 20 body sags on its servos: at the record's pose the body's inertia
    differs from home's (by more than 0.2 % in T4), and the finite-difference truth there
    agrees with the motor formula there."""
    path = write_altered_model(PlantChanges(joint="body", link_mass=20.0), tmp_path / "m.xml")
    rec = run_experiment(Twin(model_path=path), thesis_settings("body", samples=100))
    pose = rec.twin_parameters["joint_angles_rad"]
    at_home = linear_model_fd(path, "body")
    at_pose = linear_model_fd(path, "body", joint_angles_rad=pose)
    at_pose_params = model_joint_parameters(path, "body", joint_angles_rad=pose)
    formula = linearised_model(at_pose_params.to_dict())
    assert (at_pose.k, at_pose.T3, at_pose.T4) == pytest.approx(
        (formula.k, formula.T3, formula.T4), rel=1e-4
    )
    assert rec.twin_parameters["inertia_kg_m2"] == pytest.approx(
        at_pose_params.inertia_kg_m2, rel=1e-6
    )
    assert abs(at_pose.T4 / at_home.T4 - 1.0) > 0.002
    with pytest.raises(ValueError, match="finite angles"):
        linear_model_fd(path, "body", joint_angles_rad=[0.0, 0.0])


def test_the_plant_follows_the_static_friction_profile_of_a_record_in_the_tight_spot(tmp_path):
    """The body's tight spot moved onto its start angle (whatever the calibration puts
    there): the twin's record spends most of its samples in it; the one-joint plant given
    the start angle reproduces it to the quantisation, the base-level plant does not."""
    spec = altered_spec(PlantChanges(joint="body"))
    profile = spec.numeric("static_profile_body")
    data = list(profile.data)
    data[0] = 0.0  # the centre, rad: the body's angle at the record's start
    profile.data = data
    path = tmp_path / "spot.xml"
    spec.compile()
    path.write_text(spec.to_xml())
    rec = run_experiment(Twin(model_path=path), thesis_settings("body", samples=600))
    p = JointParameters.from_dict(rec.twin_parameters)
    assert p.static_profile[3] > 1.5 * p.static_v  # the spot raises the static level
    # read at its base, not at the raised level the joint rests in
    assert p.static_v == pytest.approx(model_joint_parameters(_scene(), "body").static_v)
    y = rec.output_codes - rec.output_codes[0]
    rms = {}
    for start in (None, p.joint_angles_rad[0]):
        plant = JointPlant(p, start_angle_rad=start)
        sim = plant.simulate(
            [plant.start_values()], rec.input_codes,
            sample_interval_s=rec.sample_interval_s, codes_per_volt=CODES_PER_VOLT,
        )[0]  # fmt: skip
        rms[start is not None] = float(np.sqrt(np.mean((y - sim) ** 2)))
    assert rms[True] < 0.33, rms
    assert rms[False] > 3 * rms[True], rms
