"""Tests of the ``tasrobot`` front door: every subcommand is there, errors are clean."""

import json
import subprocess
import sys

import pytest

from tasrobot.cli import COMMANDS, build_parser, main


def test_help_lists_every_command():
    text = build_parser().format_help()
    for name in COMMANDS:
        assert name in text


@pytest.mark.parametrize("name", COMMANDS)
def test_each_subcommand_has_help(name, capsys):
    with pytest.raises(SystemExit) as exc:
        main([name, "--help"])
    assert exc.value.code == 0
    assert "usage: tasrobot " + name in capsys.readouterr().out


def test_console_script_runs_and_bad_input_is_a_clean_error():
    exe = [sys.executable, "-m", "tasrobot.cli"]
    ok = subprocess.run([*exe, "--help"], capture_output=True, text=True, check=False)
    assert ok.returncode == 0 and "identify" in ok.stdout
    bad = subprocess.run(
        [*exe, "d2c", "--num", "1", "--den", "1", "-0.5", "--dt", "-1"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert bad.returncode == 2
    assert "Traceback" not in bad.stderr


def test_no_command_prints_help_and_fails(capsys):
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().out


def test_bench_json_reports_the_physical_ratio(capsys):
    code = main(["bench", "--only", "physical", "--json"])
    out = json.loads(capsys.readouterr().out)
    ratio = out["figures"]["physical_twin_cost_ratio"]
    assert ratio > 0.5
    assert out["targets"]["physical_twin_cost_ratio"]["target"] == "<= 1.25"
    assert code == (0 if out["targets"]["physical_twin_cost_ratio"]["met"] else 1)
    args = build_parser().parse_args(["bench", "--only", "nothing"])
    with pytest.raises(ValueError, match="--only"):
        args.func(args)
    assert main(["bench", "--only", "nothing"]) == 2


def test_help_imports_no_library():
    """``tasrobot --help`` loads only the command modules: no numpy, mujoco, control, dask."""
    code = (
        "import sys, tasrobot.cli as c; c.build_parser(); "
        "print(','.join(m for m in ('numpy', 'mujoco', 'control', 'scipy', 'dask', 'twin', "
        "'controllers', 'identification', 'sweep') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
