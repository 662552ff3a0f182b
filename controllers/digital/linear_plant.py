"""A law on the linear plants of eqs 5.2-9..11, sample by sample (the comparison's model row).

Each DC joint is its identified plant ``G(s) = k/(s(Ta s + 1)(Tb s + 1))`` (armature volts
to pot volts), held over the period by the DAC's zero-order hold (eq. 4.3-1) and so exactly
``x_{k+1} = Φ x_k + Γ u_k``, ``y_k = C x_k`` (:func:`scipy.signal.cont2discrete`). The
law reads ``y_k`` and its drive is applied at once (the host's computing time is a small
part of the period, docs/decisions.md#digital-seat). No saturation other than the law's
own clip, no friction, no gravity: the linear reference against which the twin's runs
are read, and against which the laws' implementations are checked (tests, python-control).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy.signal import cont2discrete

from controllers.digital.law import Law
from thesis import DC_JOINTS

__all__ = ["LinearRun", "simulate_linear"]


@dataclass(frozen=True)
class LinearRun:
    """Samples of a law on the linear plants: times (s), pots and drives (V, n×3)."""

    times_s: np.ndarray
    pots_v: np.ndarray
    drive_v: np.ndarray


def _discrete(plant: control.TransferFunction, period_s: float):
    ss = control.tf2ss(plant)
    phi, gam, c, _, _ = cont2discrete((ss.A, ss.B, ss.C, ss.D), period_s, method="zoh")
    return phi, gam[:, 0], c[0]


def simulate_linear(
    law: Law,
    plants: dict[str, control.TransferFunction],
    references_v: tuple[float, float, float],
    n: int,
    *,
    start_v: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> LinearRun:
    """Run ``law`` for ``n`` samples on ``plants`` (one per driven joint), from rest.

    Parameters
    ----------
    law
        The law (its period is the sample period).
    plants
        Continuous plants by joint name, armature V to pot V.
    references_v
        The three references (V) from sample 0 on.
    n
        Samples.
    start_v
        The pots at rest (V); the references before the run.

    Returns
    -------
    LinearRun
    """
    t = law.period_s
    models = {j: _discrete(plants[j], t) for j in law.joints}
    states = {j: np.zeros(m[0].shape[0]) for j, m in models.items()}
    y = np.asarray(start_v, dtype=float).copy()
    law.reset(y.copy(), np.asarray(start_v, dtype=float))
    refs = np.asarray(references_v, dtype=float)
    pots, drives = np.zeros((n, 3)), np.zeros((n, 3))
    for k in range(n):
        for j, (_, _, c) in models.items():
            y[DC_JOINTS.index(j)] = start_v[DC_JOINTS.index(j)] + float(c @ states[j])
        v = law.update(refs, y.copy())
        pots[k], drives[k] = y, v
        for j, (phi, gam, _) in models.items():
            states[j] = phi @ states[j] + gam * v[DC_JOINTS.index(j)]
    return LinearRun(np.arange(n) * t, pots, drives)
