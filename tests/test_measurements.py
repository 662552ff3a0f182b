"""tasrobot.measurements: the stamp, the file format, failures, and the committed files."""

from __future__ import annotations

import json
import math
import os
import platform
import re
import subprocess
import sys
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path

import pytest

import thesis
from tasrobot import measurements as ms

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "docs" / "measurements"


def _fake_sections() -> list[ms.Section]:
    return [
        ms.Section(
            "Board rate",
            "A sentence on what was measured.",
            ["joint", "value", "flag", "largest |r|"],
            [["body", 0.123456, True, None], ["elbow|x", math.nan, False, 3]],
        ),
        ms.Section("A run too short to settle", "No table.", [], []),
    ]


def _stamp() -> ms.Stamp:
    return ms.Stamp(
        date_utc="2026-12-23T10:00:00+00:00",
        commit="a" * 40,
        dirty=True,
        load_average=[1.5, 2.25, 3.0],
        cores=2,
        python="3.11.7",
        mujoco="4.2.0",
        wall_s=12.4,
    )


TOPIC = ms.Topic("fake", "A fake topic", _fake_sections)


def test_slug_is_the_github_anchor() -> None:
    assert ms.slug("Board rate") == "board-rate"
    assert ms.slug("A run too short to settle") == "a-run-too-short-to-settle"
    assert ms.slug("Model and twin steps") == "model-and-twin-steps"
    assert ms.slug("Figures, and (targets)") == "figures-and-targets"


def test_stamp_names_now_this_commit_the_load_and_the_versions() -> None:
    s = ms.stamp(1.5)
    when = datetime.fromisoformat(s.date_utc)
    assert when.tzinfo is not None
    assert abs((datetime.now(UTC) - when).total_seconds()) < 120
    head = subprocess.run(
        ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    assert s.commit == (head or "unknown")
    assert len(s.load_average) == 3 and all(x >= 0 for x in s.load_average)
    assert s.cores == os.cpu_count()
    assert s.python == platform.python_version()
    assert s.mujoco == metadata.version("mujoco")
    assert s.wall_s == 1.5


def test_dirty_means_a_change_outside_the_measurements_folder(tmp_path, monkeypatch) -> None:
    def git(*args):
        subprocess.run(["git", *args], cwd=tmp_path, check=True, capture_output=True)

    git("init", "-q")
    (tmp_path / "a.txt").write_text("one\n")
    git("add", "a.txt")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "one")
    monkeypatch.setattr(ms, "ROOT", tmp_path)
    assert ms.stamp().dirty is False
    (tmp_path / "docs" / "measurements").mkdir(parents=True)
    (tmp_path / "docs" / "measurements" / "x.md").write_text("generated\n")
    assert ms.stamp().dirty is False  # the files being written do not make it dirty
    (tmp_path / "a.txt").write_text("two\n")
    assert ms.stamp().dirty is True
    assert re.fullmatch(r"[0-9a-f]{40}", ms.stamp().commit)


def test_markdown_opens_with_the_title_and_stamp_then_one_heading_per_section() -> None:
    text = ms.render_markdown(TOPIC, _stamp(), _fake_sections())
    lines = text.splitlines()
    assert lines[0] == "# A fake topic"
    stamp_line = lines[2]
    assert stamp_line.startswith("Measured 2026-12-23T10:00:00+00:00")
    for part in (
        "a" * 40,
        "dirty",
        "1.50 / 2.25 / 3.00",
        "2 cores",
        "Python 3.11.7",
        "MuJoCo 4.2.0",
        "12 s wall",
    ):
        assert part in stamp_line
    assert [ln for ln in lines if ln.startswith("## ")] == [
        "## Board rate",
        "## A run too short to settle",
    ]
    assert "| joint | value | flag | largest \\|r\\| |" in lines  # a header too
    assert "| body | 0.1235 | yes | — |" in lines
    assert "| elbow\\|x | — | no | 3 |" in lines  # a "|" in a cell does not split it


def test_json_twin_holds_the_same_figures_with_null_for_nan() -> None:
    doc = json.loads(ms.render_json(TOPIC, _stamp(), _fake_sections()))
    assert doc["name"] == "fake" and doc["title"] == "A fake topic"
    assert doc["stamp"]["commit"] == "a" * 40 and doc["stamp"]["dirty"] is True
    assert doc["stamp"]["load_average"] == [1.5, 2.25, 3.0]
    first = doc["sections"][0]
    assert first["anchor"] == "board-rate"
    assert first["rows"] == [["body", 0.123456, True, None], ["elbow|x", None, False, 3]]
    assert [s["title"] for s in doc["sections"]] == ["Board rate", "A run too short to settle"]


def test_write_topic_replaces_both_files_whole_and_leaves_nothing_else(tmp_path) -> None:
    out = tmp_path / "m"
    ms.write_topic(out, TOPIC, _stamp(), _fake_sections())
    ms.write_topic(out, TOPIC, _stamp(), _fake_sections()[:1])
    assert sorted(p.name for p in out.iterdir()) == ["fake.json", "fake.md"]
    assert "A run too short" not in (out / "fake.md").read_text()
    assert len(json.loads((out / "fake.json").read_text())["sections"]) == 1


def _boom() -> list[ms.Section]:
    raise RuntimeError("the twin fell over")


def test_a_failing_topic_is_named_its_old_file_kept_and_the_others_written(
    tmp_path, capsys
) -> None:
    bad = ms.Topic("bad", "Bad", _boom)
    (tmp_path / "bad.md").write_text("old\n")
    assert ms.run(tmp_path, topics=(bad, TOPIC)) == 1
    err = capsys.readouterr().err
    assert "measurements [1/2] bad ..." in err
    assert "bad FAILED: RuntimeError: the twin fell over" in err
    assert "measurements [2/2] fake written" in err
    assert err.rstrip().endswith("measurements: failed: bad")
    assert (tmp_path / "bad.md").read_text() == "old\n"
    assert not (tmp_path / "bad.json").exists()
    assert (tmp_path / "fake.md").read_text().startswith("# A fake topic")
    assert "[Bad](bad.md)" in (tmp_path / "README.md").read_text()


def test_only_runs_the_named_topics_and_an_unknown_name_is_refused(tmp_path, capsys) -> None:
    other = ms.Topic("other", "Other", _boom)
    assert ms.run(tmp_path, only=["fake"], topics=(other, TOPIC)) == 0
    assert (tmp_path / "fake.md").is_file() and not (tmp_path / "other.md").exists()
    with pytest.raises(SystemExit) as exc:
        ms.main(["--out", str(tmp_path), "--only", "nope"])
    assert exc.value.code == 2
    assert "--only must name some of joints," in capsys.readouterr().err


def test_the_cheapest_topic_end_to_end_puts_the_thesis_beside_the_twin(tmp_path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "tasrobot.measurements", "--out", str(tmp_path), "--only", "joints"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    assert "measurements [1/1] joints written" in proc.stderr
    doc = json.loads((tmp_path / "joints.json").read_text())
    linear = next(s for s in doc["sections"] if s["anchor"] == "linear-motor-model")
    for row in linear["rows"]:
        plant = thesis.PLANTS[row[0]]
        assert row[2] == plant.k and row[5] == plant.t3_s and row[8] == plant.t4_s
        assert row[3] == pytest.approx(100 * (row[1] - plant.k) / plant.k, rel=1e-12)
    md = (tmp_path / "joints.md").read_text()
    assert md.startswith("# DC joints measured the thesis's way\n")


def test_every_topic_has_its_committed_files_with_a_stamp() -> None:
    index = (COMMITTED / "README.md").read_text()
    for topic in ms.TOPICS:
        md = (COMMITTED / f"{topic.name}.md").read_text()
        doc = json.loads((COMMITTED / f"{topic.name}.json").read_text())
        assert md.startswith(f"# {topic.title}\n")
        assert doc["name"] == topic.name
        assert re.fullmatch(r"[0-9a-f]{40}", doc["stamp"]["commit"])
        assert doc["stamp"]["cores"] >= 1 and len(doc["stamp"]["load_average"]) == 3
        headings = [ln[3:] for ln in md.splitlines() if ln.startswith("## ")]
        assert headings == [s["title"] for s in doc["sections"]]
        assert f"({topic.name}.md)" in index
