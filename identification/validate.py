"""Validation of an identified ARX model (thesis §4.7, SYSID3's modelled output, eq. 4.7-4).

* :func:`simulate` — the model's own output driven by the recorded input (SYSID3's
  ``Y(J) = Σ THETA·X + Σ THETA·Y`` loop on the model's past outputs, not the measured
  ones).
* The output error ``y − ŷ`` is the equation error filtered by ``1/(1 − A1 z⁻¹ − A2 z⁻²
  − A3 z⁻³)`` (eq. 4.7-4): with an integrator in the model a non-zero-mean equation error
  accumulates, which is the drift of Fig. 4.7-2.
* :func:`fit_percent` — NRMSE fit, ``100·(1 − ‖y − ŷ‖/‖y − mean(y)‖)`` (the figure
  MATLAB's ``compare`` reports).
* :func:`validate` — the simulated output, both errors and the fit as one
  :class:`Validation` record.
* :func:`simulate_estimated_start` — the simulation MATLAB's ``compare`` makes by default
  (``InitialCondition 'e'``): the model's free response from the initial state that best
  fits the record, added to its response to the input from rest; for an integrating
  model the start position and speed are part of that state.
* :func:`predict` — the ``k``-step-ahead prediction of ``compare(data, model, k)``: each
  ŷ(t | t − k) from the measured outputs up to ``t − k`` and the model's own beyond.
* :func:`record_state` and :func:`filter_from` — the simulation's filter state from the
  record's first samples and the filter run from it: ``scipy.signal.lfiltic`` and
  ``lfilter``'s arithmetic, bit for bit, without their per-call array handling (a
  refinement simulates the record thousands of times; docs/decisions.md#output-error-cost);
  :func:`state_from_floats` and :func:`filter_floats`, the same without their checks, for
  a caller whose inputs are of the right kind by construction.

The refinement of a model by its output error is :mod:`identification.refinement`.

Decision: SYSID3 starts the simulation from ``Y(1) = 0`` with no past input. That equals
``initial="zero"`` here. The default ``initial="record"`` takes the first ``n`` simulated
samples from the record (``n = max(na, nb+nk−1)``), so a record that does not start at
code 0 (the joint rarely sits exactly mid-range) is not charged a constant offset that
an integrating model keeps for ever.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

try:  # the compiled kernel of scipy.signal.lfilter (filter_from)
    from scipy.signal._sigtools import _linear_filter
except ImportError:  # pragma: no cover - a SciPy without it: lfilter itself
    _linear_filter = None

from identification.arx import ArxModel, regressors
from records import Record

__all__ = [
    "Validation",
    "check_initial",
    "record_state",
    "state_from_floats",
    "filter_from",
    "filter_floats",
    "simulate",
    "output_error",
    "equation_error",
    "fit_percent",
    "validate",
    "simulate_estimated_start",
    "predict",
]


def check_initial(initial: str) -> None:
    """Raise ``ValueError`` unless ``initial`` names a simulation start.

    Parameters
    ----------
    initial : str
        ``"record"`` or ``"zero"`` (:func:`simulate`).
    """
    if initial not in ("record", "zero"):
        raise ValueError(f"initial must be 'record' or 'zero', got {initial!r}")


def record_state(num: np.ndarray, den: np.ndarray, x0: np.ndarray, y0: np.ndarray) -> np.ndarray:
    """The ``scipy.signal.lfilter`` state that continues a record from its first samples.

    The state ``scipy.signal.lfiltic(num, den, y0[::-1], x0[::-1])`` returns, by the same
    sums in the same order (each a left-to-right sum of products), without its per-call
    array handling: the simulation of a refinement starts from it at every evaluation.

    Parameters
    ----------
    num, den : numpy.ndarray
        The filter's coefficients in powers of z⁻¹ (``den[0] ≠ 0``), one length ``n + 1``.
    x0, y0 : numpy.ndarray
        The record's first ``n`` inputs and outputs, oldest first.

    Returns
    -------
    numpy.ndarray
        The direct-form II transposed state, ``n`` values, in the units of ``y0``.
    """
    b, a, xr, yr = _floats(num), _floats(den), _floats(x0), _floats(y0)
    n = len(b) - 1
    if len(a) != n + 1 or len(xr) != n or len(yr) != n:
        raise ValueError(f"num, den need n + 1 = {n + 1} values and x0, y0 n = {n} each")
    xr.reverse()
    yr.reverse()
    return state_from_floats(b, a, xr, yr)


def state_from_floats(
    b: list[float], a: list[float], xr: list[float], yr: list[float]
) -> np.ndarray:
    """:func:`record_state`'s sums on inputs already Python floats, unchecked: for a caller
    that simulates one record many times and reads its first samples once.

    Parameters
    ----------
    b, a : list of float
        The filter's coefficients in powers of z⁻¹ (``a[0] ≠ 0``), ``n + 1`` each.
    xr, yr : list of float
        The record's first ``n`` inputs and outputs, newest first.

    Returns
    -------
    numpy.ndarray
        The direct-form II transposed state, ``n`` values, in the units of ``yr``.
    """
    n = len(b) - 1
    zi = [0.0] * n
    for m in range(n):
        sb = sa = -0.0
        for j in range(n - m):
            sb += b[m + 1 + j] * xr[j]
            sa += a[m + 1 + j] * yr[j]
        zi[m] = sb - sa
    out = np.array(zi)
    if a[0] != 1.0:
        out /= a[0]
    return out


def _floats(values) -> list[float]:
    """``values`` as a list of Python floats (float64 arrays without a conversion)."""
    if isinstance(values, np.ndarray) and values.dtype == np.float64:
        return values.tolist()
    return np.asarray(values, dtype=float).tolist()


def filter_from(
    num: np.ndarray, den: np.ndarray, x: np.ndarray, zi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``scipy.signal.lfilter(num, den, x, zi=zi)``: its output and final state, from its
    compiled kernel directly where all four are 1-D float64 arrays (the same arithmetic,
    without the per-call array handling that costs more than filtering a record of a few
    thousand samples; docs/decisions.md#output-error-cost), through ``lfilter`` otherwise.

    Parameters
    ----------
    num, den : numpy.ndarray
        Coefficients in powers of z⁻¹, ``den[0] ≠ 0``, one length ``n + 1``.
    x : numpy.ndarray
        The input, 1-D.
    zi : numpy.ndarray
        The state the filter starts from (:func:`record_state`), ``n`` values.

    Returns
    -------
    tuple of numpy.ndarray
        The output (one per input sample) and the final state (``n`` values).
    """
    if not all(map(_is_float_vector, (num, den, x, zi))):
        return scipy.signal.lfilter(num, den, x, zi=zi)
    return filter_floats(num, den, x, zi)


def filter_floats(
    num: np.ndarray, den: np.ndarray, x: np.ndarray, zi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`filter_from` without its checks, for a caller whose four arrays are 1-D
    float64 by construction (the compiled kernel's call; ``lfilter`` where SciPy has none).

    Parameters
    ----------
    num, den, x, zi : numpy.ndarray
        As :func:`filter_from`, each a 1-D float64 array.

    Returns
    -------
    tuple of numpy.ndarray
        The output (one per input sample) and the final state (``n`` values).
    """
    if _linear_filter is None:  # pragma: no cover - a SciPy without the kernel
        return scipy.signal.lfilter(num, den, x, zi=zi)
    return _linear_filter(num, den, x, -1, zi)


def _is_float_vector(values) -> bool:
    """Whether ``values`` is what the compiled kernel takes as it is: a 1-D float64 array."""
    return isinstance(values, np.ndarray) and values.dtype == np.float64 and values.ndim == 1


def simulate(
    model: ArxModel, x: np.ndarray, y: np.ndarray | None = None, *, initial: str = "record"
) -> np.ndarray:
    """The model's simulated output for input ``x``.

    Parameters
    ----------
    model : ArxModel
        ARX model.
    x : numpy.ndarray
        Input record.
    y : numpy.ndarray, optional
        Measured output (needed for ``initial="record"``).
    initial : str
        ``"record"``: the first ``model.order`` samples are the measured ones;
        ``"zero"``: zero initial state and ``ŷ_0 = 0`` (SYSID3).

    Returns
    -------
    numpy.ndarray
        The simulated output ŷ, in the units of ``y``.
    """
    check_initial(initial)
    x = np.asarray(x, dtype=float)
    num, den = model.filter_coefficients()
    if initial == "zero":
        return filter_from(num, den, x, np.zeros(model.order))[0]
    if y is None:
        raise ValueError("y is required for initial='record'")
    y = np.asarray(y, dtype=float)
    if y.shape != x.shape:
        raise ValueError(f"x and y must have the same length, got {x.size} and {y.size}")
    n = model.order
    if x.size <= n:
        raise ValueError(f"too few samples: {x.size} given, more than {n} needed")
    zi = record_state(num, den, x[:n], y[:n])
    out = np.empty_like(x)
    out[:n] = y[:n]
    out[n:], _ = filter_from(num, den, x[n:], zi)
    return out


def output_error(
    model: ArxModel, x: np.ndarray, y: np.ndarray, *, initial: str = "record"
) -> np.ndarray:
    """Output error ``y − ŷ`` (eq. 4.7-4).

    Parameters
    ----------
    model : ArxModel
        The model (input and output in the record's units, codes here).
    x, y : numpy.ndarray
        The record's input and measured output.
    initial : str
        The simulation's start, as :func:`simulate`.

    Returns
    -------
    numpy.ndarray
        ``y − ŷ``, in the units of ``y``.
    """
    return np.asarray(y, dtype=float) - simulate(model, x, y, initial=initial)


def equation_error(model: ArxModel, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A-posteriori equation error ``y_k − H_k θ`` of eq. 4.3-8 (zeros for the first n).

    Parameters
    ----------
    model : ArxModel
        The model.
    x, y : numpy.ndarray
        The record's input and measured output.

    Returns
    -------
    numpy.ndarray
        The equation error, in the units of ``y``, one per sample.
    """
    h, target = regressors(x, y, len(model.a), len(model.b), model.nk)
    out = np.zeros(np.size(y))
    out[model.order :] = target - h @ model.theta
    return out


def fit_percent(y: np.ndarray, y_model: np.ndarray) -> float:
    """NRMSE fit in percent, 100 for a perfect match, 0 for the mean, negative if worse.

    Parameters
    ----------
    y : numpy.ndarray
        The measured output (must vary).
    y_model : numpy.ndarray
        The model's output, same units.

    Returns
    -------
    float
        ``100·(1 − ‖y − ŷ‖/‖y − mean(y)‖)`` (%).
    """
    y = np.asarray(y, dtype=float)
    y_model = np.asarray(y_model, dtype=float)
    spread = np.linalg.norm(y - y.mean())
    if spread == 0.0:
        raise ValueError("fit_percent needs a measured output that varies")
    return float(100.0 * (1.0 - np.linalg.norm(y - y_model) / spread))


@dataclass
class Validation(Record):
    """Simulated output, both errors and the fit of one model on one record."""

    simulated: np.ndarray
    output_error: np.ndarray
    equation_error: np.ndarray
    fit_percent: float
    equation_error_mean: float
    equation_error_rms: float
    output_error_rms: float

    json_omit = ("simulated", "output_error", "equation_error")


def validate(
    model: ArxModel, x: np.ndarray, y: np.ndarray, *, initial: str = "record"
) -> Validation:
    """Simulate ``model`` on the record and collect the errors and the fit.

    Parameters
    ----------
    model, x, y, initial
        As for :func:`output_error`.

    Returns
    -------
    Validation
        The simulated output, both errors, the fit (%) and the errors' mean and RMS.
    """
    sim = simulate(model, x, y, initial=initial)
    y = np.asarray(y, dtype=float)
    oe = y - sim
    ee = equation_error(model, x, y)
    tail = ee[model.order :]
    return Validation(
        simulated=sim,
        output_error=oe,
        equation_error=ee,
        fit_percent=fit_percent(y, sim),
        equation_error_mean=float(tail.mean()),
        equation_error_rms=float(np.sqrt(np.mean(tail**2))),
        output_error_rms=float(np.sqrt(np.mean(oe**2))),
    )


def simulate_estimated_start(model: ArxModel, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The simulated output from the initial state that fits ``y`` best (``compare``'s
    ``InitialCondition 'e'``).

    The output of a linear model is its response to ``x`` from rest plus a free response
    linear in the initial state (``max(na, nb)`` values of the direct-form filter); the
    state is the least-squares fit of that free response to the rest of ``y``.

    Parameters
    ----------
    model : ArxModel
        The model (codes in, codes out).
    x, y : numpy.ndarray
        The record's input and measured output.

    Returns
    -------
    numpy.ndarray
        ŷ, in the units of ``y``.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    num, den = model.filter_coefficients()
    forced = scipy.signal.lfilter(num, den, x)
    states = max(len(num), len(den)) - 1
    free = np.column_stack(
        [scipy.signal.lfilter(num, den, np.zeros_like(x), zi=e)[0] for e in np.eye(states)]
    )
    c = np.linalg.lstsq(free, y - forced, rcond=None)[0]
    return forced + free @ c


def predict(model: ArxModel, x: np.ndarray, y: np.ndarray, horizon: int) -> np.ndarray:
    """The ``horizon``-step-ahead prediction ŷ(t | t − horizon) (``compare(data, m, k)``).

    ``ŷ_s(t) = Σ A_i·(y(t−i) if i ≥ s else ŷ_{s−i}(t−i)) + Σ B_j·x(t−j−nk+1)`` for
    ``s = 1..horizon``; the first ``max(na, nb + nk − 1)`` samples are the measured ones.

    Parameters
    ----------
    model : ArxModel
        The model that predicts.
    x, y : numpy.ndarray
        The record's input and measured output (the measured output feeds each
        prediction up to ``horizon`` samples back).
    horizon : int
        Prediction horizon in samples (≥ 1).

    Returns
    -------
    numpy.ndarray
        ŷ(t | t − horizon), in the units of ``y``.
    """
    if horizon < 1:
        raise ValueError(f"the prediction horizon must be >= 1 sample, got {horizon}")
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = model.order
    forced = np.zeros_like(y)
    for j, b in enumerate(model.b):
        lag = j + model.nk
        forced[lag:] += b * x[: x.size - lag]
    levels = [y]  # levels[s] = ŷ(t | t − s); level 0 is the measurement
    for s in range(1, horizon + 1):
        p = forced.copy()
        for i, a in enumerate(model.a, start=1):
            src = y if i >= s else levels[s - i]
            p[i:] += a * src[:-i]
        p[:n] = y[:n]
        levels.append(p)
    return levels[horizon]
