"""The options the commands share (tasrobot/commands/options.py)."""

from __future__ import annotations

import argparse

import pytest

from tasrobot.commands.options import (
    REFUSAL_WORDS,
    add_dc_joint,
    add_gain,
    add_joint_records,
    add_json,
    add_lag,
    add_overwrite,
    add_recording_out,
    check_range,
    check_validation_record,
    named_as_options,
)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tasrobot demo")
    add_dc_joint(p)
    add_overwrite(p, "--rrd file")
    add_json(p)
    return p


def test_the_shared_options_parse_as_each_command_declared_them() -> None:
    p = _parser()
    args = p.parse_args(["--joint", "elbow", "--json"])
    assert (args.joint, args.json, args.overwrite) == ("elbow", True, False)
    assert "replace an existing --rrd file" in p.format_help()
    with pytest.raises(SystemExit):
        p.parse_args(["--joint", "pitch"])  # a stepper joint is no DC joint
    with pytest.raises(SystemExit):
        p.parse_args([])  # --joint is required


def test_the_gain_and_a_recording_out() -> None:
    p = argparse.ArgumentParser()
    add_gain(p)
    add_recording_out(p, "recording")
    args = p.parse_args(["--out", "PICK.DAT", "--gain", "2.5"])
    assert (args.out, args.gain, args.overwrite) == ("PICK.DAT", 2.5, False)
    assert p.parse_args(["--out", "A.DAT", "--overwrite"]).gain is None  # the thesis's
    with pytest.raises(SystemExit):
        p.parse_args(["--gain", "2"])  # --out is required


def test_the_lag_network_is_two_times_or_the_thesis_s() -> None:
    p = argparse.ArgumentParser()
    add_lag(p.add_mutually_exclusive_group(), help="lag network, s")
    assert p.parse_args(["--lag", "0.5", "0.05"]).lag == [0.5, 0.05]
    assert p.parse_args([]).lag is None  # the thesis's
    assert "--lag T1 T2" in p.format_help()
    with pytest.raises(SystemExit):
        p.parse_args(["--lag", "0.5"])  # both time constants or none


def test_a_validation_record_needs_a_saved_record_to_go_with() -> None:
    p = argparse.ArgumentParser()
    add_joint_records(
        p, from_help="the estimation record", validation_help="with --from: the validation record"
    )
    text = " ".join(p.format_help().split())
    assert "--from FILE the estimation record" in text
    assert "--validation-record FILE with --from: the validation record" in text
    assert "--model PATH MJCF scene of the plant" in text
    for argv in ([], ["--from", "a.npz"], ["--from", "a.npz", "--validation-record", "b.npz"]):
        args = p.parse_args(["--joint", "body", *argv])
        check_validation_record(args)  # accepted: no error
        assert args.model is None and args.joint == "body"
    alone = p.parse_args(["--joint", "body", "--validation-record", "b.npz"])
    assert str(alone.validation_record) == "b.npz"
    with pytest.raises(ValueError, match="^--validation-record needs --from$"):
        check_validation_record(alone)


@pytest.mark.parametrize("value", [0, 5, 2.5])
def test_check_range_accepts_the_bounds_and_between(value) -> None:
    check_range("--rounds", value, 0, 5)


@pytest.mark.parametrize(
    ("value", "unit", "message"),
    [
        (-1, "", "--rounds must be in 0..5, got -1"),
        (6, "", "--rounds must be in 0..5, got 6"),
        (60.5, " s", "--rounds must be in 0..5 s, got 60.5"),
    ],
)
def test_check_range_refuses_outside_in_one_line(value, unit, message) -> None:
    with pytest.raises(ValueError) as err:
        check_range("--rounds", value, 0, 5, unit=unit)
    assert str(err.value) == message


def test_a_refusal_is_named_by_the_option_where_the_command_has_it() -> None:
    with pytest.raises(ValueError, match=r"^--duration must be in 0.5..60 s, got 0.1$"):
        with named_as_options(argparse.Namespace(duration=0.1)):
            raise ValueError("duration_s must be in 0.5..60 s, got 0.1")
    with pytest.raises(ValueError, match=r"^--lag T2 must be > 0$"):
        with named_as_options(argparse.Namespace(lag=None)):
            raise ValueError("lag pole time constant T2 must be > 0")
    # a command without the option keeps the library's word; another refusal is unchanged
    with pytest.raises(ValueError, match=r"^duration_s must be in 0.5..60 s, got 0.1$"):
        with named_as_options(argparse.Namespace(period=0.005)):
            raise ValueError("duration_s must be in 0.5..60 s, got 0.1")
    with pytest.raises(ValueError, match=r"^the gains are too high$"):
        with named_as_options(argparse.Namespace(gain=2.0)):
            raise ValueError("the gains are too high")


def test_every_refusal_word_names_an_option_a_command_has() -> None:
    from tasrobot.cli import build_parser

    flags = set()
    for action in build_parser()._subparsers._group_actions:
        for sub in action.choices.values():
            flags |= {s for a in sub._actions for s in a.option_strings}
            for subsub in (a for a in sub._actions if isinstance(a, argparse._SubParsersAction)):
                for p in subsub.choices.values():
                    flags |= {s for a in p._actions for s in a.option_strings}
    assert {f.split()[0] for f in REFUSAL_WORDS.values()} <= flags
