"""Tests of tasrobot.fidelity.ch5_design: the bisection and what Table 5.5-6 would need."""

from __future__ import annotations

import pytest

import thesis
from tasrobot.fidelity import ch5_design


def test_solve_finds_a_monotone_functions_crossing_and_says_when_there_is_none() -> None:
    assert ch5_design._solve(lambda s: s**3, 8.0, 0.0, 3.0) == pytest.approx(2.0, abs=1e-6)
    assert ch5_design._solve(lambda s: s**3, 100.0, 0.0, 3.0) is None


@pytest.mark.slow
def test_the_elbows_table_5_5_6_rise_needs_a_k_far_from_table_5_2_2() -> None:
    need = ch5_design.needed_plant("elbow")
    assert need["k"] < 0.5 * thesis.PLANTS["elbow"].k
