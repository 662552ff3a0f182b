"""Tests of the ``tasrobot teach``, ``compile`` and ``replay`` subcommands (their run())."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from controllers.jobfile import Recording, read_job, write_recording
from tasrobot.commands import compile as compile_cmd
from tasrobot.commands import replay as replay_cmd
from tasrobot.commands import teach as teach_cmd

SESSION = """answer overwrite no
0.0 pose body=0 shoulder=0 elbow=0 pitch=60 roll=90
0.5 mem 0.3
1.0 move 1.0 body=15 shoulder=5
2.3 mem 0.3
2.8 esc
"""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser()
    sub = p.add_subparsers()
    for m in (teach_cmd, compile_cmd, replay_cmd):
        m.register(sub)
    return p


def _run(argv, capsys):
    args = _parser().parse_args(argv)
    code = args.func(args)
    return code, capsys.readouterr()


def test_teach_compile_replay_json(tmp_path, capsys) -> None:
    session = tmp_path / "two.session"
    session.write_text(SESSION)
    dat = tmp_path / "TWO.DAT"
    code, out = _run(["teach", str(session), "--out", str(dat), "--json"], capsys)
    assert code == 0
    taught = json.loads(out.out)
    assert taught["n_taught"] == 2 and taught["status"] == "done"
    # OPFILE: the recording exists now, and the session does not consent
    with pytest.raises(FileExistsError, match="TWO.DAT"):
        _run(["teach", str(session), "--out", str(dat)], capsys)
    code, out = _run(["compile", str(dat), "--wrist", "A", "--json"], capsys)
    assert code == 0
    compiled = json.loads(out.out)
    assert compiled["wrist_mode"] == "A" and compiled["points_per_section"] == [2]
    job = tmp_path / "BUFFER.JOB"
    assert read_job(job).fast
    code, out = _run(["replay", str(job), "--cycles", "2", "--dwell", "1", "--json"], capsys)
    assert code == 0
    summary = json.loads(out.out)
    for key in (
        "cycles",
        "goal_error_deg",
        "repeatability_rms_deg",
        "max_tracking_error_deg",
        "damage",
    ):
        assert key in summary
    assert summary["cycles"] == 1  # a non-cyclic job runs once
    assert len(summary["goal_error_deg"]) == 3 and summary["damage"] is False
    assert "replay [" not in out.out  # progress goes to stderr only


def test_compile_table_and_errors(tmp_path, capsys) -> None:
    dat = tmp_path / "T.DAT"
    sets = np.array([[0, 0, 0, 100, 150, 0], [200, 100, 0, 100, 150, 0], [0, 0, 0, 100, 150, 0]])
    write_recording(dat, Recording(sets))
    code, out = _run(["compile", str(dat), "--out", str(tmp_path / "X.JOB")], capsys)
    assert code == 0 and "section" in out.out and (tmp_path / "X.JOB").exists()
    with pytest.raises(ValueError, match="--cycles"):
        _run(["replay", str(tmp_path / "X.JOB"), "--cycles", "0"], capsys)
    bad = tmp_path / "BAD.DAT"
    bad.write_text("    1      -2x0\n")
    with pytest.raises(ValueError, match="BAD.DAT, line 1"):
        _run(["compile", str(bad)], capsys)
