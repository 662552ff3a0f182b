"""The calibrated numbers into the MJCF text, candidate scenes, and the write policy."""

from __future__ import annotations

import pytest

from calibration.fit import joint_constants, motor_params, start_design
from calibration.parameters import params_of_model
from calibration.write import PLACES, candidate_scene, model_text, render, write_model
from files import FileRefusedError
from twin.arm import Arm


@pytest.fixture(scope="module")
def elbow():
    return motor_params(start_design("elbow"), joint_constants("elbow"))


def test_render_replaces_one_joint_and_nothing_else(elbow) -> None:
    text = model_text()
    new = render(text, "elbow", elbow)
    assert new != text
    before, after = text.split('<dcmotor name="elbow"'), new.split('<dcmotor name="elbow"')
    assert (
        before[0].split('<numeric name="static_profile_elbow"')[0]
        == (after[0].split('<numeric name="static_profile_elbow"')[0])
    )
    assert before[1].split("/>", 1)[1] == after[1].split("/>", 1)[1]
    assert render(new, "elbow", elbow) == new  # idempotent


def test_candidate_scene_loads_the_rendered_numbers(elbow, tmp_path) -> None:
    arm = Arm(candidate_scene(render(model_text(), "elbow", elbow), tmp_path))
    got = params_of_model(arm.model, "elbow")
    for name in ("r_ohm", "gear", "k_nm_per_a", "inductance_h", "armature", "damping"):
        assert getattr(got, name) == pytest.approx(getattr(elbow, name), rel=10 ** (1 - PLACES))
    assert got.lugre == pytest.approx(elbow.lugre, rel=10 ** (1 - PLACES))
    assert got.profile == pytest.approx(elbow.profile, rel=10 ** (1 - PLACES))
    # the other joints keep the project's numbers
    assert params_of_model(arm.model, "body") == params_of_model(Arm().model, "body")


def test_render_refuses_a_text_without_the_joint(elbow) -> None:
    with pytest.raises(ValueError, match="dcmotor name='elbow'"):
        render("<mujoco/>", "elbow", elbow)


def test_write_model_follows_the_file_policy(tmp_path) -> None:
    target = tmp_path / "arm.xml"
    target.write_text("old")
    with pytest.raises(FileRefusedError, match="--overwrite"):
        write_model(target, "new", overwrite=False)
    assert target.read_text() == "old"
    write_model(target, "new", overwrite=True)
    assert target.read_text() == "new"
