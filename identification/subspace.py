"""A subspace state-space estimate beside the polynomial classes (MATLAB's ``n4sid``; §4.3
fits ARX only).

The estimate is N4SID as implemented by the ``nfoursid`` package (Verhaegen and
Verdult, *Filtering and System Identification*, 2007, the PO-MOESP family): the
innovation form ``x_{k+1} = A x_k + B u_k + K e_k``, ``y_k = C x_k + D u_k + e_k`` of
a chosen order, from ``num_block_rows`` block rows of the data's Hankel matrices. The
package gives no uncertainty; this module adds 95 % intervals on the coefficients of the
characteristic polynomial ``det(zI − A) = z^n + a1 z^(n−1) + … + an`` (the model's
poles, which do not depend on the state basis) by the delete-one-block jackknife over
:data:`JACKKNIFE_BLOCKS` contiguous blocks, with Student-t quantiles.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.stats

from records import Record

__all__ = ["JACKKNIFE_BLOCKS", "SubspaceModel", "n4sid"]

#: Blocks of the delete-one-block jackknife of the pole polynomial.
JACKKNIFE_BLOCKS = 8


@dataclass(frozen=True)
class SubspaceModel(Record):
    """An N4SID estimate: (A, B, C, D) and its pole polynomial with 95 % intervals."""

    order: int
    dt: float
    A: list[list[float]]
    B: list[list[float]]
    C: list[list[float]]
    D: list[list[float]]
    poly: list[float]
    poly_ci95: list[tuple[float, float]]

    def ss(self) -> control.StateSpace:
        """The input-output model as a discrete ``control.StateSpace``."""
        return control.ss(*(np.asarray(m) for m in (self.A, self.B, self.C, self.D)), self.dt)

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
    u, y = (np.asarray(v, dtype=float) for v in (u, y))
    if u.shape != y.shape or u.ndim != 1 or not np.all(np.isfinite(u) & np.isfinite(y)):
        raise ValueError("u and y must be finite 1-D records of equal length")
    if not 1 <= order < block_rows:
        raise ValueError(f"order must be at least 1 and below block_rows ({block_rows})")
    if u.size < JACKKNIFE_BLOCKS * 4 * block_rows:
        raise ValueError(f"too few samples ({u.size}) for {block_rows} block rows")
    a, b, c, d = _fit(u, y, order, block_rows)
    full = _pole_poly(a)
    mats = (np.asarray(m, dtype=float).tolist() for m in (a, b, c, d))
    if not intervals:
        return SubspaceModel(order, float(dt), *mats, full.tolist(), [])
    return SubspaceModel(
        order, float(dt), *mats, full.tolist(), _jackknife(u, y, order, block_rows, full)
    )


def _jackknife(u, y, order: int, block_rows: int, full: np.ndarray) -> list[tuple[float, float]]:
    """95 % intervals of the pole polynomial by the delete-one-block jackknife."""
    edges = np.linspace(0, u.size, JACKKNIFE_BLOCKS + 1).astype(int)
    leave_out = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        keep = np.r_[0:lo, hi : u.size]
        leave_out.append(_pole_poly(_fit(u[keep], y[keep], order, block_rows)[0]))
    reps = np.array(leave_out)
    g = JACKKNIFE_BLOCKS
    std = np.sqrt((g - 1) / g * np.sum((reps - reps.mean(axis=0)) ** 2, axis=0))
    t = float(scipy.stats.t.ppf(0.975, g - 1))
    return [(float(v - t * s), float(v + t * s)) for v, s in zip(full, std, strict=True)]
