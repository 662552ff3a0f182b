"""Tests of tasrobot.fidelity.ch5: eqs 5.1-2a/b against a model with no zeros."""

from __future__ import annotations

import control
import numpy as np
import pytest

import thesis
from tasrobot.fidelity import ch5


def test_eqs_5_1_2_hold_on_the_exact_zoh_of_a_plant_without_zeros(monkeypatch) -> None:
    """The ZOH of k/(s (s/a2 + 1)(s/a3 + 1)) has b2 = b1 = 0: both conditions vanish."""
    dt, a2, a3 = thesis.EQ_4_7_CONVERSION_DT_S, 1 / 0.02145, 1 / 0.05192
    gs = control.tf([0.185 * a2 * a3], np.polymul([1, 0], np.polymul([1, a2], [1, a3])))
    gz = control.c2d(gs, dt, "zoh")
    num = np.asarray(gz.num[0][0], dtype=float)
    poles = np.sort(np.roots(np.asarray(gz.den[0][0], dtype=float)).real)[::-1]
    fake = thesis.DiscreteModel(tuple(num[-3:]), tuple(poles))
    monkeypatch.setattr(ch5.thesis, "EQ_4_7_DISCRETE", {"body": fake})
    first, second = ch5.eq_5_1_2("body")
    assert first == pytest.approx(0.0, abs=1e-9) and second == pytest.approx(0.0, abs=1e-9)
    printed, _ = ch5.eq_5_1_2(
        "body", printed=True
    )  # a2, a3 swapped: docs/thesis-errata.md#eq-5-1-2a
    assert abs(printed) > 1.0


@pytest.mark.parametrize("joint", thesis.DC_JOINTS)
def test_eqs_5_1_2_do_not_vanish_on_the_thesis_models(joint) -> None:
    first, second = ch5.eq_5_1_2(joint)
    assert 0 < abs(first) and 0 < abs(second)
