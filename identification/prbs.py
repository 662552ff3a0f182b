"""The 12-stage maximal-length PRBS of SYSID1 (thesis §4.4, Appendix D).

SYSID1 builds the sequence in software exactly as a 12-stage shift register would
(Fig. 4.4-1): the register ``BIT(1..12)`` starts with every stage ``.TRUE.``; each clock
the output is stage 12 (``.TRUE.`` → ``+V1``, ``.FALSE.`` → ``−V1``), the new stage 1 is
``BIT(2) ⊕ BIT(10) ⊕ BIT(11) ⊕ BIT(12)`` and stages 1..11 shift into 2..12. The period is
``L = 2**12 − 1 = 4095`` clocks and every non-zero register state occurs once per period.

Levels are Lab Master DAC codes as SYSID1 computes them, ``NINT(2047·V1/10)`` and
``NINT(−2048·V1/10)`` for ``0 < V1 ≤ 10`` (Fortran ``NINT`` rounds half away from zero).
SYSID2 can restart with the sequence delayed by ``NSTART`` (1..4094) samples:
``X(I) = PRBS(I + NSTART)`` cyclically, which is :func:`rotate`.

For the ±1 sequence the periodic autocorrelation is two-valued, 1 at lag 0 and ``−1/L``
elsewhere (eq. 4.4-1 sampled at multiples of the clock period ``Tc``), and the held
signal's power spectrum is a set of lines at ``r/(L·Tc)`` with powers ``1/L²`` at
``r = 0`` and ``(L+1)/L² · sinc²(rπ/L)`` elsewhere (eq. 4.4-2).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "STAGES",
    "PERIOD",
    "FEEDBACK_TAPS",
    "prbs_bits",
    "register_states",
    "prbs_levels",
    "prbs_codes",
    "rotate",
    "periodic_autocorrelation",
    "autocorrelation_eq_4_4_1",
    "line_power_eq_4_4_2",
    "held_line_power",
]

#: Number of shift-register stages in SYSID1.
STAGES = 12
#: Period of the maximal-length sequence, 2**12 − 1.
PERIOD = 2**STAGES - 1
#: Stages (1-based, as SYSID1 numbers them) whose exclusive-or feeds stage 1.
FEEDBACK_TAPS = (2, 10, 11, 12)


def _nint(value: float) -> int:
    """Fortran NINT: round to nearest, halves away from zero."""
    return int(math.copysign(math.floor(abs(value) + 0.5), value))


def _check_length(length: int) -> int:
    if isinstance(length, bool) or int(length) != length or length < 1:
        raise ValueError(f"length must be an integer >= 1, got {length!r}")
    return int(length)


def register_states(length: int = PERIOD) -> np.ndarray:
    """The register contents before each clock, as SYSID1 steps it.

    Returns an ``(length, 12)`` boolean array; column ``i`` is stage ``i + 1``. Row 0 is
    the all-ones start.
    """
    length = _check_length(length)
    bits = [True] * STAGES  # bits[i] is BIT(i+1)
    out = np.empty((length, STAGES), dtype=bool)
    for k in range(length):
        out[k] = bits
        feedback = (bits[1] ^ bits[9]) ^ (bits[10] ^ bits[11])
        bits = [feedback] + bits[:-1]
    return out


def prbs_bits(length: int = PERIOD, rotation: int = 0) -> np.ndarray:
    """The logical PRBS (stage-12 output), ``length`` clocks, optionally rotated.

    Parameters
    ----------
    length
        Number of clocks (any positive integer; the sequence repeats every 4095).
    rotation
        SYSID2's delay ``NSTART``: the sequence starts at clock ``rotation`` of the
        original (0..4094).
    """
    length = _check_length(length)
    _check_rotation(rotation)
    base = register_states(PERIOD)[:, STAGES - 1]
    base = np.roll(base, -int(rotation))
    reps = -(-length // PERIOD)
    return np.tile(base, reps)[:length].copy()


def _check_rotation(rotation: int) -> None:
    if isinstance(rotation, bool) or int(rotation) != rotation or not 0 <= rotation < PERIOD:
        raise ValueError(f"rotation must be an integer in 0..{PERIOD - 1}, got {rotation!r}")


def prbs_levels(level_v: float) -> tuple[int, int]:
    """DAC codes ``(high, low)`` for the level ``V1`` volts, as SYSID1 converts them.

    Raises
    ------
    ValueError
        If ``level_v`` is not in ``0 < V1 <= 10``.
    """
    level_v = float(level_v)
    if not (math.isfinite(level_v) and 0.0 < level_v <= 10.0):
        raise ValueError(f"level_v must satisfy 0 < level_v <= 10 V, got {level_v!r}")
    return _nint(2047.0 * level_v / 10.0), _nint(-2048.0 * level_v / 10.0)


def prbs_codes(level_v: float, length: int = PERIOD, rotation: int = 0) -> np.ndarray:
    """The PRBS as Lab Master DAC codes (``int64``): ``high`` for a 1, ``low`` for a 0."""
    high, low = prbs_levels(level_v)
    bits = prbs_bits(length, rotation)
    return np.where(bits, high, low).astype(np.int64)


def rotate(sequence: np.ndarray, delay: int) -> np.ndarray:
    """SYSID2's restart: ``X(I) = PRBS(I + delay)`` cyclically (``1 <= delay <= 4094``)."""
    seq = np.asarray(sequence)
    if isinstance(delay, bool) or int(delay) != delay or not 1 <= delay <= PERIOD - 1:
        raise ValueError(f"delay must be an integer in 1..{PERIOD - 1}, got {delay!r}")
    return np.roll(seq, -int(delay))


def periodic_autocorrelation(sequence: np.ndarray) -> np.ndarray:
    """Circular autocorrelation ``(1/L)·Σ x_k x_{k+τ}`` of one period, for τ = 0..L−1."""
    x = np.asarray(sequence, dtype=float)
    if x.ndim != 1 or x.size < 2:
        raise ValueError("sequence must be a 1-D array with at least 2 samples")
    spec = np.fft.fft(x)
    return np.real(np.fft.ifft(spec * np.conj(spec))) / x.size


def autocorrelation_eq_4_4_1(tau_s: np.ndarray, clock_s: float, period: int = PERIOD) -> np.ndarray:
    """Eq. 4.4-1: ``−1/L + (L+1)/(L·Tc) Σ_k g(τ − k·L·Tc)`` with the triangular ``g``.

    ``g(τ) = p_r(τ+Tc) − 2 p_r(τ) + p_r(τ−Tc)`` with ``p_r`` the unit ramp, a triangle
    of height ``Tc`` and half-width ``Tc``.
    """
    tau = np.asarray(tau_s, dtype=float)
    lag = np.mod(tau + 0.5 * period * clock_s, period * clock_s) - 0.5 * period * clock_s

    def ramp(t: np.ndarray) -> np.ndarray:
        return np.maximum(t, 0.0)

    g = ramp(lag + clock_s) - 2.0 * ramp(lag) + ramp(lag - clock_s)
    return -1.0 / period + (period + 1) / (period * clock_s) * g


def line_power_eq_4_4_2(r: np.ndarray, period: int = PERIOD) -> np.ndarray:
    """Eq. 4.4-2: power of the spectral line at ``f = r/(L·Tc)`` of the held ±1 PRBS."""
    r = np.asarray(r, dtype=float)
    x = np.pi * r / period
    sinc2 = np.where(r == 0, 1.0, np.sin(x) ** 2 / np.where(x == 0, 1.0, x) ** 2)
    return np.where(r == 0, 1.0 / period**2, (period + 1) / period**2 * sinc2)


def held_line_power(sequence: np.ndarray, lines: np.ndarray) -> np.ndarray:
    """Line powers ``|c_r|²`` of the Fourier series of one period of the held sequence.

    The sequence is held for a clock period each, so the exact Fourier coefficient is the
    sequence's DFT ``X_r`` times the hold's transfer:
    ``|c_r| = |X_r|/L · |sin(πr/L)/(πr/L)|``. This is the independent computation that
    eq. 4.4-2 is checked against.
    """
    x = np.asarray(sequence, dtype=float)
    big_l = x.size
    r = np.asarray(lines, dtype=int)
    spec = np.fft.fft(x)
    arg = np.pi * r / big_l
    hold = np.where(r == 0, 1.0, np.sin(arg) / np.where(r == 0, 1.0, arg))
    return (np.abs(spec[np.mod(r, big_l)]) / big_l) ** 2 * hold**2
