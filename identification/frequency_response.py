"""Frequency responses of a joint beside its parametric models (§4.4's PRBS spectrum,
§4.7): a spectral estimate from any record, stepped sines, and a model's Bode with its
uncertainty band (MATLAB's ``spa``/``etfe``, ``bode`` with confidence regions).

* :func:`spectral_estimate` — Welch's H1 estimate ``Ĝ = S_yu/S_uu`` over non-overlapping
  Hann segments, with the coherence ``γ²`` and the 95 % confidence region of Bendat and
  Piersol (*Random Data*, 4th ed., eq. 9.90): ``|G − Ĝ|² ≤ 2/(n_d − 2)·F(2, 2n_d − 2;
  0.95)·(1 − γ²)/γ²·|Ĝ|²`` for ``n_d`` segments. For a joint (an integrator in the loop,
  eq. 4.2-1) the estimate is made on the output's increments, ``Δy/u = (1 − z⁻¹)·G``,
  and divided by ``1 − e^(−jωT)``: the position itself is not stationary.
* :func:`sine_response` — one stepped-sine point: the complex gain at one frequency from
  a record of a sine input, by least squares on ``a cos ωt + b sin ωt + c + d t`` over
  whole periods after a settling time (the ramp takes up the integrator's drift), with
  the 95 % radius of its error from the fit's residual; a region "holds" a reading when
  the reading's own 95 % disc meets it.
* :func:`model_band` — the thesis's class ``k/(s(T3 s+1)(T4 s+1))`` sampled under a ZOH
  (:func:`identification.refinement.zoh_integrator_model`) at ``z = e^(jωT)``, with the
  2.5–97.5 % band of magnitude and phase over draws of ``(k, ln T3, ln T4)`` from their
  normal approximation (:mod:`identification.uncertainty`'s covariance);
  :func:`drawn_band` is the same Monte Carlo for any model whose parameters carry a
  covariance (the polynomial classes of :mod:`identification.pem`, N4SID's transfer
  function with its jackknife covariance in :mod:`identification.subspace`).

Every response is the discrete one, DAC code to ADC code, as a stepped sine played by
the Lab Master measures it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.signal
import scipy.stats

from identification import arx
from identification.refinement import zoh_integrator_model
from records import Record

__all__ = [
    "FrequencyEstimate",
    "ModelBand",
    "SineGain",
    "drawn_band",
    "model_band",
    "sine_response",
    "spectral_estimate",
]


@dataclass(frozen=True)
class FrequencyEstimate(Record):
    """A spectral estimate: frequencies (Hz), G, coherence and the 95 % radius of G."""

    frequency_hz: np.ndarray
    response: np.ndarray
    coherence: np.ndarray
    radius95: np.ndarray
    segments: int

    def contains(self, frequency_hz: float, value: complex, radius: float = 0.0) -> bool:
        """Whether ``value`` (± ``radius``, its own 95 % error) meets the 95 % region at
        the line nearest ``frequency_hz``."""
        i = int(np.argmin(np.abs(self.frequency_hz - frequency_hz)))
        return bool(abs(value - self.response[i]) <= self.radius95[i] + radius)

    json_lists = ("frequency_hz", "coherence", "radius95")
    json_omit = ("response",)


def spectral_estimate(
    u: np.ndarray, y: np.ndarray, dt: float, *, segment: int = 256, integrator: bool = True
) -> FrequencyEstimate:
    """Welch's H1 estimate of the response from ``u`` to ``y`` with its 95 % region.

    Parameters
    ----------
    u, y
        Input and output records (codes or volts, equal length).
    dt
        Sample interval (s).
    segment
        Samples per segment (non-overlapping, Hann); at least three segments must fit.
    integrator
        Estimate on the output's increments and divide by ``1 − e^(−jωT)`` (a joint).

    Returns
    -------
    FrequencyEstimate
        Lines from ``1/(segment·dt)`` up to Nyquist (the zero line left out).
    """
    u, y = arx.checked_records(u, y)
    segments = u.size // int(segment)
    if segments < 3:
        raise ValueError(f"{u.size} samples hold {segments} segments of {segment}; need 3")
    target = np.r_[0.0, np.diff(y)] if integrator else y
    kw = {"fs": 1.0 / dt, "nperseg": int(segment), "noverlap": 0, "window": "hann"}
    f, s_uu = scipy.signal.welch(u, detrend="constant", **kw)
    _, s_yu = scipy.signal.csd(u, target, detrend="constant", **kw)
    _, s_yy = scipy.signal.welch(target, detrend="constant", **kw)
    f, s_uu, s_yu, s_yy = f[1:], s_uu[1:], s_yu[1:], s_yy[1:]
    h = s_yu / s_uu
    coherence = np.clip(np.abs(s_yu) ** 2 / (s_uu * s_yy), 1e-12, 1.0)
    if integrator:
        h = h / (1.0 - np.exp(-2j * np.pi * f * dt))
    fq = scipy.stats.f.ppf(0.95, 2, 2 * segments - 2)
    radius = np.sqrt(2.0 / (segments - 2) * fq * (1 - coherence) / coherence) * np.abs(h)
    return FrequencyEstimate(f, h, coherence, radius, segments)


class SineGain(NamedTuple):
    """A stepped-sine reading: the complex gain and the 95 % radius of its error."""

    gain: complex
    radius95: float


def sine_response(
    u: np.ndarray, y: np.ndarray, dt: float, frequency_hz: float, *, settle_s: float
) -> SineGain:
    """The complex gain ``Y/U`` at ``frequency_hz`` from a stepped-sine record.

    Parameters
    ----------
    u, y
        Input and output records of one sine (codes, equal length).
    dt
        Sample interval (s).
    frequency_hz
        The sine's frequency (Hz).
    settle_s
        Time left out at the start (the transient).

    Returns
    -------
    SineGain
        The output's phasor over the input's, from whole periods after ``settle_s``, and
        the 95 % radius of the output phasor's least-squares error over the input's
        amplitude (the input is played exactly).
    """
    u, y = (np.asarray(v, dtype=float) for v in (u, y))
    t = np.arange(u.size) * dt
    per = 1.0 / frequency_hz
    start = int(np.ceil(settle_s / dt))
    whole = int(np.floor((t[-1] - t[start]) / per) * per / dt) if start < u.size else 0
    if whole < 2:
        raise ValueError(f"no whole period of {per:g} s after the {settle_s:g} s settling")
    sl = slice(start, start + whole)
    w = 2 * np.pi * frequency_hz * t[sl]
    basis = np.column_stack([np.cos(w), np.sin(w), np.ones_like(w), t[sl]])
    (a_u, b_u, *_), *_ = np.linalg.lstsq(basis, u[sl], rcond=None)
    coef, *_ = np.linalg.lstsq(basis, y[sl], rcond=None)
    resid = y[sl] - basis @ coef
    var = resid @ resid / max(whole - 4, 1) * np.linalg.pinv(basis.T @ basis)
    u_phasor = complex(a_u, -b_u)  # a cos + b sin = Re((a − jb) e^{jωt})
    gain = complex(coef[0], -coef[1]) / u_phasor
    radius = 1.96 * float(np.sqrt(max(var[0, 0] + var[1, 1], 0.0))) / abs(u_phasor)
    return SineGain(gain, radius)


@dataclass(frozen=True)
class ModelBand(Record):
    """A model's discrete response at some frequencies and its 95 % band."""

    frequency_hz: np.ndarray
    response: np.ndarray
    magnitude_band: np.ndarray
    phase_band_rad: np.ndarray

    def contains(self, i: int, value: complex, radius: float = 0.0) -> bool:
        """Whether ``value`` (± ``radius``, its own 95 % error) meets the magnitude and
        phase bands at line ``i``."""
        lo, hi = self.magnitude_band[i]
        plo, phi = self.phase_band_rad[i]
        phase = np.angle(value * np.conj(self.response[i])) + np.angle(self.response[i])
        dphase = np.arcsin(min(radius / abs(value), 1.0)) if value != 0 else np.pi
        return bool(
            abs(value) + radius >= lo
            and abs(value) - radius <= hi
            and phase + dphase >= plo
            and phase - dphase <= phi
        )

    json_lists = ("frequency_hz",)
    json_omit = ("response", "magnitude_band", "phase_band_rad")


def _response(k: float, t3: float, t4: float, dt: float, z: np.ndarray) -> np.ndarray:
    num, den = zoh_integrator_model(k, t3, t4, dt).filter_coefficients()
    zi = 1.0 / z
    return np.polyval(num[::-1], zi) / np.polyval(den[::-1], zi)


def model_band(k: float, t3: float, t4: float, cov: np.ndarray, dt: float, f) -> ModelBand:
    """The ZOH response of ``k/(s(T3 s+1)(T4 s+1))`` with its 95 % band.

    Parameters
    ----------
    k, t3, t4
        The model (k in output per input per s; T3, T4 in s).
    cov
        Covariance of ``(k, ln T3, ln T4)`` (3 × 3).
    dt, f
        As :func:`drawn_band`'s ``dt`` and ``frequency_hz``; 400 draws, seed 0.

    Returns
    -------
    ModelBand
        :func:`drawn_band` over ``(k, ln T3, ln T4)``.
    """
    centre = np.array([k, np.log(t3), np.log(t4)])

    def response(sample: np.ndarray, z: np.ndarray) -> np.ndarray:
        return _response(sample[0], np.exp(sample[1]), np.exp(sample[2]), dt, z)

    return drawn_band(response, centre, cov, dt, f)


def drawn_band(
    response: Callable[[np.ndarray, np.ndarray], np.ndarray],
    centre: np.ndarray,
    covariance: np.ndarray,
    dt: float,
    frequency_hz: np.ndarray,
    draws: int = 400,
    seed: int = 0,
) -> ModelBand:
    """Any model's response at ``z = e^(jωT)`` with the 2.5–97.5 % band over draws of its
    parameters from their normal approximation (Monte Carlo of the covariance).

    Parameters
    ----------
    response
        ``response(parameters, z)``: the model's complex response at the points ``z``.
    centre, covariance
        The parameters' estimate and covariance (``(p,)`` and ``(p, p)``).
    dt
        Sample interval (s).
    frequency_hz
        Where to evaluate (Hz, below Nyquist).
    draws
        How many parameter sets are drawn.
    seed
        The seed of their generator (the band is the same on every run).

    Returns
    -------
    ModelBand
        The response at ``centre`` and the 2.5–97.5 % band of its magnitude and
        (unwrapped about the nominal) phase.
    """
    f = np.asarray(frequency_hz, dtype=float)
    z = np.exp(2j * np.pi * f * dt)
    centre = np.asarray(centre, dtype=float)
    nominal = response(centre, z)
    rng = np.random.default_rng(seed)
    cov = np.asarray(covariance, dtype=float)
    samples = rng.multivariate_normal(centre, cov, draws)
    curves = np.array([response(s, z) for s in samples])
    mag = np.abs(curves)
    phase = np.angle(nominal) + np.angle(curves * np.conj(nominal))
    mag_band = np.column_stack([np.percentile(mag, 2.5, 0), np.percentile(mag, 97.5, 0)])
    ph_band = np.column_stack([np.percentile(phase, 2.5, 0), np.percentile(phase, 97.5, 0)])
    return ModelBand(f, nominal, mag_band, ph_band)
