"""Tests of controllers.trajectory.jobfile: the LEARN/TRIM records and BUFFER.JOB layouts (App.
B)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import refused_at_line

from controllers.trajectory.compiler import smooth_sets, trim_sets
from controllers.trajectory.jobfile import (
    JobFileError,
    LearnRecording,
    append_learn_record,
    format_e,
    format_learn_record,
    format_trim_record,
    parse_record,
    read_job,
    read_recording,
    write_job,
    write_recording,
)

SETS = np.array(
    [
        [-200, 300, -100, 100, 150, 0],
        [0, 100, 0, 110, 150, 0],
        [250, -50, 120, 120, 160, 0],
        [250, -50, 120, 120, 160, 812],
        [300, 0, 200, 120, 160, 812],
        [300, 0, 200, 120, 160, 0],
        [-200, 300, -100, 100, 150, 0],
    ]
)


@pytest.mark.parametrize(
    "index,data,text",
    [
        (
            1,
            [-200, 300, -100, 100, 150, 0],
            "    1      -200       300      -100       100       150    0",
        ),
        (
            50,
            [2047, -2048, 0, 242, 300, 1023],
            "   50      2047     -2048         0       242       300 1023",
        ),
    ],
)
def test_learn_record_layout(index, data, text) -> None:
    """(I5,5I10,I5): 60 columns exactly as LEARN writes them."""
    assert format_learn_record(index, data) == text
    assert len(text) == 60
    np.testing.assert_array_equal(parse_record(text), data)
    assert format_trim_record(data) == " " * 5 + text[5:]


def test_recording_round_trip_exact(tmp_path) -> None:
    raw = tmp_path / "TASK.DAT"
    write_recording(raw, LearnRecording(SETS))
    text = raw.read_text()
    assert text.splitlines()[2] == format_learn_record(3, SETS[2])
    back = read_recording(raw)
    assert back.cyclic is None
    np.testing.assert_array_equal(back.sets, SETS)
    write_recording(raw, back, overwrite=True)
    assert raw.read_text() == text  # byte for byte
    trimmed, rep = trim_sets(SETS)
    tr = tmp_path / "TASK.TRM"
    write_recording(tr, LearnRecording(trimmed, rep.cyclic))
    lines = tr.read_text().splitlines()
    assert lines[0] == "    T"
    assert all(line[:5] == "     " for line in lines[1:])
    back = read_recording(tr)
    assert back.cyclic is True
    np.testing.assert_array_equal(back.sets, trimmed)


def test_append_keeps_each_record(tmp_path) -> None:
    path = tmp_path / "PART.DAT"
    for i, s in enumerate(SETS[:3]):
        append_learn_record(path, i + 1, s)
    np.testing.assert_array_equal(read_recording(path).sets, SETS[:3])


#: A well-formed LEARN record (set 1, cyclic flag 0) and the same as set 2, as the
#: malformed recordings below edit them.
ROW_1 = "    1      -200       300      -100       100       150    0\n"
ROW_2 = ROW_1.replace("    1 ", "    2 ", 1)


@pytest.mark.parametrize(
    "content,line,problem",
    [
        (ROW_1 + ROW_2.replace("-200", "-2x0"), 2, "body is not an integer"),
        (ROW_1.replace("    0\n", "\n"), 1, "six fields need"),
        (ROW_1.replace("\n", "    7\n"), 1, "at most 60"),
        ("", 1, "no data sets"),
        ("    X\n", 1, "logical"),
        (ROW_1 + "\n" + ROW_2, 2, "blank line"),
    ],
)
def test_malformed_recording(tmp_path, content, line, problem) -> None:
    refused_at_line(read_recording, tmp_path / "BAD.DAT", content, JobFileError, problem, line)


@pytest.mark.parametrize(
    "value,width,digits,text",
    [
        (1234.5678, 12, 5, " 0.12346E+04"),
        (-1234.5678, 12, 5, "-0.12346E+04"),
        (0.0, 12, 5, " 0.00000E+00"),
        (3.2e-9, 12, 5, " 0.32000E-08"),
        (-0.000123456, 12, 5, "-0.12346E-03"),
    ],
)
def test_format_e(value, width, digits, text) -> None:
    assert format_e(value, width, digits) == text


def _job():
    trimmed, rep = trim_sets(SETS)
    return smooth_sets(trimmed, cyclic=rep.cyclic, source="TASK.DAT", wrist_mode="K")[0]


@pytest.mark.parametrize("mode", ["K", "A"])
def test_job_round_trip_full_precision(tmp_path, mode) -> None:
    trimmed, rep = trim_sets(SETS)
    job, _ = smooth_sets(trimmed, cyclic=rep.cyclic, source="TASK.DAT", wrist_mode=mode)
    path = write_job(tmp_path / "BUFFER.JOB", job)
    back = read_job(path)
    assert back.source == "TASK.DAT" and back.fast == (mode == "A") and back.cyclic
    np.testing.assert_array_equal(back.start, job.start)
    assert back.start_grip == job.start_grip
    assert len(back.sections) == len(job.sections)
    for a, b in zip(job.sections, back.sections, strict=True):
        assert a.gripper == b.gripper
        np.testing.assert_array_equal(a.wrist, b.wrist)
        np.testing.assert_array_equal(a.coef, b.coef)  # E25.17 round-trips doubles
        np.testing.assert_array_equal(a.times_ms, b.times_ms)


def test_job_thesis_precision_layout(tmp_path) -> None:
    job = _job()
    path = write_job(tmp_path / "BUFFER.JOB", job, precision="thesis")
    lines = path.read_text().splitlines()
    assert lines[0] == " " * 20 + "TASK.DAT"
    assert lines[1] == "    F    T"
    assert lines[2] == "".join(f"{v:10d}" for v in SETS[0, :5])
    assert lines[3] == f"{0:10d}"
    assert lines[4] == f"{0:10d}"  # section 1 gripper opening
    n1 = job.sections[0].n_points
    assert lines[5] == f"{n1:10d}"
    first_coef = lines[6 + n1 - 1]
    assert len(first_coef) == 36  # 3E12.5
    back = read_job(path)
    for a, b in zip(job.sections, back.sections, strict=True):
        np.testing.assert_allclose(b.coef, a.coef, rtol=5e-5, atol=0)
        np.testing.assert_allclose(b.times_ms, a.times_ms, rtol=5e-5)
        # E12.5 rounding moves the goal points by a fraction of a code (the reason the
        # default is E25.17): visible, but below one code
        err = np.abs(b.knot_positions() - a.knot_positions()).max()
        assert err < 1.0
    assert err > 1e-3


def test_goal_points_from_polynomials() -> None:
    job = _job()
    for sec in job.sections:
        start, end = sec.goal_points()
        assert np.all(np.isfinite(start)) and np.all(np.isfinite(end))
    np.testing.assert_allclose(job.sections[0].goal_points()[0], SETS[0, :3], atol=1e-9)
    np.testing.assert_allclose(job.sections[-1].goal_points()[1], SETS[-1, :3], atol=1e-7)


@pytest.mark.parametrize(
    "edit,line,problem",
    [
        (lambda ls: ["TASK.DAT"] + ls[1:], 1, "20 blanks"),
        (lambda ls: ls[:1] + ["    Q    T"] + ls[2:], 2, "logical"),
        (lambda ls: ls[:3] + ["         7"] + ls[4:], 4, "0 or 1"),
        (lambda ls: ls[:5] + ["         3"] + ls[6:], 6, "has 3 points"),
        (lambda ls: ls[:-1], len, "file ends"),
        (lambda ls: ls[:-1] + [ls[-1][:-3] + "ZZZ"], len, "not a number"),
    ],
)
def test_malformed_job(tmp_path, edit, line, problem) -> None:
    path = write_job(tmp_path / "BUFFER.JOB", _job())
    lines = path.read_text().splitlines()
    new = edit(lines)
    expect = line(new) + (1 if problem == "file ends" else 0) if callable(line) else line
    refused_at_line(read_job, path, "\n".join(new) + "\n", JobFileError, problem, expect)


def test_bad_arguments(tmp_path) -> None:
    with pytest.raises(ValueError, match="precision"):
        write_job(tmp_path / "X.JOB", _job(), precision="double")
    with pytest.raises(ValueError, match="I10"):
        format_learn_record(1, [12345678901, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"\(k, 6\)"):
        LearnRecording(np.zeros((3, 5)))


def test_the_bounds_follow_learns_memory() -> None:
    from controllers.trajectory.jobfile import MAX_RECORDING_BYTES, MAX_RECORDS
    from controllers.trajectory.programs.common import MAX_SETS

    assert MAX_RECORDS == 2 * (2 * MAX_SETS - 1)
    assert MAX_RECORDING_BYTES >= (MAX_RECORDS + 1) * len(format_learn_record(1, [0] * 6) + "\r\n")


def test_check_job_refuses_what_the_reader_refuses(tmp_path) -> None:
    from controllers.trajectory.jobfile import JobFileError, check_job

    job = _job()
    check_job(job, "J.JOB")  # a compiled job passes
    sec = job.sections[0]
    three = type(sec)(sec.gripper, sec.wrist[:2], sec.coef[:2], sec.times_ms[:2])
    for bad, problem in (
        ([three], r"has 3 points; allowed 2 or 5\.\.200"),
        ([type(sec)(sec.gripper, sec.wrist, sec.coef, sec.times_ms * 0)], r"segment time <= 0"),
        ([type(sec)(sec.gripper, sec.wrist, sec.coef, sec.times_ms * 1e6)], r"at most 3600 s"),
        ([], r"no sections"),
    ):
        job.sections = bad
        with pytest.raises(JobFileError, match=problem):
            check_job(job, "J.JOB")
