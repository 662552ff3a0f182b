"""Tests of twin.compiled: the check of each compiled module against its source (the
servo loop's, the grey-box joint plant's and the host loops' loaders), and the
environment switch."""

import sys

import pytest

from twin import compiled, host_loop, joint_plant, servo_loop

LOADERS = [
    (servo_loop, "twin._servo_loop", servo_loop.ServoLoopBuildError),
    (joint_plant, "twin._joint_plant", joint_plant.JointPlantBuildError),
    (host_loop, "twin._host_loop", host_loop.HostLoopBuildError),
]


@pytest.mark.parametrize(("loader", "name", "error"), LOADERS)
def test_a_missing_or_stale_build_is_one_clear_error(monkeypatch, tmp_path, loader, name, error):
    """A source changed since the build, then no build at all: each one error naming the
    rebuild; the real build and source pass before and after."""
    assert loader.compiled_module().SOURCE_SHA256 != "unknown"
    real, stale = loader.SOURCE, tmp_path / loader.SOURCE.name
    stale.write_text(real.read_text(encoding="utf-8") + "\n", encoding="utf-8")
    monkeypatch.setattr(loader, "SOURCE", stale)
    loader.compiled_module.cache_clear()
    try:
        with pytest.raises(error, match=r"built from another .*`make \.venv/\.installed`"):
            loader.compiled_module()
        monkeypatch.setattr(loader, "SOURCE", real)
        monkeypatch.setitem(sys.modules, name, None)
        loader.compiled_module.cache_clear()
        with pytest.raises(error, match="not built"):
            loader.compiled_module()
    finally:
        monkeypatch.undo()
        loader.compiled_module.cache_clear()
    assert loader.compiled_module().SOURCE_SHA256 != "unknown"


def test_the_environment_selects_only_its_value(monkeypatch):
    monkeypatch.delenv("TASROBOT_X", raising=False)
    assert not compiled.environment_selects("TASROBOT_X", "python")
    monkeypatch.setenv("TASROBOT_X", " Python ")
    assert compiled.environment_selects("TASROBOT_X", "python")
    monkeypatch.setenv("TASROBOT_X", "c")
    assert not compiled.environment_selects("TASROBOT_X", "python")
