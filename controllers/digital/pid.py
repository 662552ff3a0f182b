"""PID with a filtered derivative and anti-windup, per DC joint (thesis §8.2b: "PID control").

The discrete PID of Åström & Hägglund, *Advanced PID Control* (2006), §3.5 and §13.3,
with the integral by backward differences, the derivative filtered (time constant
``Tf = Td/N``) and acting on the error, and integration clamped while the output is
saturated in the error's direction (conditional integration, §3.5)::

    e_k = r_k − y_k
    I_k = I_{k−1} + Ki T e_k          (skipped when v_{k−1} is saturated and e_k pushes on)
    D_k = a D_{k−1} + b (e_k − e_{k−1}),   a = Tf/(Tf + T),  b = Kd/(Tf + T)
    v_k = clip(Kp e_k + I_k + D_k, −Q, +Q)

so that, unsaturated, ``C(z) = Kp + Ki T z/(z − 1) + b (z − 1)/(z − a)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.digital.law import Arithmetic, Law

__all__ = ["PidGains", "PidLaw"]


@dataclass(frozen=True)
class PidGains:
    """One joint's PID: Kp (V/V), Ki (V/(V·s)), Kd (V·s/V), derivative filter Tf (s).

    The gains may be negative (a wiring with the sign reversed, which
    :func:`controllers.digital.pidtune.closed_loop_radius` finds unstable)."""

    kp: float
    ki: float
    kd: float
    tf_s: float

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd", "tf_s"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"PID {name} must be a finite number, got {getattr(self, name)}")
        if not self.tf_s >= 0.0:
            raise ValueError(f"PID tf_s must be >= 0 s, got {self.tf_s}")


class PidLaw(Law):
    """PID on each driven joint.

    Parameters
    ----------
    gains
        One :class:`PidGains` per driven joint, by joint name.
    period_s
        Sample period T (s).
    """

    name = "pid"

    def __init__(self, gains: dict[str, PidGains], period_s: float):
        super().__init__(tuple(gains), period_s)
        self.gains = {self.joints.index(j): g for j, g in gains.items()}
        self.integral = np.zeros(3)
        self.derivative = np.zeros(3)
        self.error = np.zeros(3)
        self.output = np.zeros(3)

    def reset(self, pots_v: np.ndarray, references_v: np.ndarray) -> None:
        """Integrator and filter discharged, the error of the held signals remembered."""
        self.integral[:] = 0.0
        self.derivative[:] = 0.0
        self.error[:] = np.asarray(references_v) - np.asarray(pots_v)
        self.output[:] = 0.0

    def update(self, references_v: np.ndarray, pots_v: np.ndarray) -> np.ndarray:
        """One sample of every driven joint's PID (V in, armature V out)."""
        t = self.period_s
        out = np.zeros(3)
        for k, i in enumerate(self.indices):
            g = self.gains[k]
            e = references_v[i] - pots_v[i]
            v_last = self.output[i]
            pushing = (v_last >= self.clip(1e9, i) and e > 0) or (
                v_last <= self.clip(-1e9, i) and e < 0
            )
            if not pushing:
                self.integral[i] += g.ki * t * e
            a = g.tf_s / (g.tf_s + t)
            b = g.kd / (g.tf_s + t)
            self.derivative[i] = a * self.derivative[i] + b * (e - self.error[i])
            self.error[i] = e
            out[i] = self.clip(g.kp * e + self.integral[i] + self.derivative[i], i)
            self.output[i] = out[i]
        return out

    def arithmetic(self) -> Arithmetic:
        """Per joint: 6 additions, 6 multiplications (2 of them a division), 4 comparisons."""
        n = len(self.indices)
        return Arithmetic(additions=10 * n, multiplications=8 * n)
