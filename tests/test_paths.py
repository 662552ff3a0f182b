"""Tests of twin.mjcf.paths: the models folder is found, and can be pointed elsewhere."""

import shutil

import pytest

from twin.mjcf.paths import arm_path, models_dir, scene_path


def test_default_models_folder_holds_the_arm_and_scene():
    assert arm_path().name == "tasrobot0.xml" and arm_path().is_file()
    assert scene_path().name == "scene.xml" and scene_path().is_file()
    assert 'file="tasrobot0.xml"' in scene_path().read_text()


def test_environment_override_and_clear_error(tmp_path, monkeypatch):
    for name in ("tasrobot0.xml", "scene.xml"):
        shutil.copy(models_dir() / name, tmp_path / name)
    monkeypatch.setenv("TASROBOT_MODELS", str(tmp_path))
    assert models_dir() == tmp_path
    monkeypatch.setenv("TASROBOT_MODELS", str(tmp_path / "missing"))
    with pytest.raises(FileNotFoundError, match="TASROBOT_MODELS"):
        models_dir()
