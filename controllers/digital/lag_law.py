"""The analog board's lag loop as a host law: the reference row, computed digitally (ch. 5).

Per joint, with the board's components (Table 5.5-1's gain A, Table 5.2-2's saturation Q,
Table 5.5-4's network), the equations of :mod:`twin.analog_board`'s servo channel,
evaluated every host period T on the ADC's pot reading::

    e_k = r_k − y_k                                  (5.2-1)
    u_k = clip(A e_k, −Q, +Q)                        (5.2-2)
    w_k = (T1/T2) u_k + (1 − T1/T2) x_k              (3.1a-2), zero-order-hold exact
    x_{k+1} = a x_k + (1 − a) u_k,  a = exp(−T/T2)
    v_k = clip(w_k, −Q, +Q)

With the identification path's gain between the DAC and the power stage, this is the
lag network moved from the board into the host: ``tasrobot control`` and the Gymnasium
environment check that it reproduces the board's step.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.digital.law import Arithmetic, Law
from twin.analog_board import DEFAULT_GAINS, DEFAULT_LAG_S

__all__ = ["LagLaw"]


class LagLaw(Law):
    """The lag loop of ch. 5 on the host.

    Parameters
    ----------
    joints
        The DC joints it drives.
    period_s
        Sample period T (s).
    gains, lags_s
        Per joint (all three) amplifier gain A and ``(T1, T2)`` (s); default the thesis's.
    """

    name = "lag_host"

    def __init__(
        self,
        joints: tuple[str, ...],
        period_s: float,
        gains: tuple[float, float, float] = DEFAULT_GAINS,
        lags_s: tuple[tuple[float, float], ...] = DEFAULT_LAG_S,
    ):
        super().__init__(joints, period_s)
        self.gains = tuple(float(g) for g in gains)
        self.ratio = tuple(t1 / t2 for t1, t2 in lags_s)
        self.a = tuple(math.exp(-self.period_s / t2) for _, t2 in lags_s)
        self.state = np.zeros(3)

    def reset(self, pots_v: np.ndarray, references_v: np.ndarray) -> None:
        """The lag capacitor charged to its steady state for the held signals."""
        for i in range(3):
            self.state[i] = self.clip(self.gains[i] * (references_v[i] - pots_v[i]), i)

    def update(self, references_v: np.ndarray, pots_v: np.ndarray) -> np.ndarray:
        """One sample of every driven joint's lag loop (V in, armature V out)."""
        out = np.zeros(3)
        for i in self.indices:
            u = self.clip(self.gains[i] * (references_v[i] - pots_v[i]), i)
            x = self.state[i]
            r = self.ratio[i]
            out[i] = self.clip(r * u + (1.0 - r) * x, i)
            self.state[i] = self.a[i] * x + (1.0 - self.a[i]) * u
        return out

    def arithmetic(self) -> Arithmetic:
        """Per joint: 1 subtraction, 5 multiplications, 3 additions, 4 comparisons."""
        n = len(self.indices)
        return Arithmetic(additions=8 * n, multiplications=5 * n)
