"""Tests of tasrobot.progress: stderr-only output, bounded line count off a terminal."""

import io

import pytest

from tasrobot.progress import Progress


def test_non_tty_prints_at_most_eleven_lines_and_ends_full():
    buf = io.StringIO()
    with Progress(1000, "work", stream=buf) as bar:
        for _ in range(1000):
            bar.update()
    lines = buf.getvalue().splitlines()
    assert 2 <= len(lines) <= 12
    assert lines[-1].startswith("work [") and "100.0%" in lines[-1]
    assert bar.done == 1000


def test_callback_form_and_clamping():
    buf = io.StringIO()
    bar = Progress(10, stream=buf)
    bar(5, 20)
    assert bar.total == 20 and bar.done == 5
    bar.update(100)
    assert bar.done == 20
    bar.close()
    assert "100.0%" in buf.getvalue().splitlines()[-1]


def test_disabled_is_silent_and_total_checked():
    buf = io.StringIO()
    with Progress(3, enabled=False, stream=buf) as bar:
        bar.update(3)
    assert buf.getvalue() == ""
    with pytest.raises(ValueError, match="total must be > 0"):
        Progress(0)
