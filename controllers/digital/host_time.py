"""The host time model: what loop rate the 1987 host could keep for each law (§2.2a, §6.5).

One sample of a digital law on the host is: an ADIN per pot read, the law's arithmetic,
a DAOUT per seated joint (or a POSITN for a law that writes references). The I/O costs
are the host door's (:class:`twin.host.HostCosts`); the arithmetic is priced at the
8087's times the thesis gives in §6.5 (an addition ``thesis.SECTION_6_5_ADD_S``, a
multiplication ``thesis.SECTION_6_5_MUL_S``; a library flop at the mean of the two)::

    t_sample = n_adc·t_adc + n_dac·t_dac + adds·t_add + muls·t_mul + flops·(t_add + t_mul)/2

The shortest period the host can keep is ``t_sample``; the law's period must be at least
that (:func:`check_keepable`). ``modern`` prices the same work on a present-day PC
(:data:`MODERN`: a microsecond an I/O call, a nanosecond a flop) - every output that
uses it says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import thesis
from controllers.digital.law import Arithmetic, Law
from twin.host import HostCosts

__all__ = ["HostTimeModel", "LoopTiming", "HOST_1987", "MODERN", "check_keepable", "loop_timing"]


@dataclass(frozen=True)
class HostTimeModel:
    """Prices of the host's work (s)."""

    name: str
    add_s: float
    mul_s: float
    adc_s: float
    dac_s: float
    positn_s: float

    def costs(self) -> HostCosts:
        """The host door's :class:`twin.host.HostCosts` for this host."""
        return HostCosts(latch_write_s=self.positn_s / 3.0, adc_s=self.adc_s, dac_s=self.dac_s)

    def describe(self) -> str:
        """The line every output carries."""
        if self.name == "1987":
            return "host: the 1987 IBM PC (8088 + 8087), §2.2a and §6.5 timings"
        return "host: a modern PC (NOT the 1987 host: its loop rates are lifted)"


_DOOR = HostCosts()
#: The thesis's host: §6.5's 8087 and the host door's I/O costs.
HOST_1987 = HostTimeModel(
    "1987",
    thesis.SECTION_6_5_ADD_S,
    thesis.SECTION_6_5_MUL_S,
    _DOOR.adc_s,
    _DOOR.dac_s,
    _DOOR.positn_s,
)
#: A present-day PC with a fast I/O card.
MODERN = HostTimeModel("modern", 1e-9, 1e-9, 1e-6, 1e-6, 3e-6)


@dataclass(frozen=True)
class LoopTiming:
    """One law's sample on one host: its cost and the fastest rate it allows."""

    law: str
    host: str
    sample_s: float
    max_rate_hz: float
    period_s: float
    keepable: bool


def _sample_s(host: HostTimeModel, law: Law, n_adc: int) -> float:
    a: Arithmetic = law.arithmetic()
    io = n_adc * host.adc_s
    io += host.positn_s if law.writes_references else len(law.indices) * host.dac_s
    flops = a.additions * host.add_s + a.multiplications * host.mul_s
    return io + flops + a.library_flops * (host.add_s + host.mul_s) / 2.0


def loop_timing(law: Law, host: HostTimeModel = HOST_1987, n_adc: int = 3) -> LoopTiming:
    """The law's sample cost on ``host`` and whether its period can be kept.

    Parameters
    ----------
    law
        The law (its period and arithmetic).
    host
        The host time model.
    n_adc
        Pots read per sample.

    Returns
    -------
    LoopTiming
    """
    t = _sample_s(host, law, n_adc)
    return LoopTiming(law.name, host.name, t, 1.0 / t, law.period_s, t <= law.period_s)


def check_keepable(law: Law, host: HostTimeModel = HOST_1987, n_adc: int = 3) -> LoopTiming:
    """:func:`loop_timing`, raising ValueError when the host cannot keep the period."""
    timing = loop_timing(law, host, n_adc)
    if not timing.keepable:
        raise ValueError(
            f"period {law.period_s * 1e3:g} ms is shorter than the {timing.sample_s * 1e3:.2f} ms "
            f"the {host.name} host needs for one sample of {law.name} "
            f"(at most {timing.max_rate_hz:.0f} Hz; use a longer period or the modern host)"
        )
    return timing
