"""The ``tasrobot`` command: one subcommand per module in :mod:`tasrobot.commands`.

Each command module defines ``HELP`` (its line in ``tasrobot --help``; its docstring is
the command's description), ``add_arguments(parser)`` and ``run(args) -> int``. This
file only wires them: it makes each command's parser and points it at ``run``.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import signal
import sys
import warnings
from collections.abc import Sequence

__all__ = ["COMMANDS", "build_parser", "main"]

#: Subcommand modules, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = (
    "demo",
    "info",
    "step",
    "identify",
    "d2c",
    "structures",
    "frequency",
    "validate",
    "design",
    "calibrate",
    "teach",
    "pendant",
    "compile",
    "replay",
    "sweep",
    "bench",
    "control",
    "fidelity",
)


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the commands' docstrings as written and shows each option's default.

    The default is added as ``(default: X)`` unless the help already states it, the
    option has none (``None``) or it is a plain switch (``False``).
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            "default" in text.lower()
            or default in (None, False, argparse.SUPPRESS)
            or not action.option_strings
        ):
            return text
        if isinstance(default, list | tuple):
            default = " ".join(str(v) for v in default)
        return f"{text} (default: {default})"


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every available subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="tasrobot",
        description=(
            "Tasrobot Twin: a MuJoCo digital twin and identification workbench for "
            "Tasrobot0 (R. H. Y. Lam, 1987). Exit status: 0 done, 2 bad input or a "
            "refused file, 130 interrupted."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"tasrobot.commands.{name}")
        command = sub.add_parser(
            name, help=module.HELP, description=module.__doc__, formatter_class=HelpFormatter
        )
        module.add_arguments(command)
        command.set_defaults(func=module.run)
    return parser


def _error(command: str | None, exc: BaseException) -> int:
    """One line on stderr, exit status 2 (bad input, a refused or unreadable file)."""
    text = str(exc) or type(exc).__name__
    if isinstance(exc, OSError) and exc.filename is not None and str(exc.filename) not in text:
        text = f"{exc.filename}: {text}"
    where = f"tasrobot {command}" if command else "tasrobot"
    print(f"{where}: error: {' '.join(text.split())}", file=sys.stderr)
    return 2


def _refuse_empty(args: argparse.Namespace) -> None:
    """An empty argument (``--out ''``, a blank file name) is bad input, not the folder ``.``."""
    for name, value in vars(args).items():
        if isinstance(value, str | os.PathLike) and str(value).strip() == "":
            raise ValueError(f"{_flag(name)}: the value is empty")


def _flag(name: str) -> str:
    """The option (or positional argument) an ``argparse`` destination came from."""
    return name if name in ("session", "recording", "job") else "--" + name.replace("_", "-")


def _refuse_non_finite(args: argparse.Namespace) -> None:
    """A number option given as ``nan`` or ``inf`` (``float()`` takes both) is bad input."""
    for name, value in vars(args).items():
        values = value if isinstance(value, list | tuple) else (value,)
        for v in values:
            if isinstance(v, float) and not math.isfinite(v):
                raise ValueError(f"{_flag(name)} must be a finite number, got {v!r}")


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings as one line each (``tasrobot: warning: ...``), never a source excerpt."""
    print(f"tasrobot: warning: {' '.join(str(message).split())}", file=file or sys.stderr)


class _Interrupts:
    """Ctrl-C as Python's own handler raises it, remembered: a SIGINT that lands inside a
    C extension's initialisation comes out as ``ImportError: initialization failed``, not
    as ``KeyboardInterrupt``, and is still the user's Ctrl-C (exit 130)."""

    seen = False

    @classmethod
    def handler(cls, signum, frame) -> None:
        cls.seen = True
        raise KeyboardInterrupt


def _interrupted() -> int:
    print("\ntasrobot: interrupted", file=sys.stderr)
    return 130


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script: exit 0 done, 2 bad input, 130 Ctrl-C.

    Bad input (``ValueError``), a file that cannot be read or written (``OSError``: not
    found, a directory, no permission, refused by :mod:`files`) is one line on
    stderr and exit 2; Ctrl-C at any moment, even while the modules load, is exit 130;
    anything else is a bug or a failed simulation: one line and exit 1
    (``TASROBOT_DEBUG=1`` re-raises it with its traceback).
    """
    args = None
    warnings.showwarning = _show_warning
    _Interrupts.seen = False
    if signal.getsignal(signal.SIGINT) in (signal.default_int_handler, _Interrupts.handler):
        signal.signal(signal.SIGINT, _Interrupts.handler)
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return 2
        _refuse_empty(args)
        _refuse_non_finite(args)
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return _interrupted()
    except (ValueError, OSError) as exc:
        if _Interrupts.seen:
            return _interrupted()
        return _error(getattr(args, "command", None), exc)
    except Exception as exc:  # a bug or a failed simulation, not the user's input
        if _Interrupts.seen:
            return _interrupted()
        if os.environ.get("TASROBOT_DEBUG"):
            raise
        command = getattr(args, "command", None)
        where = f"tasrobot {command}" if command else "tasrobot"
        text = " ".join(str(exc).split())
        print(
            f"{where}: internal error: {type(exc).__name__}: {text} "
            "(TASROBOT_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
