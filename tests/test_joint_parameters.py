"""Tests of twin.modelling.joint_parameters: the record dict and the model-file check."""

from dataclasses import fields

import pytest

from twin.modelling.joint_parameters import (
    DCMotor,
    JointParameters,
    check_model_file,
    joint_parameters,
)
from twin.system import Twin


def test_parameters_round_trip_through_the_record_dict():
    p = joint_parameters(Twin(), "shoulder")
    assert JointParameters.from_dict(p.to_dict()) == p
    with pytest.raises(ValueError, match="lack"):
        JointParameters.from_dict({"joint": "body"})


def test_the_parameters_are_eq_4_2_1_motors_with_the_joint_first_in_their_json():
    p = joint_parameters(Twin(), "elbow")
    motor = [f.name for f in fields(DCMotor)]
    assert isinstance(p, DCMotor) and len(motor) == 6
    assert list(p.to_dict())[:8] == ["joint", *motor, "pot_v_per_rad"]


def test_bad_model_files_are_one_line_errors(tmp_path):
    bad = tmp_path / "x.xml"
    bad.write_text("not xml at all")
    with pytest.raises(ValueError, match="not an MJCF"):
        check_model_file(bad)
    with pytest.raises(ValueError, match="does not exist"):
        check_model_file(tmp_path / "none.xml")


def test_a_fifo_as_the_model_or_as_its_include_is_refused_unread(tmp_path):
    import os

    fifo = tmp_path / "arm.xml"
    os.mkfifo(fifo)  # reading it would block forever
    with pytest.raises(ValueError, match="not a regular file"):
        check_model_file(fifo)
    scene = tmp_path / "scene.xml"
    scene.write_text('<mujoco><include file="arm.xml"/></mujoco>')
    with pytest.raises(ValueError, match="arm.xml.*not a regular file"):
        check_model_file(scene)


def test_a_record_without_saturations_has_the_boards_of_table_5_2_2():
    import thesis

    p = joint_parameters(Twin(), "elbow").to_dict()
    assert JointParameters.from_dict(p).saturation_v == tuple(p["saturation_v"])
    del p["saturation_v"]
    sat = thesis.SATURATION_V["elbow"]
    assert JointParameters.from_dict(p).saturation_v == (sat.pos, sat.neg)
