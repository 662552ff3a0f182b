"""Property-based tests of the readers (hypothesis): any text gives a valid result or a clean error.

The .DAT and .JOB readers (:mod:`controllers.trajectory.jobfile`) and the session reader
(:mod:`controllers.trajectory.operator`, with :func:`controllers.trajectory.replay.check_session`)
are fed
generated files: well-formed ones with codes in and out of range, and well-formed ones
damaged (a character changed, a line dropped or repeated, the file cut, bytes that are
not text). Each read must either return a result whose every field is inside the
model's ranges, or raise a ``ValueError`` whose message starts with ``FILE, line N:``
for a line of the file; nothing else may escape.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from controllers.trajectory.compiler import smooth_sets, trim_sets
from controllers.trajectory.jobfile import format_learn_record, read_job, read_recording, write_job
from controllers.trajectory.operator import JOINTS, parse_session
from controllers.trajectory.replay import check_session
from thesis import DATA_SET_FIELDS as FIELDS
from twin.mjcf.code_ranges import code_ranges

# derandomize: the same examples on every run and machine, so the suite never turns red
# by chance; a reader change that breaks the property still fails it (checked by
# disabling the range and finiteness checks: both reader tests fail).
SETTINGS = settings(
    max_examples=120,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,
)
RANGES = code_ranges()


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def _assert_clean_error(exc: ValueError, path, n_lines: int) -> None:
    text = str(exc)
    m = re.match(rf"{re.escape(str(path))}, line (\d+): \S", text)
    assert m, text
    assert 1 <= int(m.group(1)) <= max(1, n_lines + 1), text


def _in_range(values, names) -> bool:
    return all(
        RANGES.of(n)[0] <= int(v) <= RANGES.of(n)[1] for v, n in zip(values, names, strict=True)
    )


# --------------------------------------------------------------------------- .DAT ---

_code = st.one_of(
    st.integers(-2048, 2047), st.integers(-99_999_999, 999_999_999), st.integers(-300, 600)
)
_record = st.tuples(*[_code] * 5, st.integers(-9999, 99999))


def _damage(text: str, data) -> str:
    """One random damage to a text file: change, drop, repeat, cut, or leave it."""
    lines = text.splitlines(keepends=True)
    how = data.draw(
        st.sampled_from(["none", "char", "drop", "repeat", "cut", "insert", "number", "number"])
    )
    if how == "none" or not text:
        return text
    if how == "number":  # one number replaced by another, right-justified in its field
        fields = list(re.finditer(r"\s*[-+]?\d[\w.+-]*", text))
        m = fields[data.draw(st.integers(0, len(fields) - 1))]
        new = data.draw(
            st.one_of(
                st.integers(-99_999, 99_999).map(str),
                st.sampled_from(["1E999", "-1E999", "0.1E+05", "-0.5E+04", "NaN", "0"]),
            )
        )
        return text[: m.start()] + new.rjust(m.end() - m.start()) + text[m.end() :]
    if how == "char":
        i = data.draw(st.integers(0, len(text) - 1))
        return text[:i] + data.draw(st.characters(codec="utf-8")) + text[i + 1 :]
    if how == "cut":
        return text[: data.draw(st.integers(0, len(text)))]
    k = data.draw(st.integers(0, len(lines) - 1))
    if how == "drop":
        return "".join(lines[:k] + lines[k + 1 :])
    if how == "repeat":
        return "".join(lines[: k + 1] + lines[k:])
    return "".join(lines[:k] + [data.draw(st.text(max_size=70)) + "\n"] + lines[k:])


def _read_or_refused(read, path, text: str):
    """``read(path)`` of ``text`` written to ``path``; None where the reader refuses it with
    a clean error (:func:`_assert_clean_error`)."""
    path.write_text(text, encoding="utf-8")
    try:
        return read(path)
    except ValueError as exc:
        _assert_clean_error(exc, path, len(text.splitlines()))
        return None


@SETTINGS
@given(records=st.lists(_record, min_size=0, max_size=8), data=st.data())
def test_recording_reader_returns_valid_sets_or_names_file_and_line(folder, records, data):
    rows = []
    for i, r in enumerate(records, start=1):
        try:
            rows.append(format_learn_record(i, r))
        except ValueError:  # a value too wide for its field: write the field anyway
            rows.append(f"{i:5d}" + "".join(f"{v:10d}" for v in r[:5]) + f"{r[5]:5d}")
    text = _damage("".join(row + "\n" for row in rows), data)
    rec = _read_or_refused(read_recording, folder / "FUZZ.DAT", text)
    if rec is None:
        return
    assert len(rec) >= 1
    for s in rec.sets:
        assert _in_range(s, FIELDS)


@SETTINGS
@given(data=st.binary(max_size=200))
def test_recording_reader_on_any_bytes(folder, data):
    path = folder / "BYTES.DAT"
    path.write_bytes(data)
    try:
        rec = read_recording(path)
    except ValueError as exc:
        _assert_clean_error(exc, path, data.count(b"\n") + 1)
        return
    for s in rec.sets:
        assert _in_range(s, FIELDS)


# --------------------------------------------------------------------------- .JOB ---


def _job_text(folder, sets: np.ndarray, mode: str) -> str:
    trimmed, rep = trim_sets(sets)
    job, _ = smooth_sets(trimmed, cyclic=rep.cyclic, source="FUZZ.DAT", wrist_mode=mode)
    path = folder / "GOOD.JOB"
    write_job(path, job, overwrite=True)
    return path.read_text()


_points = st.lists(
    st.tuples(
        st.integers(-1500, 1500),
        st.integers(-1500, 1500),
        st.integers(-1500, 1500),
        st.integers(0, 242),
        st.integers(0, 450),
        st.sampled_from([0, 0, 600]),
    ),
    min_size=2,
    max_size=7,
    unique_by=lambda p: p[:3],
)


@SETTINGS
@given(points=_points, mode=st.sampled_from("KA"), data=st.data())
def test_job_reader_returns_valid_job_or_names_file_and_line(folder, points, mode, data):
    job = _read_or_refused(
        read_job, folder / "FUZZ.JOB", _damage(_job_text(folder, np.array(points), mode), data)
    )
    if job is None:
        return
    assert _in_range(job.start, FIELDS[:5])
    for sec in job.sections:
        assert RANGES.gripper[0] <= sec.gripper <= RANGES.gripper[1]
        assert all(_in_range(w, ("pitch", "roll")) for w in sec.wrist)
        assert np.all(np.isfinite(sec.coef)) and np.all(sec.times_ms > 0)
        knots = sec.knot_positions()
        assert np.all(knots >= -2048.5) and np.all(knots <= 2047.5)


# --------------------------------------------------------------------------- sessions ---

_angle = st.one_of(
    st.floats(-200, 200, allow_nan=False),
    st.sampled_from(["nan", "inf", "x", "1e400", "-0"]),
)
_joint_arg = st.tuples(st.sampled_from([*JOINTS, "wrist"]), _angle).map(lambda t: f"{t[0]}={t[1]}")
_event = st.one_of(
    st.tuples(st.sampled_from(["pose", "move"]), st.lists(_joint_arg, max_size=5)).map(
        lambda t: f"{t[0]} {'1.0 ' if t[0] == 'move' else ''}{' '.join(t[1])}"
    ),
    st.sampled_from(["mem", "mem 0.3", "grip 0.5", "grip -1", "esc", "esc 1", "jump"]),
)
_line = st.one_of(
    st.tuples(st.floats(-1, 30, allow_nan=False), _event).map(lambda t: f"{t[0]:.2f} {t[1]}"),
    st.sampled_from(
        ["units deg", "units rad", "units km", "answer overwrite no", "answer end_point up", "#"]
    ),
    st.text(max_size=30),
)


@pytest.fixture(scope="module")
def twin():
    from twin.system import Twin

    return Twin()


@SETTINGS
@given(lines=st.lists(_line, max_size=10))
def test_session_reader_returns_a_playable_session_or_names_file_and_line(twin, lines):
    first = "0.0 pose body=0 shoulder=0 elbow=0 pitch=60 roll=90"
    text = "\n".join([first, *lines]) + "\n"
    try:
        ses = parse_session(text, "FUZZ.session")
        check_session(ses, twin)
    except ValueError as exc:
        _assert_clean_error(exc, "FUZZ.session", len(text.splitlines()))
        return
    assert any(e.kind == "esc" for e in ses.events)
    for e in ses.events:
        for j, value in e.targets_rad:
            lo, hi = twin.arm.joint_range(JOINTS[j])
            assert lo - 1e-9 <= value <= hi + 1e-9


# --------------------------------------------------------------------------- compile ---

_in_range_set = st.tuples(
    st.integers(-2048, 2047),
    st.integers(-2048, 2047),
    st.integers(-2048, 2047),
    st.integers(0, 242),
    st.integers(0, 450),
    st.sampled_from([0, 0, 0, 300, 2047]),
)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(sets=st.lists(_in_range_set, min_size=1, max_size=12))
def test_compile_of_any_readable_recording_gives_a_job_in_range_or_names_the_file(
    tmp_path_factory, sets
):
    from controllers.trajectory.compiler import check_path_range
    from controllers.trajectory.jobfile import LearnRecording, write_recording
    from controllers.trajectory.replay import compile_recording

    work = tmp_path_factory.mktemp("compile")
    dat = work / "ANY.DAT"
    write_recording(dat, LearnRecording(np.array(sets)))
    try:
        job, _, path = compile_recording(dat)
    except ValueError as exc:
        assert str(exc).startswith(f"{dat}: "), str(exc)
        assert sorted(p.name for p in work.iterdir()) == ["ANY.DAT"]  # nothing written
        return
    check_path_range(read_job(path))  # what was written reads back and stays in range
    assert sorted(p.name for p in work.iterdir()) == ["ANY.DAT", "ANY.TRM", "BUFFER.JOB"]


# ------------------------------------------------------------ bench CSV, model file ---

#: Fewer examples for the two readers whose every field the corpus already covers.
FEW = settings(SETTINGS, max_examples=40)

_csv_field = st.one_of(
    st.integers(-2100, 2100).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["", "x", "1.5", "0.05", "nan", "1e300", " 7 "]),
)


@FEW
@given(
    rows=st.lists(st.tuples(_csv_field, _csv_field, _csv_field), min_size=1, max_size=8),
    data=st.data(),
)
def test_csv_reader_returns_a_record_in_range_or_names_the_file(folder, rows, data):
    from identification.record_file import CODE_HIGH, CODE_LOW, load_csv

    good = [f"{0.05 * i:.2f},{(-1) ** i * 10},{i}" for i in range(len(rows))]
    pick = [data.draw(st.booleans()) for _ in rows]
    mixed = [",".join(r) if bad else g for r, g, bad in zip(rows, good, pick, strict=True)]
    text = _damage("time_s,input_code,output_code\n" + "".join(m + "\n" for m in mixed), data)
    path = folder / "FUZZ.csv"
    path.write_text(text, encoding="utf-8")
    try:
        rec = load_csv(path, "body")
    except ValueError as exc:
        assert str(exc).startswith(f"{path}"), exc
        return
    for codes in (rec.input_codes, rec.output_codes):
        assert np.all((codes >= CODE_LOW) & (codes <= CODE_HIGH))


@FEW
@given(
    changes=st.dictionaries(
        st.sampled_from(["joint", "dt_s", "k", "T3_s", "continuous", "settings", "extra"]),
        st.one_of(
            st.none(), st.integers(), st.floats(), st.text(max_size=5), st.lists(st.floats())
        ),
        max_size=3,
    )
)
def test_model_reader_returns_a_finite_model_or_names_the_file_and_field(folder, changes):
    import json
    import math
    from pathlib import Path

    from identification import model_file

    bad = Path(__file__).parent / "data" / "bad"
    d = json.loads((bad / "model_extra_field.json").read_text())
    del d["colour"]
    d.update(changes)
    path = folder / "FUZZ.json"
    path.write_text(json.dumps(d))
    try:
        model = model_file.load(path)
    except ValueError as exc:
        assert re.match(rf"{re.escape(str(path))}(, line \d+)?: ", str(exc)), exc
        assert "field" in str(exc) or "not JSON" in str(exc), exc
        return
    assert math.isfinite(model.dt_s) and model.dt_s > 0 and math.isfinite(model.k)
    assert model.joint in ("body", "shoulder", "elbow")
