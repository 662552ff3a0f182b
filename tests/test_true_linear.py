"""Tests of twin.modelling.true_linear: the finite-difference truth against eq. 4.2-1's
formula on the same parameters, at home and at a record's pose."""

import pytest

from identification.experiment import run_experiment, thesis_settings
from identification.workflow import linearised_model
from twin.modelling.altered import PlantChanges, write_altered_model
from twin.modelling.joint_parameters import model_joint_parameters
from twin.modelling.true_linear import linear_model_fd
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
