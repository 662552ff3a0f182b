"""A subspace state-space estimate beside the polynomial classes (MATLAB's ``n4sid``; §4.3
fits ARX only).

The estimate is N4SID as implemented by the ``nfoursid`` package (Verhaegen and
Verdult, *Filtering and System Identification*, 2007, the PO-MOESP family): the
innovation form ``x_{k+1} = A x_k + B u_k + K e_k``, ``y_k = C x_k + D u_k + e_k`` of
a chosen order, from ``num_block_rows`` block rows of the data's Hankel matrices. The
package gives no uncertainty; this module adds 95 % intervals on the coefficients of the
characteristic polynomial ``det(zI − A) = z^n + a1 z^(n−1) + … + an`` (the model's
poles, which do not depend on the state basis) by the delete-one-block jackknife over
:data:`JACKKNIFE_BLOCKS` contiguous blocks, with Student-t quantiles, and the same
jackknife's covariance of the transfer function's coefficients (its Bode band,
:func:`identification.frequency_response.drawn_band`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np
import scipy.signal
import scipy.stats

from identification import arx
from records import Record

__all__ = ["JACKKNIFE_BLOCKS", "SubspaceModel", "n4sid"]

#: Blocks of the delete-one-block jackknife of the pole polynomial.
JACKKNIFE_BLOCKS = 8


@dataclass(frozen=True)
class SubspaceModel(Record):
    """An N4SID estimate: (A, B, C, D), its pole polynomial with 95 % intervals, and its
    transfer function's coefficients ``[N, D after its leading 1]`` (ascending powers of
    z⁻¹) with their jackknife covariance (empty without intervals)."""

    order: int
    dt: float
    A: list[list[float]]
    B: list[list[float]]
    C: list[list[float]]
    D: list[list[float]]
    poly: list[float]
    poly_ci95: list[tuple[float, float]]
    tf_coefficients: list[float] = field(default_factory=list)
    tf_covariance: list[list[float]] = field(default_factory=list)

    def ss(self) -> control.StateSpace:
        """The input-output model as a discrete ``control.StateSpace``."""
        return control.ss(*(np.asarray(m) for m in (self.A, self.B, self.C, self.D)), self.dt)

    def response(self, coefficients: np.ndarray, z: np.ndarray) -> np.ndarray:
        """``N(z⁻¹)/D(z⁻¹)`` at the points ``z`` with ``coefficients`` (in
        :attr:`tf_coefficients`' layout) in place of the estimate's (the draws of a band).

        Parameters
        ----------
        coefficients
            ``[N, D after its leading 1]``, ascending powers of z⁻¹.
        z
            Complex points (``e^(jωT)`` for a frequency response).

        Returns
        -------
        numpy.ndarray
            The complex response at each point.
        """
        c, zi = np.asarray(coefficients, dtype=float), 1.0 / np.asarray(z)
        num, den = c[: self.order + 1], np.r_[1.0, c[self.order + 1 :]]
        return np.polyval(num[::-1], zi) / np.polyval(den[::-1], zi)

    def tf(self) -> control.TransferFunction:
        """The input-output model as a discrete ``control.TransferFunction``."""
        return control.tf(self.ss())


def _fit(u: np.ndarray, y: np.ndarray, order: int, block_rows: int):
    """(A, B, C, D) of the order-``order`` N4SID estimate of ``u`` → ``y``."""
    import pandas as pd
    from nfoursid.nfoursid import NFourSID

    frame = pd.DataFrame({"u": u, "y": y})
    sid = NFourSID(frame, output_columns=["y"], input_columns=["u"], num_block_rows=block_rows)
    sid.subspace_identification()
    model, _ = sid.system_identification(rank=order)
    return model.a, model.b, model.c, model.d


def _tf_vector(a, b, c, d) -> np.ndarray:
    """``[N, D after its leading 1]`` of ``G = N(z⁻¹)/D(z⁻¹)``, ascending powers of z⁻¹
    (independent of the state basis)."""
    num, den = scipy.signal.ss2tf(*(np.asarray(m, dtype=float) for m in (a, b, c, d)))
    return np.r_[num[0], den[1:] / den[0]]


def _pole_poly(a: np.ndarray) -> np.ndarray:
    """``a1..an`` of ``det(zI − A)``."""
    return np.real(np.poly(a))[1:]


def n4sid(
    u: np.ndarray,
    y: np.ndarray,
    dt: float,
    order: int,
    *,
    block_rows: int = 10,
    intervals: bool = True,
) -> SubspaceModel:
    """The N4SID estimate of ``order`` with jackknife intervals of its pole polynomial.

    Parameters
    ----------
    u, y
        Input and output records (equal length; codes or volts).
    dt
        Sampling interval (s).
    order
        State dimension (≥ 1).
    block_rows
        Block rows of the Hankel matrices (more than ``order``).
    intervals
        Compute the jackknife intervals (:data:`JACKKNIFE_BLOCKS` more fits); without,
        ``poly_ci95`` is empty.

    Returns
    -------
    SubspaceModel
        The state-space model and its pole polynomial with 95 % intervals.
    """
    u, y = arx.checked_records(u, y)
    if not 1 <= order < block_rows:
        raise ValueError(f"order must be at least 1 and below block_rows ({block_rows})")
    if u.size < JACKKNIFE_BLOCKS * 4 * block_rows:
        raise ValueError(f"too few samples ({u.size}) for {block_rows} block rows")
    mats = _fit(u, y, order, block_rows)
    full, vector = _pole_poly(mats[0]), _tf_vector(*mats)
    lists = [np.asarray(m, dtype=float).tolist() for m in mats]
    if not intervals:
        return SubspaceModel(order, float(dt), *lists, full.tolist(), [], vector.tolist())
    poly_ci, tf_cov = _jackknife(u, y, order, block_rows, full)
    return SubspaceModel(
        order, float(dt), *lists, full.tolist(), poly_ci, vector.tolist(), tf_cov.tolist()
    )


def _jackknife(
    u, y, order: int, block_rows: int, full: np.ndarray
) -> tuple[list[tuple[float, float]], np.ndarray]:
    """95 % intervals of the pole polynomial, and the covariance of the transfer
    function's coefficients, by the delete-one-block jackknife."""
    edges = np.linspace(0, u.size, JACKKNIFE_BLOCKS + 1).astype(int)
    polys, vectors = [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        keep = np.r_[0:lo, hi : u.size]
        mats = _fit(u[keep], y[keep], order, block_rows)
        polys.append(_pole_poly(mats[0]))
        vectors.append(_tf_vector(*mats))
    g = JACKKNIFE_BLOCKS
    reps = np.array(polys)
    std = np.sqrt((g - 1) / g * np.sum((reps - reps.mean(axis=0)) ** 2, axis=0))
    t = float(scipy.stats.t.ppf(0.975, g - 1))
    ci = [(float(v - t * s), float(v + t * s)) for v, s in zip(full, std, strict=True)]
    dev = np.array(vectors) - np.mean(vectors, axis=0)
    return ci, (g - 1) / g * dev.T @ dev
