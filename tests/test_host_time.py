"""The host time model: §6.5's prices reproduce §6.5's command-set time; the check fires."""

from __future__ import annotations

import pytest

import thesis
from controllers.digital.host_time import HOST_1987, MODERN, check_keepable, loop_timing
from controllers.digital.lag_law import LagLaw
from controllers.digital.law import Arithmetic, Law


def test_section_6_5s_own_example_costs_its_stated_time():
    """9 additions and about 15 multiplications: 'about 549 microseconds' (§6.5)."""
    t = 9 * HOST_1987.add_s + 15 * HOST_1987.mul_s
    assert t == pytest.approx(thesis.SECTION_6_5_COMMAND_SET_S, rel=0.02)


class _Heavy(Law):
    name = "heavy"

    def arithmetic(self) -> Arithmetic:
        return Arithmetic(additions=500, multiplications=500)


def test_a_period_the_host_cannot_keep_is_refused_and_a_modern_host_keeps_it():
    heavy = _Heavy(("body",), 0.005)
    timing = loop_timing(heavy)
    assert timing.sample_s == pytest.approx(3 * 50e-6 + 50e-6 + 500 * 21e-6 + 500 * 24e-6)
    with pytest.raises(ValueError, match="shorter than"):
        check_keepable(heavy)
    assert check_keepable(heavy, MODERN).keepable
    assert check_keepable(LagLaw(("body",), 0.005)).keepable
    assert "NOT the 1987 host" in MODERN.describe() and "1987" in HOST_1987.describe()
