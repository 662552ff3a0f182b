"""Tests of tasrobot.fidelity.ch6: Table 6.4-1's two-point peaks and §6.2's end conditions."""

from __future__ import annotations

import math

import pytest

from tasrobot.fidelity import ch6


def test_two_point_peaks_are_the_quintics_exact_ones() -> None:
    """x = 10s^3 - 15s^4 + 6s^5: x' peaks at s = 1/2, x'' at s = (1 - 1/sqrt(3))/2."""
    tv, ta = ch6.two_point_peaks()
    assert tv == pytest.approx(0.5, abs=1e-4)
    assert ta == pytest.approx(0.5 * (1 - 1 / math.sqrt(3)), abs=1e-4)


@pytest.mark.parametrize("n", [2, 7])
def test_sections_start_and_end_at_rest(n) -> None:
    assert ch6.end_rates(n) < 1e-9
