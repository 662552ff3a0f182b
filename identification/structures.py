"""ARX structure and order selection beside the thesis's fixed ARX(3,3,1) (§4.3, §4.7).

The thesis fixes the model class by physics (eq. 4.2-1: three poles, one an integrator,
eq. 4.3-8's ARX(3,3,1)). A user with a record of another plant chooses the orders from
the data, as MATLAB's ``arxstruc``/``selstruc`` do:

* :func:`arx_grid` fits ARX(na, nb, nk) by least squares (:func:`identification.arx.
  least_squares`, eq. 4.3-14) on the estimation data for every point of a grid, and
  scores each on the validation data by its one-step prediction loss
  ``V = mean(e²)`` (``arxstruc``'s loss) with ``d = na + nb`` parameters and ``N``
  validation equations: ``AIC = N·ln V + 2d`` (Akaike), ``FPE = V·(1 + d/N)/(1 − d/N)``
  (Akaike's final prediction error) and ``MDL = N·ln V + d·ln N`` (Rissanen's minimum
  description length, ``selstruc``'s ``"mdl"``).
* :func:`oe_grid` does the same for output-error models of a sampled continuous plant:
  OE(n, n, nk), ``n`` poles and the ``n`` numerator terms that zero-order-hold sampling
  of a strictly proper ``n``-pole plant gives (its ``n − 1`` sampling zeros), each fitted
  by :func:`identification.pem.estimate` and simulated from rest on the validation
  record, ``d = 2n`` (``2n + 1`` with a constant input offset estimated beside it: a load
  torque on the joint, e.g. gravity's about the shoulder's axis). A joint integrates, so
  a load that differs between the records drifts the simulation's error far above what
  the structures differ by; each is scored on that error's increments, the one-step
  prediction error of the model with an integrated output disturbance
  (docs/decisions.md#oe-increments).
* :func:`select` returns the best-scoring structure by one criterion.

Decisions: the default criterion is MDL (docs/decisions.md#structure-criterion); on a
joint's quantised record the OE grid of ZOH structures chooses the order
(docs/decisions.md#zoh-order-selection).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.signal

from identification import arx, pem
from records import Record

__all__ = ["CRITERIA", "StructureScore", "arx_grid", "oe_grid", "select"]

#: The criteria :func:`select` knows, the default first.
CRITERIA: tuple[str, ...] = ("mdl", "aic", "fpe", "loss")


@dataclass(frozen=True)
class StructureScore(Record):
    """One structure scored on validation data (``arxstruc``'s row): ``na`` is the
    denominator's order (A of an ARX model, F of an OE model)."""

    na: int
    nb: int
    nk: int
    params: int
    loss: float
    aic: float
    fpe: float
    mdl: float
    equations: int


def _score(model: arx.ArxModel, x_val: np.ndarray, y_val: np.ndarray) -> StructureScore:
    na, nb, nk = model.a.size, model.b.size, model.nk
    h, target = arx.regressors(x_val, y_val, na, nb, nk)
    return _criteria(na, nb, nk, target - h @ model.theta)


def _criteria(na: int, nb: int, nk: int, e: np.ndarray, extra: int = 0) -> StructureScore:
    """The row of a structure whose validation errors are ``e`` (``extra`` parameters
    beside A's and B's, e.g. an input offset)."""
    n, d = e.size, na + nb + extra
    loss = float(np.mean(e * e))
    log_v = math.log(loss) if loss > 0 else -math.inf
    fpe = loss * (1 + d / n) / (1 - d / n) if n > d else math.inf
    return StructureScore(
        na, nb, nk, d, loss, n * log_v + 2 * d, fpe, n * log_v + d * math.log(n), n
    )


def _grid(
    points: Iterable[tuple[int, ...]], scored: Callable[..., StructureScore]
) -> list[StructureScore]:
    """``scored(*point)`` for each point of a grid, in grid order; a structure whose fit
    fails (``ValueError``, ``numpy.linalg.LinAlgError``) is left out, and a grid none of
    whose structures could be fitted is refused."""
    rows = []
    for point in points:
        try:
            rows.append(scored(*point))
        except (ValueError, np.linalg.LinAlgError):
            continue
    if not rows:
        raise ValueError("no structure of the grid could be fitted on these records")
    return rows


def arx_grid(
    estimation: tuple[np.ndarray, np.ndarray],
    validation: tuple[np.ndarray, np.ndarray],
    dt: float,
    *,
    na: Iterable[int] = range(1, 6),
    nb: Iterable[int] = range(1, 6),
    nk: Iterable[int] = range(1, 4),
) -> list[StructureScore]:
    """Every ARX(na, nb, nk) of the grid fitted on ``estimation``, scored on ``validation``.

    Parameters
    ----------
    estimation, validation
        ``(x, y)`` input and output records (codes or volts, equal length each).
    dt
        Sampling interval (s).
    na, nb, nk
        The orders and delays to try (``na, nb ≥ 1``, ``nk ≥ 0``).

    Returns
    -------
    list[StructureScore]
        One row per structure the data can carry, in grid order; a structure with
        fewer than twice as many equations as parameters is left out.
    """

    def scored(a: int, b: int, k: int) -> StructureScore:
        return _score(arx.least_squares(*estimation, dt, na=a, nb=b, nk=k), *validation)

    return _grid(itertools.product(tuple(na), tuple(nb), tuple(nk)), scored)


def oe_grid(
    estimation: tuple[np.ndarray, np.ndarray],
    validation: tuple[np.ndarray, np.ndarray],
    dt: float,
    *,
    orders: Iterable[int] = range(1, 6),
    nk: Iterable[int] = range(1, 3),
    offset: bool = False,
) -> list[StructureScore]:
    """Every OE(n, n, nk) of the grid fitted on ``estimation``, scored on ``validation``.

    Parameters
    ----------
    estimation, validation, dt
        As :func:`arx_grid` (interval in s); each record starts at rest.
    orders
        The pole counts ``n`` to try (≥ 1); the numerator has ``n`` terms.
    nk
        The delays to try (samples, ≥ 1).
    offset
        Estimate a constant input offset with each structure (:func:`identification.pem.
        estimate`) and drive the validation simulation with it (one more parameter).

    Returns
    -------
    list[StructureScore]
        One row per structure that could be fitted (a fit with an unstable F is left
        out), ``na = nb = n``; the errors are the increments (first differences) of the
        validation output minus the model's simulation from rest, the first ``n + nk``
        samples left out.
    """
    x_val, y_val = (np.asarray(v, dtype=float) for v in validation)

    def scored(n: int, k: int) -> StructureScore:
        m = pem.estimate("oe", *estimation, dt, nk=k, nb=n, nf=n, offset=offset)
        drive = x_val + (m.offset or 0.0)
        y_hat = scipy.signal.lfilter(np.r_[np.zeros(k), m.b], np.r_[1.0, m.f], drive)
        return _criteria(n, n, k, np.diff((y_val - y_hat)[n + k :]), int(offset))

    return _grid(itertools.product(tuple(orders), tuple(nk)), scored)


def select(scores: Sequence[StructureScore], criterion: str = "mdl") -> StructureScore:
    """The structure of ``scores`` with the smallest ``criterion`` (``selstruc``).

    Parameters
    ----------
    scores
        Rows of :func:`arx_grid` or :func:`oe_grid`.
    criterion
        One of :data:`CRITERIA`; ties go to the fewer parameters.

    Returns
    -------
    StructureScore
        The chosen row.
    """
    if criterion not in CRITERIA:
        raise ValueError(f"unknown criterion {criterion!r}; choose one of {CRITERIA}")
    if not scores:
        raise ValueError("no structures to select from")
    return min(scores, key=lambda s: (getattr(s, criterion), s.params, s.nk))
