"""The options the commands share, declared once: ``--json``, ``--overwrite``, the DC
joint, the amplifier gain, the lag network, a LEARN recording's ``--out``, a saved
record's ``--from`` and its ``--validation-record`` (with the joint and its plant: the
records an identifying command reads), and the range check of a numeric option.

Not a command (:data:`tasrobot.cli.COMMANDS` does not list it): the command modules
import it so that an option meaning the same in two commands is spelled and refused the
same way in both.
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator
from pathlib import Path

from thesis import DC_JOINTS

__all__ = [
    "REFUSAL_WORDS",
    "add_dc_joint",
    "add_from",
    "add_gain",
    "add_model",
    "add_joint_records",
    "add_json",
    "add_lag",
    "add_overwrite",
    "add_recording_out",
    "add_validation_record",
    "check_range",
    "check_validation_record",
    "named_as_options",
]


def add_json(parser: argparse.ArgumentParser, help: str = "print one JSON object") -> None:
    """Add ``--json``: the result as one JSON object on stdout instead of the text.

    Parameters
    ----------
    parser
        The command's parser.
    help
        The option's help.
    """
    parser.add_argument("--json", action="store_true", help=help)


def add_overwrite(parser: argparse.ArgumentParser, what: str) -> None:
    """Add ``--overwrite``: without it the command refuses to replace an existing file.

    Parameters
    ----------
    parser
        The command's parser.
    what
        The files it lets the command replace, as the help names them.
    """
    parser.add_argument("--overwrite", action="store_true", help=f"replace an existing {what}")


def add_dc_joint(parser: argparse.ArgumentParser) -> None:
    """Add the required ``--joint``: one DC joint by name (body, shoulder or elbow).

    Parameters
    ----------
    parser
        The command's parser.
    """
    parser.add_argument("--joint", required=True, choices=DC_JOINTS)


def add_model(parser: argparse.ArgumentParser, help: str = "MJCF scene of the plant") -> None:
    """Add ``--model PATH``: the MJCF scene of the plant (default the project's model).

    Parameters
    ----------
    parser, help
        As `add_json`'s.
    """
    parser.add_argument("--model", type=Path, default=None, metavar="PATH", help=help)


def add_from(parser: argparse.ArgumentParser, help: str, *, required: bool = False) -> None:
    """Add ``--from FILE`` (``args.from_file``): a saved record (``.npz`` or CSV) to read.

    Parameters
    ----------
    parser
        The command's parser.
    help
        What the record is for, as the help says it.
    required
        Whether the command needs it.
    """
    parser.add_argument(
        "--from",
        dest="from_file",
        type=Path,
        default=None,
        required=required,
        metavar="FILE",
        help=help,
    )


def add_validation_record(parser: argparse.ArgumentParser, help: str) -> None:
    """Add ``--validation-record FILE``: with ``--from``, a second saved record of the joint
    to validate on (`check_validation_record` refuses it alone).

    Parameters
    ----------
    parser, help
        As `add_from`'s.
    """
    parser.add_argument("--validation-record", type=Path, default=None, metavar="FILE", help=help)


def add_joint_records(
    parser: argparse.ArgumentParser,
    *,
    from_help: str,
    validation_help: str,
    model_help: str = "MJCF scene of the plant",
) -> None:
    """Add a DC joint and where its records come from: ``--joint``, ``--model`` (the plant
    a twin run uses), ``--from`` (a saved record instead) and ``--validation-record`` (a
    second saved record, with ``--from``).

    Parameters
    ----------
    parser
        The command's parser.
    from_help, validation_help, model_help
        The help of ``--from``, ``--validation-record`` and ``--model``.
    """
    add_dc_joint(parser)
    add_model(parser, model_help)
    add_from(parser, from_help)
    add_validation_record(parser, validation_help)


def check_validation_record(args: argparse.Namespace) -> None:
    """Refuse ``--validation-record`` without ``--from`` (a twin run makes its own).

    Parameters
    ----------
    args
        The parsed options of a command with `add_from` and `add_validation_record`.

    Raises
    ------
    ValueError
        ``"--validation-record needs --from"``: the CLI prints it and exits 2.
    """
    if args.validation_record is not None and args.from_file is None:
        raise ValueError("--validation-record needs --from")


def add_gain(parser: argparse.ArgumentParser) -> None:
    """Add ``--gain A``: the amplifier gain of the loop, default the thesis's (Table 5.5-1).

    Parameters
    ----------
    parser
        The command's parser.
    """
    parser.add_argument(
        "--gain",
        type=float,
        default=None,
        metavar="A",
        help="amplifier gain A, > 0 (default: the thesis's, Table 5.5-1)",
    )


def add_lag(parser, help: str) -> None:
    """Add ``--lag T1 T2``: the lag network (T1 s + 1)/(T2 s + 1) of the loop, s, default
    the thesis's (Table 5.5-4) when not given.

    Parameters
    ----------
    parser
        The command's parser, or one of its groups.
    help
        The option's help.
    """
    parser.add_argument("--lag", type=float, nargs=2, default=None, metavar=("T1", "T2"), help=help)


def add_recording_out(parser: argparse.ArgumentParser, replaces: str) -> None:
    """Add the required ``--out`` of a LEARN recording (XXX.DAT) and its ``--overwrite``.

    Parameters
    ----------
    parser, replaces
        As `add_overwrite`'s ``parser`` and ``what``.
    """
    parser.add_argument("--out", required=True, help="recording to write (XXX.DAT)")
    add_overwrite(parser, replaces)


def check_range(flag: str, value: float, lo: float, hi: float, unit: str = "") -> None:
    """Refuse an option's value outside ``lo..hi`` (bounds included) in one line.

    Parameters
    ----------
    flag
        The option as typed (``--rounds``).
    value
        Its value.
    lo, hi
        The smallest and largest value it takes.
    unit
        The unit the message names after the range (``" s"``), or none.

    Raises
    ------
    ValueError
        ``"--rounds must be in 0..5, got 7"``: the CLI prints it and exits 2.
    """
    if not lo <= value <= hi:
        raise ValueError(f"{flag} must be in {lo}..{hi}{unit}, got {value}")


#: The library's words that open a refusal (``"duration_s must be in ..."``), and the
#: option that sets the value in every command that has it.
REFUSAL_WORDS = {
    "duration_s": "--duration", "volts": "--volts", "gain": "--gain",
    "lag zero time constant T1": "--lag T1", "lag pole time constant T2": "--lag T2",
    "lag T1, T2": "--lag T1, T2", "real-time factor": "--realtime FACTOR",
    "target_pm_deg": "--target-pm", "plant": "--plant", "period_s": "--period",
    "level_v": "--level", "clock_s": "--clock", "samples": "--samples",
    "output_limit_code": "--limit",
}  # fmt: skip


@contextlib.contextmanager
def named_as_options(args: argparse.Namespace) -> Iterator[None]:
    """Bad values the library refuses by its parameter's name, refused by the option's.

    Parameters
    ----------
    args
        The command's parsed options: a word of `REFUSAL_WORDS` is renamed only where
        the command has its option.

    Raises
    ------
    ValueError
        ``"duration_s must be in 0.5..60 s, got 0.1"`` as ``"--duration must be in
        0.5..60 s, got 0.1"``; any other ``ValueError`` unchanged.
    """
    try:
        yield
    except ValueError as exc:
        text = str(exc)
        for name, flag in REFUSAL_WORDS.items():
            dest = flag.split()[0].removeprefix("--").replace("-", "_")
            if text.startswith(name + " ") and hasattr(args, dest):
                raise ValueError(flag + text[len(name) :]) from None
        raise
