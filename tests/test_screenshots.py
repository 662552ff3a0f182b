"""Tests of tasrobot.screenshots: the display it finds, its refusal without one, one render."""

import os
from pathlib import Path

import numpy as np
import pytest

from tasrobot import screenshots
from tasrobot.screenshots import NO_DISPLAY, WINDOW, find_display


def test_no_display_is_none(tmp_path):
    assert find_display({"PATH": str(tmp_path)}) is None


def test_a_desktop_display_is_used_as_it_is(tmp_path):
    d = find_display({"PATH": str(tmp_path), "DISPLAY": ":0"})
    assert d is not None and d.prefix == ()


def test_xvfb_screen_is_larger_than_the_window(tmp_path):
    fake = tmp_path / "xvfb-run"
    fake.write_text("#!/bin/sh\n")
    fake.chmod(0o755)
    d = find_display({"PATH": str(tmp_path)})
    assert d is not None and d.prefix[0] == str(fake)
    w, h = (int(x) for x in d.prefix[3].split()[2].split("x")[:2])
    assert w > 2 * WINDOW[0] and h > 2 * WINDOW[1]  # the pointer rests off the window


def test_without_a_display_it_says_so_and_writes_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(screenshots, "find_display", lambda env=None: None)
    out = tmp_path / "images"
    assert screenshots.main(["--out", str(out)]) == NO_DISPLAY
    assert "no display" in capsys.readouterr().err
    assert not out.exists()


def test_a_hidpi_capture_is_scaled_to_the_window(tmp_path):
    from PIL import Image

    png = tmp_path / "big.png"
    Image.new("RGB", (2 * WINDOW[0], 2 * WINDOW[1]), (10, 20, 30)).save(png)
    screenshots._shrink(png)
    with Image.open(png) as im:
        assert im.size == WINDOW


def test_the_real_viewer_renders_a_recording(tmp_path):
    """One small recording through the native viewer (Xvfb + Mesa's Vulkan), when present."""
    from PIL import Image

    from viz.recording import Recording

    display = find_display()
    if display is None or not display.prefix:
        pytest.skip("needs xvfb-run (apt-get install xvfb mesa-vulkan-drivers)")
    if not os.path.exists("/usr/share/vulkan/icd.d"):
        pytest.skip("no Vulkan driver (apt-get install mesa-vulkan-drivers)")
    rec = Recording(app_id="tasrobot-shot-test", recording_id="shot-test")
    t = np.linspace(0.0, 2.0, 200)
    rec.series("joints/body/planned_deg", t, 10 * t)
    rec.series("joints/body/executed_deg", t, 10 * t - 1)
    rrd = rec.save(tmp_path / "r.rrd")
    png = tmp_path / "r.png"
    screenshots.render(display, [rrd], png, tmp_path)
    with Image.open(png) as im:
        assert im.size == WINDOW
        pixels = np.asarray(im.convert("RGB"), dtype=float)
    # something was drawn: the dark theme with lines and text, not one flat colour
    assert pixels.std() > 5.0
    # and the viewer is gone: no process still has the recording open
    left = [p.name for p in Path("/proc").iterdir() if p.name.isdigit() and str(rrd) in _cmdline(p)]
    assert left == []


def _cmdline(proc_dir: Path) -> str:
    try:
        return (proc_dir / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""
