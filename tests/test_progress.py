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


def test_a_note_is_a_line_of_its_own_off_a_terminal_and_beside_the_bar_on_one():
    buf = io.StringIO()
    bar = Progress(10, "work", stream=buf)
    bar.set(5)
    bar.note("greybox", "evaluation 3: cost 12.5", cost=12.5)
    lines = buf.getvalue().splitlines()
    assert lines[-1].startswith("work [") and lines[-1].endswith("evaluation 3: cost 12.5")
    bar.set(6)  # the next line carries no note
    assert "evaluation" not in buf.getvalue().splitlines()[-1]

    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty = Tty()
    bar = Progress(10, "work", stream=tty)
    bar.note("greybox", "a long note about the fit", cost=1.0)
    bar.close()
    last = tty.getvalue().split("\r")[-1]
    assert len(last.rstrip("\n")) >= len("work [") + 30 + len("  a long note about the fit")
    assert "note" not in last  # redrawn over the note, padded to its length


def test_json_lines_are_one_object_a_line_with_a_notes_fields():
    import json

    buf = io.StringIO()
    with Progress(4, "identify body", stream=buf, json_lines=True) as bar:
        bar.set(2)
        bar.note("greybox", "evaluation 1", evaluation=1, cost=3.5, step=0.0)
    rows = [json.loads(line) for line in buf.getvalue().splitlines()]
    assert rows[0] == {**rows[0], "label": "identify body", "done": 0.0, "total": 4.0}
    note = next(r for r in rows if r.get("stage") == "greybox")
    assert note["cost"] == 3.5 and note["evaluation"] == 1 and note["done"] == 2.0
    assert "stage" not in rows[-1] and rows[-1]["done"] == 2.0
