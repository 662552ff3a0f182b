"""Excitations beside SYSID1's PRBS (§4.4): PRBS of any register length, clock and level,
multisines and chirps, as Lab Master DAC codes, with their spectra (MATLAB's ``idinput``).

Every excitation is a sequence of DAC codes, one per sample interval, that
:func:`identification.experiment.run_experiment` plays out of the Lab Master's DAC as
SYSID2 plays the PRBS (``excitation=``). Levels are volts at the DAC, converted with
SYSID1's rounding for the PRBS (``NINT(2047·V/10)``, ``NINT(−2048·V/10)``,
:func:`identification.prbs.prbs_levels`) and the DAC's own for the others.

* :func:`prbs` — a maximal-length sequence of an ``n``-stage Fibonacci shift register
  (``n`` = 3..16; the feedback taps of :data:`MAXIMAL_TAPS`, SYSID1's for ``n = 12``, so
  ``prbs(V, N)`` is SYSID1's sequence), each bit held for ``hold`` samples (a PRBS clock
  ``hold`` times the sample interval moves its power to lower frequencies).
* :func:`multisine` — a sum of equal-amplitude sines on the DFT lines of the record in a
  band, Schroeder's phases (Schroeder, IEEE Trans. Inf. Theory 16, 1970) for a low crest
  factor, scaled to peak at the level.
* :func:`sine` — one sine (a stepped-sine point).
* :func:`chirp` — a swept sine from ``f0`` to ``f1`` (``scipy.signal.chirp``).
* :func:`spectrum` — the excitation's power spectral density (Welch);
  :func:`spectrum_summary` — its band (where the density is within 3 dB of its peak) and
  RMS level, what ``tasrobot identify --excitation`` prints.
* :func:`design` — one excitation by kind (:data:`KINDS`), the entry point of the CLI.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from identification import prbs as sysid1
from identification.excitation_kinds import KINDS
from records import Record
from twin.labmaster import CODES_PER_VOLT, volts_to_adc_code

__all__ = [
    "KINDS",
    "MAXIMAL_TAPS",
    "Excitation",
    "ExcitationSpectrum",
    "chirp",
    "design",
    "multisine",
    "prbs",
    "sine",
    "spectrum",
    "spectrum_summary",
]

#: Feedback taps (1-based stages, exclusive-or into stage 1) of maximal-length registers,
#: from Xilinx XAPP052's table (12 stages are SYSID1's own, below).
_XAPP052_TAPS: dict[int, tuple[int, ...]] = {
    3: (2, 3), 4: (3, 4), 5: (3, 5), 6: (5, 6), 7: (6, 7), 8: (4, 5, 6, 8), 9: (5, 9),
    10: (7, 10), 11: (9, 11), 13: (1, 3, 4, 13), 14: (1, 3, 5, 14), 15: (14, 15),
    16: (4, 13, 15, 16),
}  # fmt: skip
#: The taps of every register length :func:`prbs` makes; 12 is SYSID1's (§4.4).
MAXIMAL_TAPS: dict[int, tuple[int, ...]] = dict(
    sorted({**_XAPP052_TAPS, sysid1.STAGES: sysid1.FEEDBACK_TAPS}.items())
)


@dataclass(frozen=True)
class Excitation(Record):
    """One excitation: DAC codes per sample, what made them, and the level (V)."""

    kind: str
    codes: np.ndarray
    level_v: float
    description: str

    json_omit = ("codes",)


def _check_level(level_v: float) -> float:
    level = float(level_v)
    if not (np.isfinite(level) and 0.0 < level <= 10.0):
        raise ValueError(f"the level must satisfy 0 < V <= 10 V, got {level_v!r}")
    return level


def _check_samples(samples: int) -> int:
    if isinstance(samples, bool) or int(samples) != samples or not 1 <= samples <= 65535:
        raise ValueError(f"samples must be an integer in 1..65535, got {samples!r}")
    return int(samples)


def _volts_to_codes(volts: np.ndarray) -> np.ndarray:
    """The DAC's codes of ``volts`` (12-bit bipolar, nearest code, clipped)."""
    return np.array([volts_to_adc_code(float(v)) for v in volts], dtype=np.int64)


def _register_bits(stages: int, length: int) -> np.ndarray:
    """The last stage's output of the all-ones register, ``length`` clocks."""
    taps = [t - 1 for t in MAXIMAL_TAPS[stages]]
    bits = [True] * stages
    out = np.empty(length, dtype=bool)
    for k in range(length):
        out[k] = bits[-1]
        feedback = False
        for t in taps:
            feedback ^= bits[t]
        bits = [feedback, *bits[:-1]]
    return out


def prbs(level_v: float, samples: int, *, stages: int = 12, hold: int = 1) -> Excitation:
    """A maximal-length PRBS of ``stages`` stages, each bit held ``hold`` samples.

    Parameters
    ----------
    level_v
        Level V (the sequence is ±V at the DAC), 0 < V ≤ 10.
    samples
        Codes to make (the sequence repeats with period ``hold·(2**stages − 1)``).
    stages
        Register length, a key of :data:`MAXIMAL_TAPS`.
    hold
        Samples per PRBS clock (≥ 1).

    Returns
    -------
    Excitation
        The codes; ``stages=12, hold=1`` is SYSID1's sequence.
    """
    level = _check_level(level_v)
    samples = _check_samples(samples)
    if stages not in MAXIMAL_TAPS:
        raise ValueError(f"stages must be one of {sorted(MAXIMAL_TAPS)}, got {stages!r}")
    if isinstance(hold, bool) or int(hold) != hold or not 1 <= hold <= 1000:
        raise ValueError(f"hold must be an integer in 1..1000, got {hold!r}")
    bits = np.repeat(_register_bits(stages, -(-samples // hold)), hold)[:samples]
    high, low = sysid1.prbs_levels(level)
    text = f"PRBS, {stages} stages, period {2**stages - 1} clocks, clock {hold} samples"
    return Excitation("prbs", np.where(bits, high, low).astype(np.int64), level, text)


def multisine(
    level_v: float, samples: int, dt: float, f_low_hz: float, f_high_hz: float
) -> Excitation:
    """A Schroeder-phased multisine on the record's DFT lines in ``[f_low, f_high]``.

    Parameters
    ----------
    level_v
        Peak level (V), 0 < V ≤ 10.
    samples
        Codes to make (the record is one period of the multisine).
    dt
        Sample interval (s).
    f_low_hz, f_high_hz
        The band (Hz), ``0 < f_low ≤ f_high < 1/(2·dt)``; at least one DFT line
        ``k/(samples·dt)`` must lie in it.

    Returns
    -------
    Excitation
        The codes, peak ``level_v``.
    """
    level = _check_level(level_v)
    samples = _check_samples(samples)
    if not (0 < f_low_hz <= f_high_hz < 0.5 / dt):
        raise ValueError(f"need 0 < f_low <= f_high < {0.5 / dt:g} Hz (Nyquist)")
    lines = np.arange(1, samples // 2 + 1)
    lines = lines[(lines / (samples * dt) >= f_low_hz) & (lines / (samples * dt) <= f_high_hz)]
    if lines.size == 0:
        raise ValueError("no DFT line of the record lies in the band: widen it or lengthen it")
    k = np.arange(lines.size)
    phases = -np.pi * k * (k + 1) / lines.size  # Schroeder
    t = np.arange(samples) * dt
    f = lines / (samples * dt)
    u = np.sum(np.cos(2 * np.pi * f[:, None] * t[None, :] + phases[:, None]), axis=0)
    text = f"multisine, {lines.size} lines from {f[0]:.4g} to {f[-1]:.4g} Hz"
    return Excitation("multisine", _volts_to_codes(level * u / np.max(np.abs(u))), level, text)


def chirp(level_v: float, samples: int, dt: float, f0_hz: float, f1_hz: float) -> Excitation:
    """A logarithmic swept sine from ``f0`` to ``f1`` over the record, starting at zero.

    Parameters
    ----------
    level_v
        Amplitude (V), 0 < V ≤ 10.
    samples
        Codes to make.
    dt
        Sample interval (s).
    f0_hz, f1_hz
        Start and end frequencies (Hz), both in ``(0, 1/(2·dt))``.

    Returns
    -------
    Excitation
        The codes.
    """
    level = _check_level(level_v)
    samples = _check_samples(samples)
    nyquist = 0.5 / dt
    if not (0 < f0_hz < nyquist and 0 < f1_hz < nyquist):
        raise ValueError(f"both frequencies must lie in (0, {nyquist:g}) Hz (Nyquist)")
    t = np.arange(samples) * dt
    t1 = t[-1] if samples > 1 else dt
    u = scipy.signal.chirp(t, f0_hz, t1, f1_hz, method="logarithmic", phi=-90.0)  # from 0
    text = f"logarithmic chirp from {f0_hz:g} to {f1_hz:g} Hz"
    return Excitation("chirp", _volts_to_codes(level * u), level, text)


def sine(level_v: float, samples: int, dt: float, frequency_hz: float) -> Excitation:
    """One sine of amplitude ``level_v`` at ``frequency_hz`` (a stepped-sine point):
    :func:`chirp` from ``frequency_hz`` to itself, starting at zero."""
    exc = chirp(level_v, samples, dt, frequency_hz, frequency_hz)
    return Excitation("sine", exc.codes, exc.level_v, f"sine at {frequency_hz:g} Hz")


def spectrum(excitation: Excitation, dt: float, *, segment: int = 256):
    """The excitation's power spectral density in V²/Hz (Welch, Hann windows).

    Parameters
    ----------
    excitation
        The excitation.
    dt
        Sample interval (s).
    segment
        Samples per Welch segment (at most the record's length).

    Returns
    -------
    tuple[numpy.ndarray, numpy.ndarray]
        Frequencies (Hz) and the one-sided PSD (V²/Hz).
    """
    volts = excitation.codes / CODES_PER_VOLT
    nperseg = min(int(segment), volts.size)
    return scipy.signal.welch(volts, fs=1.0 / dt, nperseg=nperseg, detrend=False)


@dataclass(frozen=True)
class ExcitationSpectrum(Record):
    """An excitation's Welch density and the band holding its power."""

    frequency_hz: list[float]
    psd_v2_per_hz: list[float]
    band_hz: tuple[float, float]
    rms_v: float

    json_omit = ("frequency_hz", "psd_v2_per_hz")


def spectrum_summary(excitation: Excitation, dt: float, *, segment: int = 256):
    """The excitation's spectrum (:func:`spectrum`), its −3 dB band and RMS level.

    Parameters
    ----------
    excitation, dt, segment
        As :func:`spectrum` (the sample interval in s).

    Returns
    -------
    ExcitationSpectrum
        Frequencies (Hz), density (V²/Hz), the lowest and highest line (Hz) within 3 dB
        of the peak density (DC left out), and the RMS of the DAC's volts (V).
    """
    f, psd = spectrum(excitation, dt, segment=segment)
    body = psd[1:] if psd.size > 1 else psd
    lines = f[1:] if f.size > 1 else f
    held = lines[body >= 0.5 * np.max(body)]
    rms = float(np.sqrt(np.mean((excitation.codes / CODES_PER_VOLT) ** 2)))
    return ExcitationSpectrum(f.tolist(), psd.tolist(), (float(held.min()), float(held.max())), rms)


def design(
    kind: str,
    level_v: float,
    samples: int,
    dt: float,
    *,
    stages: int = 12,
    hold: int = 1,
    band_hz: tuple[float, float] | None = None,
) -> Excitation:
    """One excitation of ``kind`` (MATLAB's ``idinput``: ``"prbs"``, ``"sine"``-sum, chirp).

    Parameters
    ----------
    kind
        One of :data:`KINDS`.
    level_v
        Level (V): the PRBS's ±V, the multisine's peak, the chirp's amplitude.
    samples
        Codes to make (one per sample interval).
    dt
        Sample interval (s).
    stages, hold
        The PRBS's register length and samples per PRBS clock (:func:`prbs`).
    band_hz
        ``(low, high)`` (Hz) of a multisine or chirp; default from ten lines of the
        record, ``10/(samples·dt)``, to 0.4/dt (the PRBS's band of a one-sample clock).

    Returns
    -------
    Excitation
        The codes.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown excitation {kind!r}; choose one of {KINDS}")
    if kind == "prbs":
        return prbs(level_v, samples, stages=stages, hold=hold)
    low, high = band_hz if band_hz is not None else (10.0 / (samples * dt), 0.4 / dt)
    if kind == "multisine":
        return multisine(level_v, samples, dt, low, high)
    return chirp(level_v, samples, dt, low, high)
