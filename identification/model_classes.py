"""Model classes side by side on one record, validated on another (§4.3, §4.7's
``compare``): the ARX structure a criterion selects, ARMAX, OE, Box–Jenkins, an N4SID
state-space model and the thesis's own class.

:func:`compare_classes` takes an estimation record and a validation record of the same
joint (each starting at rest, as SYSID2's experiments do), selects the orders on an ARX
grid or on the OE grid of ZOH structures (:func:`identification.structures.arx_grid`,
:func:`identification.structures.oe_grid`, :func:`identification.structures.select`),
fits every class at the orders the selection implies (``n = na`` poles, ``nb`` numerator
terms, delay ``nk``; first-order noise polynomials) and simulates each class's
input-output model on the validation input from rest: the fit there is MATLAB's
``compare`` figure ``100·(1 − ‖y − ŷ‖/‖y − ȳ‖)`` (:func:`identification.validate.
fit_percent`). The thesis's class ``k/(s(T3 s+1)(T4 s+1))`` is the reported model of
:func:`identification.workflow.analyse_record`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.signal

from identification import frequency_response as fr
from identification import pem, structures, subspace
from identification.record_file import ExperimentRecord
from identification.validate import fit_percent
from records import Record

__all__ = ["VALIDATION_ROTATION", "ClassFit", "ClassComparison", "compare_classes"]

#: The PRBS rotation of a twin's validation experiment (half the 4095-code period).
VALIDATION_ROTATION = 2048


@dataclass(frozen=True)
class ClassFit(Record):
    """One class's model and its fit on the validation record."""

    name: str
    orders: dict
    num: list[float]
    den: list[float]
    validation_fit_percent: float
    params: int
    error: str | None = None
    #: The fitted model (``pem.PolynomialModel``, ``subspace.SubspaceModel`` or the
    #: thesis class's ``IdentificationResult``), for its band; not in the JSON.
    model: object = field(default=None, compare=False, repr=False)

    json_omit_none = ("error",)
    json_omit = ("model",)

    def band(self, frequency_hz: np.ndarray, dt: float) -> fr.ModelBand:
        """The model's response at ``frequency_hz`` with its 95 % band: draws of the
        polynomial classes' coefficients from their covariance (:mod:`identification.
        pem`), of N4SID's transfer function from its jackknife covariance, of the thesis
        class's ``(k, ln T3, ln T4)`` (:mod:`identification.frequency_response`).

        Parameters
        ----------
        frequency_hz
            Where to evaluate (Hz, below Nyquist).
        dt
            Sample interval (s).

        Returns
        -------
        identification.frequency_response.ModelBand
        """
        m = self.model
        if m is None:
            raise ValueError(f"the {self.name} class was not fitted: {self.error}")
        if isinstance(m, pem.PolynomialModel):
            return fr.drawn_band(m.response, m.theta, m.covariance, dt, frequency_hz)
        if isinstance(m, subspace.SubspaceModel):
            c, cov = m.tf_coefficients, m.tf_covariance
            return fr.drawn_band(m.response, c, cov, dt, frequency_hz)
        cov = np.asarray(m.assessment.uncertainty.covariance)
        return fr.model_band(m.form.k, m.form.T3, m.form.T4, cov, dt, frequency_hz)


@dataclass(frozen=True)
class ClassComparison(Record):
    """The structure selection and every class's fit (``tasrobot structures``)."""

    joint: str
    dt: float
    criterion: str
    grid_class: str
    selected: structures.StructureScore
    grid: list[structures.StructureScore]
    classes: list[ClassFit]


def _codes(record: ExperimentRecord) -> tuple[np.ndarray, np.ndarray]:
    return record.input_codes.astype(float), record.output_codes.astype(float)


def _simulated_fit(g: control.TransferFunction, u: np.ndarray, y: np.ndarray) -> float:
    """Fit (%) of ``g`` simulated from rest on ``u`` against ``y``."""
    num, den = (np.asarray(p[0][0], dtype=float) for p in (g.num, g.den))
    pad = den.size - num.size
    y_hat = scipy.signal.lfilter(np.r_[np.zeros(pad), num], den, u)
    return float(fit_percent(y, y_hat))


def _row(name: str, orders: dict, fit: Callable, validation) -> ClassFit:
    """Fit one class; a class that cannot be fitted is a row with its reason."""
    try:
        g, params, model = fit()
    except (ValueError, np.linalg.LinAlgError) as exc:
        return ClassFit(name, orders, [], [], float("nan"), 0, str(exc))
    num, den = (np.asarray(p[0][0], dtype=float).tolist() for p in (g.num, g.den))
    return ClassFit(name, orders, num, den, _simulated_fit(g, *validation), params, None, model)


def _polynomial(kind: str, est, dt: float, nk: int, orders: dict) -> Callable:
    def fit():
        m = pem.estimate(kind, *est, dt, nk=nk, **orders)
        return m.tf(), m.theta.size, m

    return fit


def _n4sid(est, dt: float, order: int, intervals: bool) -> Callable:
    def fit():
        m = subspace.n4sid(*est, dt, order, intervals=intervals)
        return m.tf(), order * (order + 2) + 1, m

    return fit


def _thesis(record: ExperimentRecord) -> Callable:
    def fit():
        from identification.workflow import analyse_record

        result = analyse_record(record, step_test=False, method="thesis")
        return result.discrete.tf(), 3, result

    return fit


def _polynomial_orders(best: structures.StructureScore) -> dict[str, dict[str, int]]:
    """Each polynomial class's orders implied by the selected ARX structure."""
    n, nb = best.na, best.nb
    return {
        "arx": {"na": n, "nb": nb},
        "armax": {"na": n, "nb": nb, "nc": 1},
        "oe": {"nb": nb, "nf": n},
        "bj": {"nb": nb, "nc": 1, "nd": 1, "nf": n},
    }


def compare_classes(
    estimation: ExperimentRecord,
    validation: ExperimentRecord,
    *,
    criterion: str = "mdl",
    grid: dict | None = None,
    grid_class: str = "arx",
    intervals: bool = False,
    offset: bool = False,
) -> ClassComparison:
    """Select the ARX structure and fit every class on ``estimation``; fit on ``validation``.

    Parameters
    ----------
    estimation, validation
        Two records of one joint, same sample interval, each starting at rest.
    criterion
        The structure criterion (:data:`identification.structures.CRITERIA`).
    grid
        ``na``, ``nb``, ``nk`` ranges for :func:`identification.structures.arx_grid`;
        with ``grid_class="oe"``, ``na`` (the pole counts) and ``nk`` for
        :func:`identification.structures.oe_grid`.
    grid_class
        ``"arx"`` (``arxstruc``'s grid) or ``"oe"`` (the ZOH structures OE(n, n, nk)).
    intervals
        Also N4SID's jackknife (its band, :meth:`ClassFit.band`; eight more fits).
    offset
        With ``grid_class="oe"``: each structure of the grid estimated with a constant
        input offset (:func:`identification.structures.oe_grid`).

    Returns
    -------
    ClassComparison
        The grid's scores, the selected structure and one :class:`ClassFit` per class.
    """
    if estimation.joint != validation.joint:
        raise ValueError(
            f"the records are of different joints ({estimation.joint}, {validation.joint})"
        )
    dt = estimation.sample_interval_s
    if abs(validation.sample_interval_s - dt) > 1e-12:
        raise ValueError("the two records have different sample intervals")
    est, val = _codes(estimation), _codes(validation)
    if grid_class == "oe":
        g = grid or {}
        ranges = {k: g[n] for k, n in (("orders", "na"), ("nk", "nk")) if n in g}
        scores = structures.oe_grid(est, val, dt, offset=offset, **ranges)
    elif offset:
        raise ValueError("an input offset is estimated on the OE grid only")
    elif grid_class == "arx":
        scores = structures.arx_grid(est, val, dt, **(grid or {}))
    else:
        raise ValueError(f"grid_class must be 'arx' or 'oe', got {grid_class!r}")
    best = structures.select(scores, criterion)
    rows = [
        _row(kind, {**orders, "nk": best.nk}, _polynomial(kind, est, dt, best.nk, orders), val)
        for kind, orders in _polynomial_orders(best).items()
    ]
    n4sid = _n4sid(est, dt, best.na, intervals)
    rows.append(_row("n4sid", {"order": best.na}, n4sid, val))
    rows.append(_row("thesis", {"class": "k/(s(T3 s+1)(T4 s+1))"}, _thesis(estimation), val))
    return ClassComparison(estimation.joint, dt, criterion, grid_class, best, scores, rows)
