"""The thesis's file layouts: LEARN/TRIM recordings and the compiled job BUFFER.JOB (App. B).

Recording (``XXX.DAT``), one data set per line, Fortran fixed width:

* written by LEARN: ``(I5,5I10,I5)`` = record number, body, shoulder, elbow, pitch, roll
  codes, gripper-pot code (0 = closed), 60 columns, no header;
* rewritten by TRIM: a first line ``(L5)`` holding the cyclic flag (``    T``/``    F``),
  then records ``(5X,5I10,I5)`` (the number columns blank). TRIM and SMOOTH read
  records with ``(5X,5I10,I5)``, so both layouts are read here.

Compiled job (``BUFFER.JOB``, written by SMOOTH, read by GO), line by line:

=========================  ==========  =================================================
line                       format      contents
=========================  ==========  =================================================
1                          (20X,A)     name of the recording the job was compiled from
2                          (2L5)       FAST (wrist mode A), CYCLIC
3                          (5I10)      start point: body, shoulder, elbow, pitch, roll
4                          (I10)       gripper state at the start (0 closed, 1 open)
per section: 1             (I10)       gripper opening of the section (pot code, 0 closed)
per section: 2             (I10)       number of points N
per section: wrist         (2I10)      N-1 lines (mode K: pitch, roll at points 2..N) or
                                       1 line (mode A: at point N)
per section: coefficients  (kE w.d)    N = 2: 3 lines (4E) C1 C4 C5 C6 per joint;
                                       N >= 5: 3 lines (3E) C1 C4 C5 (first segment),
                                       3(N-3) lines (4E) C1..C4 (segment by segment,
                                       joint by joint), 3 lines (5E) C1..C5 (last)
per section: times         (E w.d)     N-1 lines: real time of each segment, ms
=========================  ==========  =================================================

The coefficients are those of ``x(t) = sum C_i t^(i-1)`` with ``t`` in ms from the
segment start and ``x`` in joint codes (RENEW with ``S`` in ms, SMOOTH).

Decision (the modern equivalent asked for): the job keeps BUFFER.JOB's layout record for
record (so the file reads like the thesis's and GO's reading order is unchanged), but its
real fields are written ``E25.17`` instead of ``E12.5`` by default. E12.5 keeps five
significant figures; with ``t`` in ms the quartic and quintic terms at the end of a
two-second segment are thousands of codes that cancel, so the rounding moves the
evaluated path (by a third of a code at a goal point of the test task) and breaks the
exact continuity the planner guarantees. ``precision="thesis"`` writes the original
E12.5; the reader takes the field width from each line (line length / number of
fields), so it reads either.

A malformed file raises :class:`JobFileError` (a ``ValueError``) naming the file, the
line and the problem: a field that is not a number, a code outside the joint's range
(:func:`twin.mjcf.code_ranges.code_ranges`, from the model), a real that is not finite, a
file that is binary or not UTF-8 (:func:`files.read_text`). The writers go through
:mod:`files`: the file is written whole or not at all, and an existing one is
replaced only with ``overwrite=True``.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from files import read_text, write_text
from records import Record
from thesis import DATA_SET_FIELDS
from twin.mjcf.code_ranges import code_ranges

__all__ = [
    "MAX_SESSION_S",
    "MAX_RECORDS",
    "MAX_RECORDING_BYTES",
    "MAX_JOB_SEGMENTS",
    "MAX_JOB_BYTES",
    "JobFileError",
    "check_job",
    "LearnRecording",
    "JobSection",
    "Job",
    "format_learn_record",
    "format_trim_record",
    "parse_record",
    "read_recording",
    "write_recording",
    "append_learn_record",
    "format_e",
    "read_job",
    "write_job",
]

#: The longest a teaching session may last, s: LEARN's time limit (a person teaches 50
#: sets at most, §7.2b; an hour of simulated teaching is also about the most a run of the
#: twin takes on one core). A job's section is no longer than a session can be.
MAX_SESSION_S = 3600.0

#: LEARN's memory (§7.2b, the listing's JOINT(6, 50)).
_LEARN_SETS = 50

#: The most records a recording can hold: LEARN's 50 sets become 2 * 50 - 1 with the
#: end-point option ``reverse``, and TRIM's INSERT adds at most one midpoint per set
#: (two for a group of two sets, one for a group of three, none otherwise).
MAX_RECORDS = 2 * (2 * _LEARN_SETS - 1)

#: The most bytes a recording can be: MAX_RECORDS lines of 60 columns (and the flag line),
#: with CRLF line ends.
MAX_RECORDING_BYTES = (MAX_RECORDS + 1) * 62

#: The most segments a job holds (every data set of the largest recording a segment end).
MAX_JOB_SEGMENTS = MAX_RECORDS

#: The most bytes a job can be: per segment a wrist line, three lines of at most five
#: E25.17 fields and a time line; per section two I10 lines; four header lines.
MAX_JOB_BYTES = 4 * 82 + MAX_JOB_SEGMENTS * (22 + 3 * 127 + 27 + 2 * 12)

_INT_RE = re.compile(r"^\s*[-+]?\d+\s*$")
_REAL_RE = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([EeDd][-+]?\d+)?\s*$")
_PRECISION = {"full": (25, 17), "thesis": (12, 5)}


class JobFileError(ValueError):
    """A recording or job file that does not follow its layout (names file, line, problem)."""

    def __init__(self, path: str | os.PathLike, line: int, problem: str):
        self.path = str(path)
        self.line = line
        self.problem = problem
        super().__init__(f"{self.path}, line {line}: {problem}")


# --------------------------------------------------------------------------- integers ---


def _fmt_int(value: int, width: int, what: str) -> str:
    text = str(int(value))
    if len(text) > width:
        raise ValueError(f"{what} = {value} does not fit an I{width} field")
    return text.rjust(width)


def _parse_int(field_text: str, path, line: int, what: str) -> int:
    if not _INT_RE.match(field_text):
        raise JobFileError(path, line, f"{what} is not an integer: {field_text.strip()!r}")
    return int(field_text)


def _parse_logical(text: str, path, line: int, what: str) -> bool:
    t = text.strip().lstrip(".").upper()
    if t[:1] == "T":
        return True
    if t[:1] == "F":
        return False
    raise JobFileError(path, line, f"{what} is not a Fortran logical (T/F): {text.strip()!r}")


# --------------------------------------------------------------------------- records ---


def format_learn_record(index: int, data_set: Sequence[int]) -> str:
    """One LEARN record, ``(I5,5I10,I5)``: number, five joint codes, gripper pot."""
    vals = [int(v) for v in data_set]
    if len(vals) != 6:
        raise ValueError(f"data_set must have 6 codes {DATA_SET_FIELDS}; got {len(vals)}")
    return (
        _fmt_int(index, 5, "record number")
        + "".join(_fmt_int(v, 10, DATA_SET_FIELDS[j]) for j, v in enumerate(vals[:5]))
        + _fmt_int(vals[5], 5, "gripper")
    )


def format_trim_record(data_set: Sequence[int]) -> str:
    """One TRIM record, ``(5X,5I10,I5)``."""
    return " " * 5 + format_learn_record(0, data_set)[5:]


def parse_record(text: str, path: str | os.PathLike = "<string>", line: int = 1) -> np.ndarray:
    """Read one record with ``(5X,5I10,I5)``; returns the six codes."""
    body = text.rstrip("\r\n")
    if len(body.rstrip()) > 60:
        raise JobFileError(path, line, f"record is {len(body.rstrip())} columns, at most 60")
    if len(body.rstrip()) < 56:
        raise JobFileError(
            path, line, f"record is {len(body.rstrip())} columns; six fields need 56 to 60"
        )
    lead = body[:5]
    if lead.strip() and not _INT_RE.match(lead):
        raise JobFileError(path, line, f"record number is not an integer: {lead.strip()!r}")
    body = body.ljust(60)
    out = np.empty(6, dtype=np.int64)
    for j in range(5):
        out[j] = _parse_int(body[5 + 10 * j : 15 + 10 * j], path, line, DATA_SET_FIELDS[j])
    out[5] = _parse_int(body[55:60], path, line, "gripper")
    _check_codes(out, DATA_SET_FIELDS, path, line)
    return out


def _check_codes(values, names: Sequence[str], path, line: int) -> None:
    """Every code in its joint's range (the model's), or :class:`JobFileError`."""
    ranges = code_ranges()
    for name, v in zip(names, values, strict=True):
        problem = ranges.check(name, int(v))
        if problem:
            raise JobFileError(path, line, problem)


def _read_lines(path: Path, what: str, max_bytes: int) -> list[str]:
    """The file's lines; a missing, special, too large, binary or non-UTF-8 file is an
    error naming it."""
    return read_text(path, what, max_bytes).splitlines()


@dataclass
class LearnRecording(Record):
    """Data sets of a taught task.

    Attributes
    ----------
    sets
        ``(k, 6)`` integer codes: body, shoulder, elbow, pitch, roll, gripper pot.
    cyclic
        TRIM's flag (first and last sets equal on the five joints); ``None`` for a raw
        LEARN file, which has no flag line.
    """

    sets: np.ndarray
    cyclic: bool | None = None

    def __post_init__(self) -> None:
        s = np.asarray(self.sets, dtype=np.int64)
        if s.ndim != 2 or s.shape[1] != 6:
            raise ValueError(f"sets must be a (k, 6) array; got shape {s.shape}")
        self.sets = s

    def __len__(self) -> int:
        return self.sets.shape[0]

    json_lists = ("sets",)
    json_order = ("cyclic", "sets")


def read_recording(path: str | os.PathLike) -> LearnRecording:
    """Read a LEARN recording or a TRIMmed one (flag line first)."""
    path = Path(path)
    lines = _read_lines(path, "recording", MAX_RECORDING_BYTES)
    cyclic: bool | None = None
    start = 0
    if lines and len(lines[0].rstrip()) <= 5 and lines[0].strip():
        cyclic = _parse_logical(lines[0], path, 1, "cyclic flag")
        start = 1
    sets = []
    for i in range(start, len(lines)):
        if not lines[i].strip():
            if any(x.strip() for x in lines[i:]):
                raise JobFileError(path, i + 1, "blank line between records")
            break
        if len(sets) == MAX_RECORDS:
            raise JobFileError(
                path,
                i + 1,
                f"more than {MAX_RECORDS} records; LEARN and TRIM write at most {MAX_RECORDS}",
            )
        sets.append(parse_record(lines[i], path, i + 1))
    if not sets:
        raise JobFileError(path, max(1, len(lines)), "no data sets in the file")
    return LearnRecording(np.array(sets), cyclic)


def write_recording(
    path: str | os.PathLike, recording: LearnRecording, *, overwrite: bool = False
) -> Path:
    """Write a recording: LEARN's layout if ``cyclic is None``, else TRIM's.

    An existing file is replaced only with ``overwrite=True`` (:mod:`files`).
    """
    path = Path(path)
    for i, s in enumerate(recording.sets):
        _check_codes(s, DATA_SET_FIELDS, path, i + 1 + (recording.cyclic is not None))
    if recording.cyclic is None:
        rows = [format_learn_record(i + 1, s) for i, s in enumerate(recording.sets)]
    else:
        rows = [("T" if recording.cyclic else "F").rjust(5)]
        rows += [format_trim_record(s) for s in recording.sets]
    return write_text(path, "".join(r + "\n" for r in rows), overwrite=overwrite)


def append_learn_record(path: str | os.PathLike, index: int, data_set: Sequence[int]) -> None:
    """Append one LEARN record and flush it to disk (so an interrupted LEARN keeps it)."""
    with open(path, "a") as fh:
        fh.write(format_learn_record(index, data_set) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


# --------------------------------------------------------------------------- reals ---


def format_e(value: float, width: int = 12, digits: int = 5) -> str:
    """Fortran ``Ew.d`` output: ``0.ddddd`` mantissa, two-digit exponent, right-justified."""
    if not math.isfinite(value):
        raise ValueError(f"cannot write {value!r} in an E field")
    if value == 0.0:
        mant, exp = "0" * digits, 0
    else:
        text = f"{abs(value):.{digits - 1}e}"
        m, e = text.split("e")
        mant, exp = m.replace(".", ""), int(e) + 1
    if abs(exp) > 99:
        raise ValueError(
            f"{value!r} needs a three-digit exponent; E{width}.{digits} cannot hold it"
        )
    sign = "-" if value < 0 else ""
    out = f"{sign}0.{mant}E{'-' if exp < 0 else '+'}{abs(exp):02d}"
    if len(out) > width:
        raise ValueError(f"{value!r} does not fit E{width}.{digits}")
    return out.rjust(width)


def _fmt_reals(values: Iterable[float], precision: str) -> str:
    w, d = _PRECISION[precision]
    return "".join(format_e(float(v), w, d) for v in values)


def _parse_reals(text: str, count: int, path, line: int, what: str) -> np.ndarray:
    body = text.rstrip("\r\n")
    if len(body) == 0 or len(body) % count:
        raise JobFileError(
            path,
            line,
            f"{what}: expected {count} equal-width E fields, line has {len(body)} columns",
        )
    w = len(body) // count
    out = np.empty(count)
    for i in range(count):
        f = body[i * w : (i + 1) * w]
        if not _REAL_RE.match(f):
            raise JobFileError(path, line, f"{what}: field {i + 1} is not a number: {f.strip()!r}")
        out[i] = float(f.replace("D", "E").replace("d", "e"))
        if not math.isfinite(out[i]):
            raise JobFileError(path, line, f"{what}: field {i + 1} is not finite: {f.strip()!r}")
    return out


# --------------------------------------------------------------------------- jobs ---


@dataclass
class JobSection:
    """One section of a compiled job (SPLINE's output for it).

    Attributes
    ----------
    gripper
        Gripper opening during the section (pot code of its first set; 0 = closed).
    wrist
        ``(N-1, 2)`` (mode K) or ``(1, 2)`` (mode A) wrist targets (pitch, roll).
    coef
        ``(N-1, 3, 6)`` real-time coefficients ``C1..C6`` of each segment and DC joint,
        ``t`` in ms, codes (unused powers zero).
    times_ms
        ``(N-1,)`` segment durations, ms.
    """

    gripper: int
    wrist: np.ndarray
    coef: np.ndarray
    times_ms: np.ndarray

    @property
    def n_points(self) -> int:
        """Number of points N of the section."""
        return self.coef.shape[0] + 1

    def goal_points(self) -> tuple[np.ndarray, np.ndarray]:
        """Start and end positions (codes) of the DC joints, from the polynomials."""
        start = self.coef[0, :, 0].copy()
        T = self.times_ms[-1]
        end = (self.coef[-1] * T ** np.arange(6.0)).sum(axis=1)
        return start, end

    def knot_positions(self) -> np.ndarray:
        """``(N, 3)`` positions (codes) at every point of the section."""
        starts = self.coef[:, :, 0]
        return np.vstack([starts, self.goal_points()[1][None, :]])


@dataclass
class Job(Record):
    """A compiled task (BUFFER.JOB)."""

    source: str
    fast: bool
    cyclic: bool
    start: np.ndarray
    start_grip: int
    sections: list[JobSection] = field(default_factory=list)

    @property
    def wrist_mode(self) -> str:
        """``"A"`` if only grip-point wrist positions are kept, else ``"K"``."""
        return "A" if self.fast else "K"

    @property
    def duration_s(self) -> float:
        """Planned path time of one cycle (s), without gripper actions."""
        return float(sum(s.times_ms.sum() for s in self.sections)) / 1000.0

    @property
    def start_codes(self) -> list[int]:
        """The start set's codes as integers."""
        return [int(v) for v in self.start]

    @property
    def n_sections(self) -> int:
        return len(self.sections)

    @property
    def points_per_section(self) -> list[int]:
        return [s.n_points for s in self.sections]

    @property
    def gripper_per_section(self) -> list[int]:
        return [int(s.gripper) for s in self.sections]

    #: JSON: a summary (the sections by their sizes and grips).
    json_omit = ("fast", "start", "start_grip", "sections")
    derived = (
        "wrist_mode",
        "start_codes",
        "n_sections",
        "points_per_section",
        "gripper_per_section",
        "duration_s",
    )
    json_rename = {"start_codes": "start"}
    json_order = ("source", "wrist_mode", "cyclic")


def write_job(
    path: str | os.PathLike, job: Job, *, precision: str = "full", overwrite: bool = False
) -> Path:
    """Write ``job`` in BUFFER.JOB's layout (see the module docstring).

    An existing file is replaced only with ``overwrite=True`` (:mod:`files`).
    """
    if precision not in _PRECISION:
        raise ValueError(f"precision must be 'full' or 'thesis', got {precision!r}")
    rows = [" " * 20 + job.source]
    rows.append(("T" if job.fast else "F").rjust(5) + ("T" if job.cyclic else "F").rjust(5))
    rows.append("".join(_fmt_int(v, 10, DATA_SET_FIELDS[j]) for j, v in enumerate(job.start)))
    rows.append(_fmt_int(job.start_grip, 10, "start gripper state"))
    for sec in job.sections:
        n = sec.n_points
        rows.append(_fmt_int(sec.gripper, 10, "section gripper"))
        rows.append(_fmt_int(n, 10, "number of points"))
        for p, r in sec.wrist:
            rows.append(_fmt_int(p, 10, "pitch") + _fmt_int(r, 10, "roll"))
        if n == 2:
            for j in range(3):
                rows.append(_fmt_reals(sec.coef[0, j, [0, 3, 4, 5]], precision))
        else:
            for j in range(3):
                rows.append(_fmt_reals(sec.coef[0, j, [0, 3, 4]], precision))
            for s in range(1, n - 2):
                for j in range(3):
                    rows.append(_fmt_reals(sec.coef[s, j, :4], precision))
            for j in range(3):
                rows.append(_fmt_reals(sec.coef[n - 2, j, :5], precision))
        for t in sec.times_ms:
            rows.append(_fmt_reals([t], precision))
    return write_text(path, "".join(r + "\n" for r in rows), overwrite=overwrite)


def _check_knots(section: JobSection, k: int, path, line: int) -> None:
    """Every point of a section (segment starts and the end) inside the DC joints' ranges."""
    knots = section.knot_positions()
    if not np.all(np.isfinite(knots)):
        raise JobFileError(path, line, f"section {k}: the coefficients give a non-finite point")
    ranges = code_ranges()
    for p, point in enumerate(knots, start=1):
        for name, v in zip(DATA_SET_FIELDS[:3], point, strict=True):
            lo, hi = ranges.of(name)
            if not lo - 0.5 < v < hi + 0.5:  # GO sends NINT(v): -2048.5 becomes -2049
                raise JobFileError(
                    path,
                    line,
                    f"section {k} point {p}: {name} at {v:.1f} codes is outside the "
                    f"joint's range {lo}..{hi} (GO rounds it to {_nint(v)})",
                )


def _nint(v: float) -> int:
    """Fortran NINT: half away from zero (as GO rounds a code)."""
    return int(math.floor(v + 0.5)) if v >= 0 else -int(math.floor(0.5 - v))


def check_job(job: Job, path: str | os.PathLike = "<job>") -> None:
    """What :func:`read_job` checks, on a job in memory (``compile`` refuses what ``replay``
    would): the sections' sizes and times, every point in range, the job's size.

    Parameters
    ----------
    job : Job
        The job.
    path : str or PathLike
        The file it is (or will be), for the messages.
    """
    if not job.sections:
        raise JobFileError(path, 1, "no sections in the job")
    if sum(sec.n_points - 1 for sec in job.sections) > MAX_JOB_SEGMENTS:
        raise JobFileError(path, 1, f"more than {MAX_JOB_SEGMENTS} segments in the job")
    for k, sec in enumerate(job.sections, start=1):
        _check_section(sec, k, path, 1)


def _check_section(section: JobSection, k: int, path, line: int) -> None:
    """A section's size, times and points (the reader's checks after its fields)."""
    n = section.n_points
    if n != 2 and not 5 <= n <= 200:
        raise JobFileError(path, line, f"section {k} has {n} points; allowed 2 or 5..200")
    times = section.times_ms
    if np.any(times <= 0):
        raise JobFileError(path, line, f"section {k} has a segment time <= 0 ms")
    if float(times.sum()) > MAX_SESSION_S * 1000.0:
        raise JobFileError(
            path,
            line,
            f"section {k} lasts {float(times.sum()) / 1000.0:.6g} s; a section lasts at most "
            f"{MAX_SESSION_S:g} s (no session is longer)",
        )
    _check_knots(section, k, path, line)


class _Lines:
    def __init__(self, path: Path):
        self.path = path
        self.lines = _read_lines(path, "job file", MAX_JOB_BYTES)
        self.i = 0

    def next(self, what: str) -> str:
        if self.i >= len(self.lines):
            raise JobFileError(self.path, self.i + 1, f"file ends where {what} was expected")
        self.i += 1
        return self.lines[self.i - 1]

    def ints(self, count: int, width: int, what: str) -> list[int]:
        text = self.next(what)
        if len(text.rstrip()) > count * width:
            raise JobFileError(
                self.path, self.i, f"{what}: more than {count} I{width} fields on the line"
            )
        text = text.ljust(count * width)
        return [
            _parse_int(text[k * width : (k + 1) * width], self.path, self.i, what)
            for k in range(count)
        ]

    def reals(self, count: int, what: str) -> np.ndarray:
        text = self.next(what)
        return _parse_reals(text, count, self.path, self.i, what)

    @property
    def done(self) -> bool:
        return all(not x.strip() for x in self.lines[self.i :])


def read_job(path: str | os.PathLike) -> Job:
    """Read a BUFFER.JOB-layout file (either real precision)."""
    path = Path(path)
    src = _Lines(path)
    head = src.next("the source name (20X,A)")
    if len(head) < 21 or head[:20].strip():
        raise JobFileError(path, 1, "first line must be 20 blanks then the recording's name")
    source = head[20:].rstrip()
    flags = src.next("FAST, CYCLIC (2L5)")
    if len(flags.rstrip()) > 10 or len(flags.rstrip()) < 6:
        raise JobFileError(path, 2, "expected two L5 fields (FAST, CYCLIC)")
    flags = flags.ljust(10)
    fast = _parse_logical(flags[:5], path, 2, "FAST")
    cyclic = _parse_logical(flags[5:10], path, 2, "CYCLIC")
    start = np.array(src.ints(5, 10, "the start point (5I10)"), dtype=np.int64)
    _check_codes(start, DATA_SET_FIELDS[:5], path, src.i)
    (start_grip,) = src.ints(1, 10, "the start gripper state (I10)")
    if start_grip not in (0, 1):
        raise JobFileError(path, src.i, f"start gripper state must be 0 or 1, got {start_grip}")
    sections: list[JobSection] = []
    while not src.done:
        k = len(sections) + 1
        (grip,) = src.ints(1, 10, f"section {k} gripper opening (I10)")
        _check_codes([grip], ["gripper"], path, src.i)
        (n,) = src.ints(1, 10, f"section {k} number of points (I10)")
        if n != 2 and not 5 <= n <= 200:
            raise JobFileError(path, src.i, f"section {k} has {n} points; allowed 2 or 5..200")
        wrist_rows = []
        for _ in range(1 if fast else n - 1):
            wrist_rows.append(src.ints(2, 10, f"section {k} wrist target (2I10)"))
            _check_codes(wrist_rows[-1], ("pitch", "roll"), path, src.i)
        wrist = np.array(wrist_rows, dtype=np.int64)
        coef = np.zeros((n - 1, 3, 6))
        if n == 2:
            for j in range(3):
                coef[0, j, [0, 3, 4, 5]] = src.reals(4, f"section {k} quintic joint {j + 1}")
        else:
            for j in range(3):
                coef[0, j, [0, 3, 4]] = src.reals(3, f"section {k} first segment joint {j + 1}")
            for s in range(1, n - 2):
                for j in range(3):
                    coef[s, j, :4] = src.reals(4, f"section {k} segment {s + 1} joint {j + 1}")
            for j in range(3):
                coef[n - 2, j, :5] = src.reals(5, f"section {k} last segment joint {j + 1}")
        times = np.array([src.reals(1, f"section {k} segment time (ms)")[0] for _ in range(n - 1)])
        section = JobSection(int(grip), wrist, coef, times)
        _check_section(section, k, path, src.i)
        sections.append(section)
        if sum(sec.n_points - 1 for sec in sections) > MAX_JOB_SEGMENTS:
            raise JobFileError(path, src.i, f"more than {MAX_JOB_SEGMENTS} segments in the job")
    if not sections:
        raise JobFileError(path, src.i + 1, "no sections in the job")
    return Job(source, fast, cyclic, start, int(start_grip), sections)
