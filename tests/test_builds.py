"""twin.builds: each compiled module refused when missing or built from another source."""

from __future__ import annotations

import sys

import pytest

from twin import builds, host_loop, servo_loop
from twin.system import Twin

#: (the loader's module, its compiled module's name, its error), one per compiled module.
LOADERS = [
    (servo_loop, "twin._servo_loop", servo_loop.ServoLoopBuildError),
    (host_loop, "twin._host_loop", host_loop.HostLoopBuildError),
]


@pytest.mark.parametrize(("loader", "name", "error"), LOADERS, ids=["servo", "host"])
def test_a_missing_or_stale_build_is_one_clear_error(monkeypatch, tmp_path, loader, name, error):
    """A source changed after the build, then no build at all: one error each, naming the
    rebuild; the twin refuses to run on them (its board's servo, its door's loops)."""
    assert loader.compiled_module().SOURCE_SHA256 != "unknown"
    real, stale = loader.SOURCE, tmp_path / loader.SOURCE.name
    stale.write_text(real.read_text(encoding="utf-8") + "\n", encoding="utf-8")
    monkeypatch.setattr(loader, "SOURCE", stale)
    loader.compiled_module.cache_clear()
    try:
        with pytest.raises(
            error, match=r"built from another .* there: .*`make \.venv/\.installed`"
        ):
            Twin().host.compiled_loops() if loader is host_loop else Twin()
        monkeypatch.setattr(loader, "SOURCE", real)
        monkeypatch.setitem(sys.modules, name, None)
        loader.compiled_module.cache_clear()
        with pytest.raises(error, match=f"{name} is not built"):
            loader.compiled_module()
    finally:
        monkeypatch.undo()
        loader.compiled_module.cache_clear()
    assert loader.compiled_module().SOURCE_SHA256 != "unknown"


@pytest.mark.parametrize("value", ["python", " Python ", "PYTHON"])
def test_the_reference_is_selected_by_python_and_nothing_else(monkeypatch, value):
    monkeypatch.setenv("TASROBOT_X", value)
    assert builds.reference_selected("TASROBOT_X")
    for other in ("", "c", "pythonic", "0"):
        monkeypatch.setenv("TASROBOT_X", other)
        assert not builds.reference_selected("TASROBOT_X")
    monkeypatch.delenv("TASROBOT_X")
    assert not builds.reference_selected("TASROBOT_X")
