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


def test_each_command_parser_is_made_from_its_module():
    import importlib

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    lines = {a.dest: a.help for a in sub._choices_actions}
    for name in COMMANDS:
        module = importlib.import_module(f"tasrobot.commands.{name}")
        command = sub.choices[name]
        assert command.description == module.__doc__
        assert lines[name] == module.HELP
        assert command.get_default("func") is module.run
    assert sub.choices["pendant"].get_default("realtime") == 1.0  # its own default kept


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
    # a bad input refused before any library loads (d2c's would load python-control first)
    bad = subprocess.run(
        [*exe, "bench", "--only", "nothing"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert bad.returncode == 2 and "tasrobot bench: error: --only" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_no_command_prints_help_and_fails(capsys):
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().out


def test_bench_json_reports_the_physical_ratio(capsys):
    code = main(["bench", "--only", "physical", "--json"])
    out = json.loads(capsys.readouterr().out)
    ratio = out["figures"]["physical_twin_cost_ratio"]
    assert ratio > 0
    assert out["targets"]["physical_twin_cost_ratio"]["target"] == "<= 1.25"
    verdict = out["targets"]["physical_twin_cost_ratio"]["verdict"]
    assert code == (1 if verdict == "missed" else 0)
    assert (
        out["summary"].startswith("targets: ") and "machine.physical.free_cores" in out["figures"]
    )
    args = build_parser().parse_args(["bench", "--only", "nothing"])
    with pytest.raises(ValueError, match="--only"):
        args.func(args)
    assert main(["bench", "--only", "nothing"]) == 2


def test_d2c_integrator_refuses_a_pole_far_from_one(capsys):
    # the unstable pole z = 2 must not become an integrator (it printed 10/s)
    assert main(["d2c", "--num", "1", "--den", "1", "-2", "--dt", "0.1", "--integrator"]) == 2
    err = capsys.readouterr().err
    assert "z = 2" in err and "--integrator-tol" in err
    assert main(["d2c", "--num", "1", "--den", "1", "-0.9", "--dt", "0.1", "--integrator"]) == 2
    capsys.readouterr()
    # a pole within the tolerance of z = 1 is an integrator: 1/(z - 1) at T is (1/T)/s
    code = main(["d2c", "--num", "1", "--den", "1", "-0.999", "--dt", "0.1", "--integrator"])
    assert code == 0 and "+10" in capsys.readouterr().out
    argv = ["d2c", "--num", "1", "--den", "1", "-0.9", "--dt", "0.1", "--integrator"]
    assert main([*argv, "--integrator-tol", "0.2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["den"][-1] == 0.0


@pytest.mark.parametrize(
    ("name", "needles"),
    [
        ("step", ["0.5..60", "default 6", "|V| <= 9.99", "--overwrite"]),
        ("replay", ["1..1000", "default 5", "0..60 s", "--overwrite"]),
        ("compile", ["default K", "--overwrite"]),
        ("d2c", ["(default: 0.02)"]),
        ("identify", ["0 < D <= 1", "(default 1)", "--overwrite"]),
        ("demo", ["--overwrite", "default demo.rrd"]),
        ("teach", ["--overwrite"]),
    ],
)
def test_help_shows_ranges_and_defaults(name, needles, capsys):
    with pytest.raises(SystemExit):
        main([name, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for needle in needles:
        assert needle in text, needle


def test_every_error_is_one_line_and_warnings_too(capsys):
    assert main(["replay", "no/such/BUFFER.JOB"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"tasrobot replay: error: job file {'no/such/BUFFER.JOB'!r} does not exist"]


def test_degenerate_numbers_are_refused_or_printed_not_tracebacks(capsys):
    # below one DAC code the step is zero: it divided by zero
    assert main(["step", "--joint", "body", "--volts", "1e-320"]) == 2
    assert "one DAC code" in capsys.readouterr().err
    # P0 = 1e-320: RLS never moves, its fit is NaN; the table printed None with :.2f
    assert main(["identify", "--joint", "body", "--samples", "200", "--p0", "1e-320"]) == 0
    out = capsys.readouterr().out
    assert "RLS before refinement" in out


def test_an_internal_error_is_one_line_and_exit_1(monkeypatch, capsys):
    from tasrobot.commands import d2c

    def broken(_args):
        raise TypeError("a bug")

    monkeypatch.setattr(d2c, "run", broken)
    argv = ["d2c", "--num", "1", "--den", "1", "-1", "--dt", "0.1"]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.strip() == (
        "tasrobot d2c: internal error: TypeError: a bug (TASROBOT_DEBUG=1 shows the traceback)"
    )
    monkeypatch.setenv("TASROBOT_DEBUG", "1")
    with pytest.raises(TypeError):
        main(argv)


def test_help_imports_no_library():
    """``tasrobot --help`` loads only the command modules and the excitations' names (a
    module that imports nothing): no numpy, mujoco, control, dask, no other library."""
    code = (
        "import sys, tasrobot.cli as c; c.build_parser(); "
        "print(','.join(sorted(m for m in sys.modules if m.split('.')[0] in ('numpy', 'mujoco', "
        "'control', 'scipy', 'dask', 'twin', 'controllers', 'identification', 'sweep'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "identification,identification.excitation_kinds"


def _parser_whose_command_does(func):
    import argparse

    parser = argparse.ArgumentParser(prog="tasrobot")
    parser.set_defaults(func=func, command="step")
    return parser


def _ctrl_c_inside_an_extensions_init(args):
    """What a SIGINT during a C extension's initialisation gives: Python's handler raises
    KeyboardInterrupt inside the init, which reports it as an ImportError."""
    import os
    import signal
    import time

    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(5)
    except KeyboardInterrupt:
        raise ImportError("initialization failed") from None
    return 0


@pytest.fixture
def python_sigint():
    """Python's own SIGINT handler for the test, the one a console script starts with (a
    library an earlier test of the worker loaded may have left another), then the old."""
    import signal

    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_ctrl_c_turned_into_an_import_error_is_still_exit_130(monkeypatch, capsys, python_sigint):
    import tasrobot.cli as cli

    monkeypatch.setattr(
        cli, "build_parser", lambda: _parser_whose_command_does(_ctrl_c_inside_an_extensions_init)
    )
    assert main([]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "internal error" not in err


def test_an_import_error_without_ctrl_c_is_an_internal_error(monkeypatch, capsys):
    import tasrobot.cli as cli

    def broken(args):
        raise ImportError("initialization failed")

    monkeypatch.setattr(cli, "build_parser", lambda: _parser_whose_command_does(broken))
    assert main([]) == 1
    assert "internal error: ImportError" in capsys.readouterr().err
