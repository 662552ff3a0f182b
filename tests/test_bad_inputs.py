"""The bad-input corpus (``tests/data/bad/``): each file, the error it must give, nothing changed.

Recordings go to ``compile``, jobs to ``replay``, sessions to ``teach``, identification
records (``.npz``, ``.csv``) to ``identify --from``, MJCF scenes (``.xml``) to
``identify --model``, model files (``.json``) to ``design --plant`` and sweep specs to
``sweep``.

Every file is run through ``tasrobot`` (in process, through :func:`tasrobot.cli.main`):
exit 2, one line on stderr naming the file (and the line, where there is one) with the
expected problem, no traceback, and every file in the working folder byte-identical
afterwards with no file added (no ``.TRM``, job, recording, temporary or lock).
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from tasrobot.cli import main

BAD = Path(__file__).parent / "data" / "bad"

#: file -> (line, the error's text after "FILE, line N: " as a regex; line None = no line);
#: the command that reads it is the one of its kind (:data:`RUNS`).
CORPUS: dict[str, tuple[int | None, str]] = {
    # recordings (compile)
    "letters.DAT": (1, r"record is 15 columns"),
    "shoulder_99999999.DAT": (2, r"shoulder code 99999999 is outside .* -2048\.\.2047"),
    "gripper_99999.DAT": (2, r"gripper code 99999 is outside .* 0\.\.2047"),
    "pitch_300.DAT": (2, r"pitch code 300 is outside .* 0\.\.242"),
    "negative_roll.DAT": (1, r"roll code -1 is outside .* 0\.\.450"),
    "blank_between.DAT": (2, r"blank line between records"),
    "empty.DAT": (1, r"no data sets"),
    "long_line.DAT": (1, r"at most 60"),
    "short_line.DAT": (1, r"six fields need 56 to 60"),
    "binary.DAT": (1, r"not a text file"),
    "utf16.DAT": (1, r"not a text file .*UTF-16"),
    "latin1.DAT": (4, r"not UTF-8 text"),
    "bad_flag.DAT": (1, r"cyclic flag is not a Fortran logical"),
    "one_set.DAT": (None, r"a job needs at least 2 data sets"),
    "all_same.DAT": (None, r"fewer than 2 remain"),
    "overshoot_past_stop.DAT": (
        None,
        r"section 1, body: the planned path reaches -20\d\d\.\d codes, outside .*-2048\.\.2047",
    ),
    "too_many_records.DAT": (199, r"more than 198 records; LEARN and TRIM write"),
    # jobs (replay)
    "start_out_of_range.JOB": (3, r"body code 5000 is outside"),
    "gripper_99999.JOB": (5, r"gripper code 99999 is outside"),
    "wrist_999.JOB": (7, r"pitch code 999 is outside"),
    "inf_coef.JOB": (11, r"not finite: '1E999'"),
    "knot_out_of_range.JOB": (26, r"point 2: body at 99999\.0 codes is outside"),
    "truncated.JOB": (21, r"file ends where"),
    "zero_time.JOB": (26, r"segment time <= 0 ms"),
    "three_points.JOB": (6, r"3 points; allowed 2 or 5\.\.200"),
    "start_grip_2.JOB": (4, r"start gripper state must be 0 or 1"),
    "bad_logical.JOB": (2, r"CYCLIC is not a Fortran logical"),
    "binary.JOB": (1, r"not a text file"),
    "nan_time.JOB": (23, r"is not a number: 'NaN'"),
    "overshoot_between_points.JOB": (
        None,
        r"section 1, body: the planned path reaches -2081\.2 codes, outside",
    ),
    "knot_rounds_past_stop.JOB": (
        11,
        r"body at -2048\.5 codes is outside .*-2048\.\.2047 \(GO rounds it to -2049\)",
    ),
    "long_section.JOB": (11, r"section 1 lasts 1e\+06 s; a section lasts at most 3600 s"),
    # sessions (teach)
    "angle_out_of_range.session": (3, r"body = 170 deg is outside .*-135\.\.135"),
    "pitch_out_of_range.session": (2, r"pitch = 200 deg is outside"),
    "no_esc.session": (4, r"never presses esc"),
    "bad_time.session": (2, r"event time is not a number"),
    "decreasing_time.session": (3, r"must not decrease"),
    "utf16.session": (1, r"not a text file"),
    "unknown_joint.session": (2, r"joint must be one of"),
    "nan_angle.session": (1, r"body must be finite"),
    "esc_after_116_days.session": (5, r"the esc ends 1e\+07 s .* at most 3600 s"),
    "mem_held_1e7_s.session": (2, r"the mem ends 1e\+07 s .* at most 3600 s"),
    # identification records (identify --from)
    "dac_99999.npz": (None, r"input_code 99999 at sample 8 is outside .*-2048\.\.2047"),
    "no_meta.npz": (None, r"field 'meta' is missing"),
    "meta_not_json.npz": (None, r"field 'meta' is not JSON \(line 1, column 2\)"),
    "meta_clock_text.npz": (None, r"meta field 'clock_us' must be int .* got 'abc'"),
    "short_output.npz": (None, r"'input_codes' and 'output_codes' differ in length"),
    "truncated.npz": (None, r"not a tasrobot-identification-record/1 file"),
    "code_2048.csv": (4, r"input_code 2048 at sample 3 is outside .*-2048\.\.2047"),
    "nan_time.csv": (3, r"time_s is not finite: 'nan'"),
    "letters.csv": (3, r"input_code is not a number: 'x'"),
    # sweep specs (sweep)
    "escaped_name.sweep.toml": (None, r"sweep.name must be a plain name .*'x/\.\./"),
    "settings_5.sweep.toml": (None, r"\[settings\] must be a table .*got 5"),
    "low_above_high.sweep.toml": (None, r"axes.friction: low = 2.0 is above high = 1.0"),
    "n_fraction.sweep.toml": (None, r"axes.friction.n must be an integer .*got 1.9"),
    "unknown_random_key.sweep.toml": (None, r"unknown key axes.friction.seed"),
    "samples_16.sweep.toml": (None, r"settings.samples must be in 52\.\.4095, got 16"),
    "runs_overflow.sweep.toml": (None, r"has 10{20} runs .*--max-runs allows 1000"),
    "not_toml.sweep.toml": (1, r"not a TOML file"),
    "random_without_kind.sweep.toml": (
        None,
        r"axes.friction is a table without random = 'uniform' or 'integers'",
    ),
    # more sessions, records and CSVs
    "unknown_event.session": (2, r"event must be one of pose, move, .* got 'dance'"),
    "float_codes.npz": (
        None,
        r"field 'input_codes' must be one column of integer codes, got decimal numbers \(60\)",
    ),
    "object_codes.npz": (None, r"field 'input_codes' holds Python objects"),
    "twin_parameters_partial.npz": (
        None,
        r"meta field 'twin_parameters.resistance_ohm' is missing",
    ),
    "fraction_code.csv": (4, r"input_code is not a whole code: '1.5'"),
    "clock_break.csv": (5, r"time_s 0.3 s breaks the uniform clock"),
    "clock_1e9_s.csv": (None, r"time_s column: its step must be in 0.001..60 s"),
    "semicolons.csv": (1, r"the header must be 'time_s,input_code,output_code'"),
    # model files (design --plant)
    "model_no_joint.json": (None, r"field 'joint' is missing"),
    "model_joint_wrist.json": (None, r"field 'joint' must be one of .*got 'wrist'"),
    "model_k_text.json": (None, r"field 'k' must be a finite number, got 'x'"),
    "model_extra_field.json": (None, r"unknown field 'colour'"),
    "model_num_nan.json": (None, r"field 'continuous.num' has a non-finite value"),
    "model_not_json.json": (1, r"not a model file: not JSON at column 2"),
    # MJCF scenes (identify --model)
    "nan_damping.xml": (4, r"attribute 'damping' is not finite: 'nan'"),
    "bad_attribute.xml": (4, r"element <joint>: bad format in attribute 'damping'"),
    "not_xml.xml": (1, r"not an MJCF model .*: not well-formed XML"),
    "no_arm.xml": (None, r"not a Tasrobot0 model: .*no actuator named 'body'"),
    "missing_include.xml": (2, r"element <include>: Error opening file 'nothere.xml'"),
}


#: The command line that hands a file of each kind (by suffix) to the command that reads
#: it; ``{path}`` is the file, ``{work}`` the working folder.
RUNS: dict[str, tuple[str, ...]] = {
    ".DAT": ("compile", "{path}"),
    ".JOB": ("replay", "{path}", "--cycles", "1", "--rrd", "{work}/r.rrd"),
    ".session": ("teach", "{path}", "--out", "{work}/TAUGHT.DAT"),
    ".npz": ("identify", "--joint", "body", "--from", "{path}", "--record", "{work}/o.npz"),
    ".csv": ("identify", "--joint", "body", "--from", "{path}", "--record", "{work}/o.npz"),
    ".xml": ("identify", "--joint", "body", "--model", "{path}", "--no-validation"),
    ".json": ("design", "--joint", "body", "--plant", "{path}", "--no-twin"),
    ".toml": ("sweep", "{path}", "--out", "{work}/out"),
}


def _argv(path: Path, work: Path) -> list[str]:
    return [word.format(path=path, work=work) for word in RUNS[path.suffix]]


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_every_corpus_file_is_in_the_table() -> None:
    files = {p.name for p in BAD.iterdir() if p.name != "README.md"}
    assert files == set(CORPUS)


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_bad_file_gives_its_error_and_changes_nothing(name, tmp_path, capsys) -> None:
    line, problem = CORPUS[name]
    work = tmp_path / "work"
    work.mkdir()
    path = work / name
    shutil.copyfile(BAD / name, path)
    (work / "KEEP.TXT").write_bytes(b"a file of the user's\n")
    before = _snapshot(work)
    argv = _argv(path, work)
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"tasrobot {argv[0]}: error: ")
    where = f"{path}, line {line}: " if line is not None else f"{path}: "
    assert where in last, last
    assert re.search(problem, last), last
    assert _snapshot(work) == before
