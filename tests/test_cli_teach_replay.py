"""Tests of the ``tasrobot teach``, ``compile`` and ``replay`` subcommands (their run())."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from controllers.trajectory.jobfile import LearnRecording, read_job, write_recording

SESSION = """answer overwrite no
0.0 pose body=0 shoulder=0 elbow=0 pitch=60 roll=90
0.5 mem 0.3
1.0 move 1.0 body=15 shoulder=5
2.3 mem 0.3
2.8 esc
"""


def _parser() -> argparse.ArgumentParser:
    from tasrobot.cli import build_parser

    return build_parser()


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
    write_recording(dat, LearnRecording(sets))
    code, out = _run(["compile", str(dat), "--out", str(tmp_path / "X.JOB")], capsys)
    assert code == 0 and "section" in out.out and (tmp_path / "X.JOB").exists()
    with pytest.raises(ValueError, match="--cycles"):
        _run(["replay", str(tmp_path / "X.JOB"), "--cycles", "0"], capsys)
    bad = tmp_path / "BAD.DAT"
    bad.write_text("    1      -2x0\n")
    with pytest.raises(ValueError, match="BAD.DAT, line 1"):
        _run(["compile", str(bad)], capsys)


def _main(argv, capsys):
    from tasrobot.cli import main

    code = main(argv)
    out = capsys.readouterr()
    assert "Traceback" not in out.err
    return code, out


@pytest.fixture(scope="module")
def two_point_job(tmp_path_factory):
    work = tmp_path_factory.mktemp("job")
    sets = np.array([[0, 0, 0, 100, 150, 0], [200, 100, 0, 100, 150, 0]])
    write_recording(work / "LINE.DAT", LearnRecording(sets))
    from controllers.trajectory.replay import compile_recording

    compile_recording(work / "LINE.DAT")
    return work / "BUFFER.JOB"


@pytest.mark.parametrize("cycles", ["1", "2"])
def test_replay_table_of_a_short_or_non_cyclic_job_and_its_recording(
    two_point_job, tmp_path, capsys, cycles
):
    rrd = tmp_path / "line.rrd"
    argv = ["replay", str(two_point_job), "--cycles", cycles, "--dwell", "0.5", "--rrd", str(rrd)]
    code, out = _main(argv, capsys)
    assert code == 0, out.err
    row = next(line for line in out.out.splitlines() if line.startswith("repeatability"))
    assert row.split()[-3:] == ["-", "-", "-"]  # needs cycles 2..N of a cyclic job
    assert rrd.stat().st_size > 1000


def test_compile_refuses_to_overwrite_or_to_write_onto_its_recording(tmp_path, capsys) -> None:
    dat = tmp_path / "SELF.DAT"
    sets = np.array([[0, 0, 0, 100, 150, 0], [200, 100, 0, 100, 150, 0], [0, 0, 0, 100, 150, 0]])
    write_recording(dat, LearnRecording(sets))
    original = dat.read_bytes()
    code, out = _main(["compile", str(dat), "--out", str(dat), "--overwrite"], capsys)
    assert code == 2 and "being read" in out.err and dat.read_bytes() == original
    assert _main(["compile", str(dat)], capsys)[0] == 0
    job = (tmp_path / "BUFFER.JOB").read_bytes()
    trm = (tmp_path / "SELF.TRM").read_bytes()
    code, out = _main(["compile", str(dat), "--wrist", "A"], capsys)
    assert code == 2 and "--overwrite" in out.err
    assert (tmp_path / "BUFFER.JOB").read_bytes() == job
    assert (tmp_path / "SELF.TRM").read_bytes() == trm
    # a .TRM compiles without a second TRIM copy (which would be itself)
    argv = ["compile", str(tmp_path / "SELF.TRM"), "--out", str(tmp_path / "T.JOB")]
    assert _main(argv, capsys)[0] == 0
    assert (tmp_path / "SELF.TRM").read_bytes() == trm
    (tmp_path / "T.JOB").unlink()
    assert _main(["compile", str(dat), "--wrist", "A", "--overwrite"], capsys)[0] == 0
    assert (tmp_path / "BUFFER.JOB").read_bytes() != job
    assert sorted(p.name for p in tmp_path.iterdir()) == ["BUFFER.JOB", "SELF.DAT", "SELF.TRM"]


def test_teach_session_yes_does_not_replace_without_the_flag(tmp_path, capsys) -> None:
    session = tmp_path / "yes.session"
    session.write_text(SESSION.replace("answer overwrite no", "answer overwrite yes"))
    out_file = tmp_path / "KEEP.DAT"
    out_file.write_bytes(b"a recording taught yesterday\n")
    code, out = _main(["teach", str(session), "--out", str(out_file)], capsys)
    assert code == 2 and "--overwrite" in out.err
    assert out_file.read_bytes() == b"a recording taught yesterday\n"
    assert not (tmp_path / "NAME.JOB").exists()
    # the flag and the session's yes: replaced; the session's no still refuses
    assert _main(["teach", str(session), "--out", str(out_file), "--overwrite"], capsys)[0] == 0
    assert len(out_file.read_text().splitlines()) == 2
    session.write_text(SESSION)  # answer overwrite no
    code, out = _main(["teach", str(session), "--out", str(out_file), "--overwrite"], capsys)
    assert code == 2 and "answered no" in out.err


def test_teach_error_later_in_the_session_leaves_the_old_recording(tmp_path, capsys) -> None:
    out_file = tmp_path / "KEEP.DAT"
    out_file.write_bytes(b"a recording taught yesterday\n")
    bad = tmp_path / "late.session"
    bad.write_text(SESSION + "3.0 move 1.0 elbow=80\n3.5 esc\n")  # elbow range is ±45°
    code, out = _main(["teach", str(bad), "--out", str(out_file), "--overwrite"], capsys)
    assert code == 2 and f"{bad}, line 7: elbow = 80 deg is outside" in out.err
    assert out_file.read_bytes() == b"a recording taught yesterday\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["KEEP.DAT", "late.session"]


@pytest.mark.parametrize(
    "argv",
    [
        ["teach", "{s}", "--out", "{d}"],
        ["teach", "{s}", "--out", ""],
        ["compile", "{d}"],
        ["compile", ""],
        ["replay", "{d}"],
        ["replay", "{j}", "--rrd", "{d}"],
        ["replay", "{j}", "--rrd", ""],
        ["step", "--joint", "body", "--rrd", "{d}"],
        ["identify", "--joint", "body", "--rrd", "{d}"],
        ["demo", "--stages", "exercise", "--out", "{d}"],
    ],
)
def test_a_directory_or_an_empty_path_is_a_clean_error(two_point_job, tmp_path, capsys, argv):
    session = tmp_path / "s.session"
    session.write_text(SESSION)
    fill = {"{s}": str(session), "{d}": str(tmp_path), "{j}": str(two_point_job)}
    code, out = _main([fill.get(a, a) for a in argv], capsys)
    assert code == 2
    assert "directory" in out.err or "empty" in out.err, out.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.session"]


def test_teach_never_writes_onto_its_session(tmp_path, capsys) -> None:
    session = tmp_path / "yes.session"
    session.write_text(SESSION.replace("answer overwrite no", "answer overwrite yes"))
    before = session.read_bytes()
    code, out = _main(["teach", str(session), "--out", str(session), "--overwrite"], capsys)
    assert code == 2 and "session being read" in out.err
    assert session.read_bytes() == before


def test_teach_with_fewer_than_two_sets_exits_2_and_says_why(tmp_path, capsys) -> None:
    session = tmp_path / "one.session"
    session.write_text(
        "0.0 pose body=0 shoulder=0 elbow=0 pitch=60 roll=90\n0.5 mem 0.3\n1.5 esc\n"
    )
    code, out = _main(["teach", str(session), "--out", str(tmp_path / "ONE.DAT")], capsys)
    assert code == 2
    assert "LEARN recorded 1 set(s); a job needs at least 2" in out.err
    assert "not_enough" in out.out  # the table still shows what was recorded


@pytest.mark.parametrize("n_sets", [0, 1])
def test_a_short_session_with_overwrite_keeps_the_old_recording_and_name_file(
    tmp_path, capsys, n_sets
) -> None:
    old = tmp_path / "OLD.DAT"
    sets = np.array([[0, 0, 0, 100, 150, 0], [200, 100, 0, 100, 150, 0]])
    write_recording(old, LearnRecording(sets))
    (tmp_path / "NAME.JOB").write_text("OTHER.DAT\n")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    session = tmp_path / "short.session"
    pose = "0.0 pose body=0 shoulder=0 elbow=0 pitch=60 roll=90\n"
    session.write_text(pose + "0.5 mem 0.3\n" * n_sets + "1.5 esc\n")
    before[session.name] = session.read_bytes()
    code, out = _main(["teach", str(session), "--out", str(old), "--overwrite"], capsys)
    assert code == 2 and f"LEARN recorded {n_sets} set(s)" in out.err
    assert f"the existing {old} is kept" in out.err
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_a_trailing_separator_names_a_folder_for_teach_and_compile(tmp_path, capsys) -> None:
    session = tmp_path / "two.session"
    session.write_text(SESSION)
    code, out = _main(["teach", str(session), "--out", f"{tmp_path}/NEWDIR/"], capsys)
    assert code == 2 and "ends with a separator" in out.err
    dat = tmp_path / "A.DAT"
    write_recording(
        dat, LearnRecording(np.array([[0, 0, 0, 100, 150, 0], [200, 100, 0, 100, 150, 0]]))
    )
    code, out = _main(["compile", str(dat), "--out", f"{tmp_path}/jobs/"], capsys)
    assert code == 2 and "ends with a separator" in out.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["A.DAT", "two.session"]
