"""Decentralized independent-joint control with gravity compensation (thesis §8.2b).

Vukobratović and Stokić's decentralized control (Vukobratović & Potkonjak 1985, the
thesis's ref. [5]; Spong, Hutchinson & Vidyasagar, *Robot Modeling and Control*, 2006,
§8.3 "independent joint control"): each joint has its own PD loop designed on its own
model, and the coupling the local loops cannot see is removed where the model knows it,
here gravity (:meth:`twin.dynamics.ArmDynamics.gravity_voltages`, from the MJCF)::

    e_k = r_k − y_k,   ẏ_k = the filtered rate of y (law.RateFilter)
    v_k = clip(Kp e_k − Kd ẏ_k + g(y_k), −Q, +Q)

On the joint's model ``k/(s(τ s + 1))`` (the dominant poles of eqs 5.2-9..11, τ the larger
time constant) the gains place the closed loop's poles at ``s² + 2ζω s + ω² = 0``:
``Kp = τ ω²/k``, ``Kd = (2ζωτ − 1)/k`` (floored at 0).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from controllers.digital.law import Arithmetic, Law, RateFilter

__all__ = ["IndependentLaw", "pd_gains"]


def pd_gains(k: float, tau_s: float, wn_rad_s: float, zeta: float) -> tuple[float, float]:
    """PD gains placing ``k/(s(τs+1))``'s loop at (ω, ζ).

    Parameters
    ----------
    k, tau_s
        Velocity constant (1/s) and time constant (s).
    wn_rad_s, zeta
        Natural frequency (rad/s) and damping ratio of the closed loop.

    Returns
    -------
    tuple of float
        ``(Kp, Kd)`` in V/V and V·s/V.
    """
    if not (k > 0 and tau_s > 0 and wn_rad_s > 0 and zeta > 0):
        raise ValueError("k, tau_s, wn_rad_s and zeta must all be > 0")
    return tau_s * wn_rad_s**2 / k, max(0.0, (2.0 * zeta * wn_rad_s * tau_s - 1.0) / k)


class IndependentLaw(Law):
    """PD per joint with gravity compensation.

    Parameters
    ----------
    gains
        ``(Kp, Kd)`` per driven joint, by name.
    period_s
        Sample period (s).
    gravity
        ``gravity(pots_v) -> armature volts`` holding the arm (three values), or None.
    filter_s
        The rate filter's time constant (s).
    """

    name = "independent"

    def __init__(
        self,
        gains: dict[str, tuple[float, float]],
        period_s: float,
        gravity: Callable[[np.ndarray], np.ndarray] | None = None,
        filter_s: float = 0.02,
    ):
        super().__init__(tuple(gains), period_s)
        self.gains = [gains[j] for j in self.joints]
        self.gravity = gravity
        self.rates = [RateFilter(self.period_s, filter_s) for _ in range(3)]

    def reset(self, pots_v: np.ndarray, references_v: np.ndarray) -> None:
        """Rate filters at rest at the pots."""
        for i in range(3):
            self.rates[i].reset(float(pots_v[i]))

    def update(self, references_v: np.ndarray, pots_v: np.ndarray) -> np.ndarray:
        """One sample of every driven joint's PD plus gravity (V in, armature V out)."""
        g = self.gravity(pots_v) if self.gravity is not None else np.zeros(3)
        out = np.zeros(3)
        for (kp, kd), i in zip(self.gains, self.indices, strict=True):
            rate = self.rates[i].update(float(pots_v[i]))
            out[i] = self.clip(kp * (references_v[i] - pots_v[i]) - kd * rate + g[i], i)
        return out

    def arithmetic(self) -> Arithmetic:
        """Per joint: PD 4 additions, 2 multiplications, the rate filter; gravity: the
        MJCF's inverse dynamics at rest (priced as a recursive Newton-Euler pass)."""
        n = len(self.indices)
        per = Arithmetic(additions=6, multiplications=2) + RateFilter.ARITHMETIC
        own = Arithmetic(per.additions * n, per.multiplications * n)
        return own + Arithmetic(0, 0, NEWTON_EULER_FLOPS if self.gravity is not None else 0)


#: Floating-point operations of one recursive Newton-Euler pass of a three-link arm
#: (Luh, Walker & Paul 1980: about 150 n multiplications and 131 n additions, n = 3).
NEWTON_EULER_FLOPS = (150 + 131) * 3
