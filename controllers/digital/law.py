"""What every host control law is: its ports, state, period and arithmetic (thesis §8.2b).

A law runs on the host once per sample period ``T``. It reads the three DC pots (volts,
from the ADC's codes, §2.2a) and the three references (volts, the scale of the joint
DACs), and returns three armature voltages: what the power stage should put on each
motor. :mod:`controllers.digital.seat` turns a seated joint's voltage into a Lab Master
DAC code through the identification path's gain (``v_dac = v_a / G_id``,
docs/decisions.md#digital-seat); a joint the law does not drive keeps its analog servo.

Every law declares its arithmetic per sample (:class:`Arithmetic`: additions,
multiplications and divisions, counted from its equations): the host time model
(:mod:`controllers.digital.host_time`) prices them at the 8087's times of §6.5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import thesis
from thesis import DC_JOINTS

__all__ = ["Arithmetic", "LAW_NAMES", "Law", "SATURATION_V", "check_period", "joint_index"]

#: The laws of the catalogue (:mod:`controllers.digital.laws`), the reference row first.
LAW_NAMES = (
    "lag",
    "lag_host",
    "pid",
    "independent",
    "computed_torque",
    "resolved_rate",
    "self_tuning",
)

#: The power stage's saturations (+Q, |−Q|) of Table 5.2-2, per DC joint (V).
SATURATION_V = tuple((thesis.SATURATION_V[j].pos, thesis.SATURATION_V[j].neg) for j in DC_JOINTS)


@dataclass(frozen=True)
class Arithmetic:
    """Floating-point operations one sample of a law costs (a division counts as two
    multiplications on the 8087's timing, a comparison as an addition)."""

    additions: int
    multiplications: int
    #: Matrix work done in a library call (inverse dynamics, a Jacobian), priced as
    #: this many additions and multiplications each.
    library_flops: int = 0

    def __add__(self, other: Arithmetic) -> Arithmetic:
        return Arithmetic(
            self.additions + other.additions,
            self.multiplications + other.multiplications,
            self.library_flops + other.library_flops,
        )


def joint_index(joint: str) -> int:
    """Index 0..2 of a DC joint's name (ValueError naming the choices otherwise)."""
    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    return DC_JOINTS.index(joint)


def check_period(period_s: float) -> float:
    """A sample period in seconds, finite and in 0.1 ms .. 1 s (ValueError otherwise)."""
    period_s = float(period_s)
    if not (np.isfinite(period_s) and 1e-4 <= period_s <= 1.0):
        raise ValueError(f"period_s must be in 0.0001..1 s, got {period_s}")
    return period_s


class Law:
    """Base of the host laws: ``reset`` once, then ``update`` every period.

    Subclasses set :attr:`name`, :attr:`joints` (the DC joints whose drive they compute;
    the others' outputs are ignored) and implement :meth:`reset`, :meth:`update` and
    :meth:`arithmetic`.
    """

    name = "law"
    #: The law writes joint references (POSITN) instead of armature drives.
    writes_references = False

    def __init__(self, joints: tuple[str, ...], period_s: float):
        if not joints:
            raise ValueError("a law drives at least one DC joint")
        self.joints = tuple(joints)
        self.indices = tuple(joint_index(j) for j in self.joints)
        self.period_s = check_period(period_s)

    def reset(self, pots_v: np.ndarray, references_v: np.ndarray) -> None:
        """Start from rest at ``pots_v`` with ``references_v`` held (V)."""
        raise NotImplementedError

    def update(self, references_v: np.ndarray, pots_v: np.ndarray) -> np.ndarray:
        """One sample: the references and pots (V) in, three armature voltages (V) out."""
        raise NotImplementedError

    def arithmetic(self) -> Arithmetic:
        """The floating-point operations of one :meth:`update`."""
        raise NotImplementedError

    @staticmethod
    def clip(v: float, i: int) -> float:
        """``v`` clipped to joint ``i``'s power-stage saturation (Table 5.2-2)."""
        qp, qn = SATURATION_V[i]
        return qp if v > qp else (-qn if v < -qn else v)


class RateFilter:
    """A joint rate from successive pot samples: the backward difference through a
    first-order filter, ``ẏ_k = a ẏ_{k−1} + (1 − a)(y_k − y_{k−1})/T``, ``a = Tf/(Tf + T)``
    (the derivative filter of Åström & Wittenmark, *Computer-Controlled Systems*, §8.3,
    discretised by backward differences).

    Parameters
    ----------
    period_s, filter_s
        Sample period T and filter time constant Tf (s, Tf >= 0).
    """

    def __init__(self, period_s: float, filter_s: float):
        if not (np.isfinite(filter_s) and filter_s >= 0.0):
            raise ValueError(f"filter_s must be a finite number >= 0, got {filter_s}")
        self.a = filter_s / (filter_s + period_s)
        self.gain = (1.0 - self.a) / period_s
        self.last = 0.0
        self.rate = 0.0

    def reset(self, y: float) -> None:
        """Start at rest at ``y``."""
        self.last = float(y)
        self.rate = 0.0

    def update(self, y: float) -> float:
        """The filtered rate after sample ``y`` (units of y per second)."""
        self.rate = self.a * self.rate + self.gain * (y - self.last)
        self.last = y
        return self.rate

    ARITHMETIC = Arithmetic(additions=2, multiplications=2)
