"""A joint's frequency response three ways on the twin (§4.4, §4.7): the spectral
estimate of a PRBS record, stepped sines through the host door as the ground truth, and
the thesis-class model fitted on the same record with its uncertainty band.

:func:`frequency_study` runs SYSID2's PRBS experiment at §4.7's settings
(:func:`identification.experiment.run_experiment`), estimates the response from it
(:func:`identification.frequency_response.spectral_estimate`), plays one sine per chosen
line of that estimate out of the same Lab Master DAC at the PRBS's level
(``run_experiment(excitation=...)``; :func:`identification.input_design.sine`) and
reads each one's complex gain (:func:`identification.frequency_response.sine_response`),
and fits on the PRBS record every class ``tasrobot structures`` fits (the ARX structure
MDL selects on a second PRBS rotation, ARMAX, OE, BJ, N4SID and the thesis's class:
:func:`identification.model_classes.compare_classes`), each with its 95 % band at every
line of the estimate (:meth:`identification.model_classes.ClassFit.band`), the thesis
class's also at the stepped sines' lines. Each stepped-sine point is judged against the
spectral region and the thesis class's band.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from identification import experiment, input_design, model_classes
from identification import frequency_response as fr
from records import Record

__all__ = ["DEFAULT_LINES", "ClassCurve", "FrequencyStudy", "SinePoint", "frequency_study"]

#: Lines of the 256-sample spectral estimate the stepped sines are played at (0.31 to
#: 5.1 Hz at the thesis's 50 ms sampling: inside the PRBS's band, 0.44/Tc).
DEFAULT_LINES: tuple[int, ...] = (3, 8, 16, 32, 64)
#: Samples of each stepped sine, and the time left out for its transient (s).
SINE_SAMPLES = 600
SINE_SETTLE_S = 5.0


@dataclass(frozen=True)
class SinePoint(Record):
    """One stepped sine: its frequency, gain and phase, and whether each region holds it."""

    frequency_hz: float
    magnitude: float
    phase_deg: float
    radius95: float
    in_spectral_region: bool
    in_model_band: bool


@dataclass(frozen=True)
class ClassCurve(Record):
    """One class ``tasrobot structures`` fits, its fit on the validation record and its
    Bode band at the spectral estimate's lines."""

    name: str
    orders: str
    validation_fit_percent: float
    band: fr.ModelBand

    json_omit = ("band",)


@dataclass(frozen=True)
class FrequencyStudy(Record):
    """The three responses of one joint (``tasrobot frequency``)."""

    joint: str
    dt: float
    spectral: fr.FrequencyEstimate
    model: fr.ModelBand
    model_k: float
    model_t3_s: float
    model_t4_s: float
    sines: list[SinePoint]
    model_curve: fr.ModelBand | None = None
    classes: list[ClassCurve] = dataclasses.field(default_factory=list)

    @property
    def held_by_spectral(self) -> int:
        """Stepped-sine points inside the spectral estimate's 95 % region."""
        return sum(p.in_spectral_region for p in self.sines)

    @property
    def held_by_model(self) -> int:
        """Stepped-sine points inside the model's 95 % band."""
        return sum(p.in_model_band for p in self.sines)

    json_omit = ("spectral", "model", "model_curve")
    derived = ("held_by_spectral", "held_by_model")


def _sine(twin_factory, settings, frequency_hz: float) -> fr.SineGain:
    """Play one sine at the PRBS's level through the door; its complex gain."""
    dt = settings.clock_s
    exc = input_design.sine(settings.level_v, SINE_SAMPLES, dt, frequency_hz)
    run = dataclasses.replace(settings, samples=SINE_SAMPLES)
    rec = experiment.run_experiment(twin_factory(), run, excitation=exc.codes)
    if rec.stopped_by_limit:
        raise ValueError(f"the {frequency_hz:.3g} Hz sine drove the joint to its output limit")
    return fr.sine_response(
        rec.input_codes, rec.output_codes, dt, frequency_hz, settle_s=SINE_SETTLE_S
    )


def frequency_study(
    twin_factory: Callable,
    joint: str,
    *,
    lines: Sequence[int] = DEFAULT_LINES,
    segment: int = 256,
    progress: Callable[[float, float], None] | None = None,
) -> FrequencyStudy:
    """The spectral estimate, stepped sines and the thesis-class model of ``joint``.

    Parameters
    ----------
    twin_factory
        Makes a fresh powered :class:`twin.Twin` (one per experiment).
    joint
        ``body``, ``shoulder`` or ``elbow``.
    lines
        Indices of the spectral estimate's lines to play sines at.
    segment
        Samples per segment of the spectral estimate.
    progress
        ``progress(done, total)`` after each experiment.

    Returns
    -------
    FrequencyStudy
        The three responses and each sine's verdicts.
    """
    settings = experiment.thesis_settings(joint)
    total = len(lines) + 3
    record = experiment.run_experiment(twin_factory(), settings)
    u, y, dt = record.input_codes, record.output_codes, record.sample_interval_s
    spectral = fr.spectral_estimate(u, y, dt, segment=segment)
    if max(lines) >= spectral.frequency_hz.size or min(lines) < 0:
        raise ValueError(f"lines must lie in 0..{spectral.frequency_hz.size - 1}")
    if progress is not None:
        progress(1, total)
    validation = experiment.run_experiment(
        twin_factory(), dataclasses.replace(settings, rotation=model_classes.VALIDATION_ROTATION)
    )
    if progress is not None:
        progress(2, total)
    fit, classes = _classes(record, validation, spectral.frequency_hz[1:])
    cov = np.asarray(fit.assessment.uncertainty.covariance)
    f_lines = spectral.frequency_hz[list(lines)]
    band = fr.model_band(fit.form.k, fit.form.T3, fit.form.T4, cov, dt, f_lines)
    curve = next(c.band for c in classes if c.name == "thesis")
    if progress is not None:
        progress(3, total)
    points = []
    for i, (line, f) in enumerate(zip(lines, f_lines, strict=True)):
        g, r = _sine(twin_factory, settings, float(f))
        in_region = bool(abs(g - spectral.response[line]) <= spectral.radius95[line] + r)
        phase_deg = float(np.degrees(np.angle(g)))
        in_band = band.contains(i, g, r)
        points.append(SinePoint(float(f), abs(g), phase_deg, r, in_region, in_band))
        if progress is not None:
            progress(4 + i, total)
    form = fit.form
    return FrequencyStudy(
        joint, dt, spectral, band, form.k, form.T3, form.T4, points, curve, classes
    )


def _classes(record, validation, frequency_hz: np.ndarray):
    """The thesis class's fit and every class ``tasrobot structures`` fits on ``record``
    (:func:`identification.model_classes.compare_classes`, validated on ``validation``),
    each with its band at ``frequency_hz``; a class that could not be fitted is left out,
    the thesis class must be."""
    comparison = model_classes.compare_classes(record, validation, intervals=True)
    thesis = next(r for r in comparison.classes if r.name == "thesis")
    if thesis.error is not None:
        raise ValueError(f"the thesis class could not be fitted: {thesis.error}")
    curves = [
        ClassCurve(
            r.name,
            ", ".join(f"{k}={v}" for k, v in r.orders.items()),
            r.validation_fit_percent,
            r.band(frequency_hz, record.sample_interval_s),
        )
        for r in comparison.classes
        if r.error is None
    ]
    return thesis.model, curves
