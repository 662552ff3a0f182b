"""SYSID3's estimates of one record and the models made from them (thesis §4.7, eq. 5.2-5).

:func:`fit_models` runs, on an :class:`~identification.record_file.ExperimentRecord`:
SYSID3's recursive least squares from θ0 and P0 = p·I (:mod:`identification.arx`) → the
output-error refinement from the least-squares estimate (:mod:`identification.refinement`,
the thesis's steepest descent) → the reported model, the output-error fit inside the
thesis's own class ``k/(s(T3 s+1)(T4 s+1))`` (:func:`reported_fit`) → its ZOH conversion
with the pole next to z = 1 taken as an exact integrator (:mod:`identification.d2c`,
App. C case 2, eq. 5.1-1), and beside it the same class fitted on the position output
error of eq. 4.7-4. Why the reported model is the structured fit of the increments is
:mod:`identification.workflow`'s decision. :func:`reported_form` is the reported model's
form alone, for a caller that wants nothing beside it (the calibration's T3, T4).

The conversions run on coefficients (:func:`identification.d2c.zoh_inverse`); a
``control.TransferFunction`` is made only where one is returned
(docs/decisions.md#control-where-a-model-leaves).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from identification import arx, d2c
from identification.record_file import ExperimentRecord
from identification.refinement import (
    OutputErrorRefinement,
    refine_integrator_model,
    refine_output_error,
)
from identification.validate import Validation, validate

if TYPE_CHECKING:
    import control

__all__ = [
    "MIN_SAMPLES",
    "Estimate",
    "ModelFits",
    "estimate",
    "fit_models",
    "reported_fit",
    "reported_form",
    "conversion_note",
    "thesis_form_or_error",
    "start_guess",
]

#: Fewest samples an identification accepts (the residual tests need > 50 increments).
MIN_SAMPLES = 52


class Estimate(NamedTuple):
    """SYSID3's RLS estimate of a record and its output-error refinement."""

    rls: arx.RlsResult
    refinement: OutputErrorRefinement


class ModelFits(NamedTuple):
    """SYSID3's estimates of one record and the models made from them, each under its
    field's name in :class:`identification.result.IdentificationResult`."""

    #: SYSID3's recursive least squares.
    rls: arx.RlsResult
    #: The RLS model simulated on the record.
    validation_rls: Validation
    #: The free ARX(3,3,1) output-error refinement from the RLS estimate.
    arx_refinement: OutputErrorRefinement
    #: Its thesis form, or None with the reason in ``arx_conversion_error``.
    arx_form: d2c.ThesisForm | None
    arx_conversion_error: str | None
    #: The RLS model's thesis form, or None with the reason in ``rls_conversion_error``.
    rls_form: d2c.ThesisForm | None
    rls_conversion_error: str | None
    #: The reported model: the structured output-error fit of the increments.
    refinement: OutputErrorRefinement
    #: Its continuous transfer function and thesis form, and its simulation on the record.
    continuous: control.TransferFunction
    validation: Validation
    form: d2c.ThesisForm
    #: The same class fitted on the position output error of eq. 4.7-4, and its form.
    position_refinement: OutputErrorRefinement
    position_form: d2c.ThesisForm | None
    #: One paragraph comparing the fits (:func:`conversion_note`).
    conversion_note: str


def estimate(
    record: ExperimentRecord, *, window: float = 1.0, p0: float = 100.0, theta0: float = 0.0
) -> Estimate:
    """SYSID3's RLS on a record, then the output-error refinement from its estimate.

    Parameters
    ----------
    record : ExperimentRecord
        The experiment (input and output in codes, sample interval in s).
    window : float
        RLS window factor δ (1 for none).
    p0 : float
        Initial covariance P = p0·I.
    theta0 : float
        Initial value of every parameter.

    Returns
    -------
    Estimate
        The RLS result and the refinement of its model.
    """
    x = record.input_codes.astype(float)
    y = record.output_codes.astype(float)
    rls = arx.recursive_least_squares(
        x, y, record.sample_interval_s, window=window, theta0=theta0, p0=p0
    )
    return Estimate(rls, refine_output_error(rls.model, x, y))


def fit_models(
    record: ExperimentRecord,
    *,
    window: float,
    p0: float,
    coulomb: bool,
    progress: Callable[[float, float], None] | None,
    samples: int,
    total: int,
) -> ModelFits:
    """RLS and the output-error refinement, the reported fit and its thesis form, and
    beside it the position-output-error fit of eq. 4.7-4.

    Parameters
    ----------
    record : ExperimentRecord
        The experiment.
    window, p0 : float
        As :func:`estimate`.
    coulomb : bool
        Fit the reported model with the Coulomb nuisance term
        (:func:`identification.refinement.refine_integrator_model`).
    progress : callable or None
        ``progress(done, total)``, called after the estimate and after its validation.
    samples, total : int
        The experiment's sample count and the programme's total steps (for ``progress``).

    Returns
    -------
    ModelFits
        Every estimate and model made from the record.
    """
    rls, arx_oe = estimate(record, window=window, p0=p0)
    if progress is not None:
        progress(samples + 1, total)
    x = record.input_codes.astype(float)
    y = record.output_codes.astype(float)
    val_rls = validate(rls.model, x, y)
    if progress is not None:
        progress(samples + 2, total)
    arx_form, arx_error = thesis_form_or_error(arx_oe.model)
    rls_form, rls_error = thesis_form_or_error(rls.model)
    dt = record.sample_interval_s
    reported, num, den = _reported(x, y, dt, (arx_oe.model, rls.model), coulomb)
    form = d2c.thesis_form_of(num, den)
    # Beside it, the same class fitted on the position output error of eq. 4.7-4, from the
    # reported model: how far the accumulated drift pulls the T3/T4 split.
    start = (form.k, form.T3, form.T4) if form.T3 is not None else (1.0, dt / 4, dt)
    position = refine_integrator_model(x, y, dt, start=start, reference=rls.model, coulomb=coulomb)
    position_form, _ = thesis_form_or_error(position.model)
    return ModelFits(
        rls=rls,
        validation_rls=val_rls,
        arx_refinement=arx_oe,
        arx_form=arx_form,
        arx_conversion_error=arx_error,
        rls_form=rls_form,
        rls_conversion_error=rls_error,
        refinement=reported,
        continuous=d2c.continuous_tf(num, den),
        validation=validate(reported.model, x, y),
        form=form,
        position_refinement=position,
        position_form=position_form,
        conversion_note=conversion_note(
            reported, position, position_form, arx_oe, arx_form, arx_error
        ),
    )


def reported_form(
    record: ExperimentRecord, *, window: float = 1.0, p0: float = 100.0, coulomb: bool = False
) -> d2c.ThesisForm:
    """The reported model's thesis form: :func:`fit_models`'s ``form`` of the same record
    and options, by the same steps, without the fits and checks reported beside it.

    Parameters
    ----------
    record, window, p0, coulomb
        As :func:`fit_models` (the record in codes, its sample interval in s).

    Returns
    -------
    ThesisForm
        Eq. 5.1-1 of the reported model (k in output codes per input code per second,
        T3, T4 in s).
    """
    rls, arx_oe = estimate(record, window=window, p0=p0)
    x = record.input_codes.astype(float)
    y = record.output_codes.astype(float)
    dt = record.sample_interval_s
    _, num, den = _reported(x, y, dt, (arx_oe.model, rls.model), coulomb)
    return d2c.thesis_form_of(num, den)


def reported_fit(
    x: np.ndarray,
    y: np.ndarray,
    dt: float,
    arx_model: arx.ArxModel,
    rls_model: arx.ArxModel,
    coulomb: bool,
) -> tuple[OutputErrorRefinement, control.TransferFunction]:
    """The reported model: output error inside the thesis's class (eq. 5.2-5), from the best
    of three starts (the refined ARX, the RLS estimate, a generic guess).

    Parameters
    ----------
    x, y : numpy.ndarray
        The record's input and output (codes).
    dt : float
        Sample interval (s).
    arx_model, rls_model : ArxModel
        The refined ARX and the RLS estimates (starts; the RLS model is the reference).
    coulomb : bool
        Fit the Coulomb nuisance term too.

    Returns
    -------
    tuple of OutputErrorRefinement and control.TransferFunction
        The fit with the best increment fit among those with a real ZOH pre-image, and
        that pre-image (with an exact integrator).
    """
    fit, num, den = _reported(x, y, dt, (arx_model, rls_model), coulomb)
    return fit, d2c.continuous_tf(num, den)


def _reported(
    x: np.ndarray, y: np.ndarray, dt: float, starts_from: tuple[arx.ArxModel, ...], coulomb: bool
) -> tuple[OutputErrorRefinement, np.ndarray, np.ndarray]:
    """:func:`reported_fit` from ``starts_from`` = (the refined ARX, the RLS estimate), its
    pre-image as numerator and denominator (s)."""
    arx_model, rls_model = starts_from
    starts = {start_guess(arx_model), start_guess(rls_model), (1.0, dt / 4.0, dt)}
    fits = [
        refine_integrator_model(
            x, y, dt, start=st, reference=rls_model, coulomb=coulomb, error="increments"
        )
        for st in starts
    ]
    # A start can run a time constant to ~0 (a pole at z = 0, no ZOH pre-image): such
    # fits are passed over; the generic start always leaves at least one candidate in
    # practice. From the best increment fit down (equal fits in the starts' order), the
    # first that converts is the best of those that do: the others need no conversion.
    for fit in sorted(fits, key=_best_fit_first):
        try:
            return (fit, *d2c.zoh_inverse(*fit.model.filter_coefficients(), dt, integrator=True))
        except ValueError:
            continue
    raise ValueError("no structured output-error fit has a real ZOH pre-image")


def _best_fit_first(fit: OutputErrorRefinement) -> float:
    """The sort key putting the best increment fit first (a NaN fit last)."""
    value = fit.increment_fit_percent
    return -value if value == value else np.inf


def conversion_note(
    reported: OutputErrorRefinement,
    position: OutputErrorRefinement,
    position_form: d2c.ThesisForm | None,
    arx_oe: OutputErrorRefinement,
    arx_form: d2c.ThesisForm | None,
    arx_error: str | None,
) -> str:
    """One paragraph: the reported fit's class and fits beside the position and free fits.

    Parameters
    ----------
    reported, position, arx_oe : OutputErrorRefinement
        The reported, the position-output-error and the free ARX output-error fits.
    position_form, arx_form : ThesisForm or None
        Their thesis forms, when they have one.
    arx_error : str or None
        Why the free ARX model has no thesis form.

    Returns
    -------
    str
        The note (fits in per cent, time constants in s).
    """
    if position_form is not None and position_form.T3 is not None:
        position_split = f"T3 = {position_form.T3:.4g} s, T4 = {position_form.T4:.4g} s"
    else:
        position_split = "no real pair of time constants"
    if arx_form is not None:
        arx_conversion = f"converts to {arx_form}"
    else:
        arx_conversion = f"has no usable ZOH pre-image ({arx_error})"
    return (
        "reported model: output-error fit of k/(s(T3 s+1)(T4 s+1)) (eq. 5.2-5; §5.1 treats "
        "the zeros as parametric errors) on the sampled increments (the joint's velocity), "
        f"increment fit {reported.increment_fit_percent:.2f} %, position fit "
        f"{reported.fit_after_percent:.2f} %; fitted on the position output error "
        f"(eq. 4.7-4) the same class gives {position_split}"
        f" (fit {position.fit_after_percent:.2f} %); the free ARX(3,3,1) output-error "
        f"model fits {arx_oe.fit_after_percent:.2f} % and {arx_conversion}"
    )


def thesis_form_or_error(model: arx.ArxModel) -> tuple[d2c.ThesisForm | None, str | None]:
    """The thesis form of ``model``'s ZOH conversion with an integrator, or why there is none.

    Parameters
    ----------
    model : ArxModel
        A discrete model with a pole next to z = 1.

    Returns
    -------
    tuple of ThesisForm or None, and str or None
        ``(form, None)``, or ``(None, reason)`` when the model has no usable pre-image.
    """
    try:
        pre_image = d2c.zoh_inverse(*model.filter_coefficients(), model.dt, integrator=True)
        return d2c.thesis_form_of(*pre_image), None
    except ValueError as exc:
        return None, str(exc)


def start_guess(model: arx.ArxModel) -> tuple[float, float, float]:
    """Starting ``(k, T3, T4)`` for the structured fit from an ARX estimate.

    k: the velocity constant ``N(1)/(q(1)·T)`` with ``q`` the denominator with its pole
    nearest 1 divided out (App. C's F1/T, defined whatever the other poles are); T3, T4:
    from the other two poles when they are real and in (0, 1), else T/4 and T.

    Parameters
    ----------
    model : ArxModel
        An ARX estimate (sample interval in s).

    Returns
    -------
    tuple of float
        ``(k, T3, T4)``: k in output codes per input code per second, T3 ≤ T4 in s.
    """
    num, den = model.filter_coefficients()
    poles = np.roots(den)
    i = int(np.argmin(np.abs(poles - 1.0)))
    rest = np.delete(poles, i)
    q1 = float(np.real(np.prod(1.0 - rest)))
    k = float(np.sum(model.b)) / (q1 * model.dt) if q1 != 0.0 else 1.0
    dt = model.dt
    if np.all(np.abs(rest.imag) < 1e-12) and np.all((rest.real > 0) & (rest.real < 1)):
        t3, t4 = np.sort(-dt / np.log(rest.real))
        return k, float(t3), float(t4)
    return k, dt / 4.0, dt
