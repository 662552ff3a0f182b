"""The audit of every command's options: each bad value, refused before the work starts.

A table of (argv, the refusal's text) run in process through :func:`tasrobot.cli.main`:
exit 2, one ``tasrobot CMD: error:`` line that names the option as the user typed it
(``--duration``, not the library's ``duration_s``), no traceback, no file written. The
values are what ``float()`` and ``int()`` take but the twin cannot use: NaN, infinity,
zero, negatives, values past a session's length or a factor that would never end.
The files' side of the audit (every reader, its file and field) is the corpus of
``tests/data/bad/`` (``tests/test_bad_inputs.py``).
"""

from __future__ import annotations

import os
import re
import time

import pytest

from tasrobot.cli import main

SPEC = '[sweep]\nname = "a"\nexperiment = "step"\n[axes]\nvolts = [1.0, 2.0]\n'

#: argv -> the refusal's text (a regex on the line after "tasrobot CMD: error: ")
AUDIT: list[tuple[list[str], str]] = [
    (["step", "--joint", "body", "--volts", "nan"], r"^--volts must be a finite number, got nan"),
    (["step", "--joint", "body", "--gain", "inf"], r"^--gain must be a finite number, got inf"),
    (["step", "--joint", "body", "--lag", "1", "nan"], r"^--lag must be a finite number"),
    (["step", "--joint", "body", "--duration=-inf"], r"^--duration must be a finite number"),
    (["identify", "--joint", "body", "--window", "nan"], r"^--window must be a finite number"),
    (["identify", "--joint", "body", "--window", "0"], r"^--window must be in 0 < D <= 1, got 0"),
    (["identify", "--joint", "body", "--window", "1.5"], r"^--window must be in 0 < D <= 1"),
    (["identify", "--joint", "body", "--p0", "0"], r"^--p0 must be > 0, got 0"),
    (["identify", "--joint", "body", "--p0", "-1"], r"^--p0 must be > 0, got -1"),
    (["identify", "--joint", "body", "--level", "11"], r"^--level must satisfy 0 < level_v <= 10"),
    (["identify", "--joint", "body", "--clock", "0"], r"^--clock must be in 0.001..60 s, got 0"),
    (["identify", "--joint", "body", "--samples", "0"], r"^--samples must be an integer in 1"),
    (["identify", "--joint", "body", "--limit", "0"], r"^--limit must be in 1..2047"),
    (
        ["identify", "--joint", "body", "--validation-rotation", "-1", "--from", "x.npz"],
        r"^--validation-rotation must be in 0..4094, got -1",
    ),
    (["identify", "--joint", "body", "--samples", "abc"], r"--samples: invalid int value"),
    (["d2c", "--num", "nan", "--den", "1", "-0.5", "--dt", "0.1"], r"^--num must be a finite"),
    (["design", "--joint", "body", "--lag", "inf", "1", "--no-twin"], r"^--lag must be a finite"),
    (["design", "--joint", "body", "--gain", "0", "--no-twin"], r"^--gain must be a finite num"),
    (["design", "--joint", "body", "--lag", "-1", "1", "--no-twin"], r"^--lag T1, T2 must be >= 0"),
    (["design", "--joint", "body", "--target-pm", "95", "--no-twin"], r"^--target-pm must be in"),
    (["replay", "NONE.JOB", "--dwell", "inf"], r"^--dwell must be a finite number"),
    (["control", "step", "--start", "inf"], r"^--start must be a finite number"),
    (["control", "step", "--duration", "1e7"], r"^--duration must be in 0..3600 s"),
    (["control", "step", "--duration", "0"], r"^--duration must be in 0..3600 s"),
    (["control", "step", "--period", "2"], r"^--period must be in 0.0001..1 s, got 2"),
    (["control", "compare", "--period", "0"], r"^--period must be in 0.0001..1 s, got 0"),
    (["control", "step", "--kp", "nan"], r"^--kp must be a finite number"),
    (["control", "step", "--volts", "0"], r"^--volts must be a non-zero step"),
    (["teach", "NONE.session", "--out", "X.DAT", "--realtime", "1e-9"], r"^--realtime FACTOR"),
    (["sweep", "NONE.toml", "--max-runs", "0"], r"^--max-runs must be in 1..100000, got 0"),
    (["design", "--joint", "body", "--plant", ".", "--no-twin"], r"^--plant must be 'thesis'"),
    (
        ["design", "--joint", "body", "--plant", "S.toml", "--rrd", "S.toml", "--overwrite"],
        r"^--rrd recording 'S.toml' is the file being read",
    ),
    (["sweep", "S.toml", "--scheduler", "nonsense"], r"^--scheduler 'nonsense' is not a Dask"),
]


@pytest.mark.parametrize("argv, problem", AUDIT, ids=[" ".join(a) for a, _ in AUDIT])
def test_a_bad_option_is_one_line_naming_it_before_any_work(argv, problem, tmp_path, capsys):
    os.chdir(tmp_path)
    if "S.toml" in argv:  # a good spec: the option alone is bad
        (tmp_path / "S.toml").write_text(SPEC)
    start = time.process_time()
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own refusal (a value that is not a number)
        code = exc.code
    spent = time.process_time() - start
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    head = f"tasrobot {argv[0]}: error: "
    assert last.startswith(head), last
    assert re.search(problem, last[len(head) :]), last
    assert sorted(p.name for p in tmp_path.iterdir()) == (["S.toml"] if "S.toml" in argv else [])
    assert spent < 10.0, f"{spent:.1f} CPU-s: the value was refused after work had started"


def test_a_good_value_of_the_same_options_is_not_refused_by_the_finite_check() -> None:
    """The check fires on NaN and infinity only: every option's default passes it."""
    import argparse

    from tasrobot.cli import _refuse_non_finite, build_parser

    for name in ("step", "identify", "design", "replay", "control", "teach", "d2c"):
        argv = {
            "step": ["step", "--joint", "body"],
            "identify": ["identify", "--joint", "body"],
            "design": ["design", "--joint", "body", "--lag", "0.1", "0.5"],
            "replay": ["replay", "A.JOB", "--dwell", "1e3"],
            "control": ["control", "step", "--kp", "1e300"],
            "teach": ["teach", "A.session", "--out", "A.DAT", "--realtime", "1"],
            "d2c": ["d2c", "--num", "1", "--den", "1", "-0.5", "--dt", "0.1"],
        }[name]
        args = build_parser().parse_args(argv)
        assert isinstance(args, argparse.Namespace)
        _refuse_non_finite(args)  # raises nothing


def test_the_slowest_real_time_factor_is_taken_and_one_below_it_refused() -> None:
    from argparse import Namespace

    from tasrobot.live_options import MIN_REALTIME, LiveRun

    assert LiveRun(Namespace(realtime=MIN_REALTIME, live=False, connect=None), None).factor == (
        MIN_REALTIME
    )
    with pytest.raises(ValueError, match="--realtime FACTOR must be at least 0.01"):
        LiveRun(Namespace(realtime=MIN_REALTIME * 0.99, live=False, connect=None), None)


def test_validate_names_both_files_when_their_sample_intervals_differ(tmp_path, capsys) -> None:
    import json
    from pathlib import Path

    bad = Path(__file__).parent / "data" / "bad"
    model = json.loads((bad / "model_extra_field.json").read_text())
    del model["colour"]
    model["dt_s"] = 0.1
    (tmp_path / "M.json").write_text(json.dumps(model))
    (tmp_path / "R.csv").write_text("time_s,input_code,output_code\n0,1,0\n0.05,-1,1\n0.1,1,2\n")
    code = main(["validate", str(tmp_path / "M.json"), "--from", str(tmp_path / "R.csv")])
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert code == 2
    assert f"{tmp_path / 'R.csv'}: sampled every 0.05 s, the model {tmp_path / 'M.json'}" in last
    assert "field 'dt_s' every 0.1 s" in last
