"""Computed torque: the arm's inverse dynamics, through the motor, with a PD outer loop (§8.2b).

Paul (1981, the thesis's ref. [1]) and Spong, Hutchinson & Vidyasagar (2006, §8.5): the
law asks the model for the drive that gives a commanded acceleration, which a PD loop on
the joint error sets::

    q̈_cmd = Kp (r − q) − Kd q̇                       (a step reference: q̇_d = q̈_d = 0)
    v = V(q, q̇, q̈_cmd),  clipped to ±Q

``V`` is the inverse dynamics mapped to armature volts by the DC motor (eqs 4.1-2, 4.1-3;
:meth:`twin.dynamics.ArmDynamics.voltages` from the MJCF, in radians), or, on a linear
plant ``k/(s(τs + 1))``, its exact inverse ``v = (τ q̈ + q̇)/k`` (pot volts). The gains
make the error obey ``ë + Kd ė + Kp e = 0``: ``Kp = ω²``, ``Kd = 2ζω``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from controllers.digital.independent import NEWTON_EULER_FLOPS
from controllers.digital.law import Arithmetic, Law, RateFilter

__all__ = ["ComputedTorqueLaw", "linear_inverse"]

Inverse = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def linear_inverse(k: tuple[float, ...], tau_s: tuple[float, ...]) -> Inverse:
    """The inverse of ``k/(s(τs+1))`` per joint: ``v = (τ q̈ + q̇)/k`` (pot volts in).

    Parameters
    ----------
    k, tau_s
        Three velocity constants (1/s) and time constants (s).

    Returns
    -------
    callable
        ``inverse(y, ẏ, ÿ) -> armature volts``.
    """
    k_a, tau_a = np.asarray(k, dtype=float), np.asarray(tau_s, dtype=float)

    def inverse(y: np.ndarray, yd: np.ndarray, ydd: np.ndarray) -> np.ndarray:
        return (tau_a * ydd + yd) / k_a

    return inverse


class ComputedTorqueLaw(Law):
    """Computed torque on the driven joints (the others' accelerations commanded zero).

    Parameters
    ----------
    joints
        The driven DC joints.
    period_s
        Sample period (s).
    inverse
        ``inverse(q, q̇, q̈) -> armature volts`` (three joints, in the units of ``scale``).
    wn_rad_s, zeta
        The error dynamics' natural frequency (rad/s) and damping.
    scale
        Pot volts per unit of ``inverse``'s angle (V/rad for the MJCF's model, 1 for a
        pot-volt linear model), and the angle of 0 V (``offset``).
    filter_s
        The rate filter's time constant (s).
    """

    name = "computed_torque"

    def __init__(
        self,
        joints: tuple[str, ...],
        period_s: float,
        inverse: Inverse,
        *,
        wn_rad_s: float,
        zeta: float = 1.0,
        scale: np.ndarray | None = None,
        offset: np.ndarray | None = None,
        filter_s: float = 0.02,
        model_flops: int = NEWTON_EULER_FLOPS,
    ):
        super().__init__(joints, period_s)
        if not (wn_rad_s > 0 and zeta > 0):
            raise ValueError("wn_rad_s and zeta must be > 0")
        self.kp, self.kd = wn_rad_s**2, 2.0 * zeta * wn_rad_s
        self.inverse = inverse
        self.scale = np.ones(3) if scale is None else np.asarray(scale, dtype=float)
        self.offset = np.zeros(3) if offset is None else np.asarray(offset, dtype=float)
        self.rates = [RateFilter(self.period_s, filter_s) for _ in range(3)]
        self.model_flops = model_flops

    def reset(self, pots_v: np.ndarray, references_v: np.ndarray) -> None:
        """Rate filters at rest at the pots."""
        for i in range(3):
            self.rates[i].reset(float(pots_v[i]))

    def update(self, references_v: np.ndarray, pots_v: np.ndarray) -> np.ndarray:
        """One sample: PD acceleration command, inverse dynamics, saturation."""
        y = np.asarray(pots_v, dtype=float)
        yd = np.array([self.rates[i].update(float(y[i])) for i in range(3)])
        ydd = np.zeros(3)
        for i in self.indices:
            ydd[i] = self.kp * (references_v[i] - y[i]) - self.kd * yd[i]
        q = self.offset + y / self.scale
        v = self.inverse(q, yd / self.scale, ydd / self.scale)
        out = np.zeros(3)
        for i in self.indices:
            out[i] = self.clip(float(v[i]), i)
        return out

    def arithmetic(self) -> Arithmetic:
        """Three rate filters, the PD (4 additions, 2 multiplications per driven joint),
        the scaling (9 multiplications, 3 additions) and the inverse dynamics."""
        n = len(self.indices)
        rates = RateFilter.ARITHMETIC
        return Arithmetic(
            3 * rates.additions + 4 * n + 3,
            3 * rates.multiplications + 2 * n + 9,
            self.model_flops,
        )
