"""The identification run's excitation options: ``--excitation prbs|multisine|chirp``,
``--stages N``, ``--prbs-hold K``, ``--band LOW HIGH`` (thesis §4.4's PRBS and beyond it).

Wiring only (the signals are :mod:`identification.input_design`'s):
:func:`add_excitation_arguments` adds the options to a command's parser;
:func:`excitation_from_args` makes the excitation the run plays out of the Lab Master DAC
(at ``--level`` V, one code per ``--clock`` s, ``--samples`` codes), refusing a bad value
in one line that names its option; :func:`spectrum_lines` says what it is and where its
power lies. Without ``--excitation`` the run plays SYSID1's PRBS as §4.7 does.
"""

from __future__ import annotations

import argparse

from identification.excitation_kinds import KINDS

__all__ = ["add_excitation_arguments", "excitation_from_args", "spectrum_lines"]

#: The options that shape an excitation, and the kinds each applies to.
_SHAPING = {"stages": ("prbs",), "prbs_hold": ("prbs",), "band": ("multisine", "chirp")}


#: Which option a refusal of :func:`identification.input_design.design` is about, by a
#: word of its message (the rest are the band's).
_BLAME = (("stages", "--stages"), ("hold", "--prbs-hold"), ("level", "--level"))


def add_excitation_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--excitation``, ``--stages``, ``--prbs-hold`` and ``--band``."""
    g = parser.add_argument_group("excitation (default: SYSID1's PRBS, §4.4)")
    g.add_argument(
        "--excitation",
        choices=KINDS,
        default=None,
        help="the signal the DAC plays at --level V, one code per --clock s",
    )
    g.add_argument(
        "--stages", type=int, default=None, metavar="N", help="PRBS register length, 3..16"
    )
    g.add_argument(
        "--prbs-hold",
        type=int,
        default=None,
        metavar="K",
        help="samples per PRBS clock, 1..1000 (the PRBS clock is K x --clock)",
    )
    g.add_argument(
        "--band",
        type=float,
        nargs=2,
        default=None,
        metavar=("LOW", "HIGH"),
        help="multisine or chirp band, Hz (default 10/(N T) to 0.4/T)",
    )


def excitation_from_args(args, settings):
    """The excitation ``args`` ask for, or None for SYSID1's PRBS.

    Parameters
    ----------
    args
        The parsed options (``excitation``, ``stages``, ``prbs_hold``, ``band``).
    settings
        The run's :class:`identification.experiment.ExperimentSettings` (level, clock,
        samples).

    Returns
    -------
    identification.input_design.Excitation or None
        The codes to play.

    Raises
    ------
    ValueError
        A shaping option without its kind, or a value the signal refuses; the message
        names the option.
    """
    from identification import input_design

    kind = args.excitation
    for name, kinds in _SHAPING.items():
        if getattr(args, name) is not None and kind not in kinds:
            flag = "--" + name.replace("_", "-")
            raise ValueError(f"{flag} needs --excitation {' or '.join(kinds)}")
    if kind is None:
        return None
    stages = 12 if args.stages is None else args.stages
    hold = 1 if args.prbs_hold is None else args.prbs_hold
    band = None if args.band is None else tuple(args.band)
    try:
        return input_design.design(
            kind,
            settings.level_v,
            settings.samples,
            settings.clock_s,
            stages=stages,
            hold=hold,
            band_hz=band,
        )
    except ValueError as exc:
        text = str(exc)
        flag = next((f for word, f in _BLAME if word in text), "--band")
        raise ValueError(f"{flag}: {text} (--excitation {kind})") from None


def spectrum_lines(excitation, dt: float) -> list[str]:
    """What the excitation is and where its power lies, as the command prints it.

    Parameters
    ----------
    excitation
        The :class:`identification.input_design.Excitation`.
    dt
        Sample interval (s).

    Returns
    -------
    list of str
        Its description, and its −3 dB band (Hz) and RMS level (V).
    """
    from identification.input_design import spectrum_summary

    s = spectrum_summary(excitation, dt)
    low, high = s.band_hz
    return [
        f"excitation: {excitation.description}, level {excitation.level_v:g} V",
        f"  spectrum (Welch): within 3 dB of its peak from {low:.3g} to {high:.3g} Hz, "
        f"RMS {s.rms_v:.3g} V",
    ]
