"""The laws' common parts: the rate filter against its closed form, the checks."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.digital.law import SATURATION_V, Law, RateFilter, check_period, joint_index


def test_rate_filter_on_a_ramp_approaches_the_slope_as_its_closed_form():
    t, tf = 0.01, 0.05
    f = RateFilter(t, tf)
    f.reset(0.0)
    a = tf / (tf + t)
    rates = [f.update(2.0 * t * (k + 1)) for k in range(40)]
    expected = [2.0 * (1 - a ** (k + 1)) for k in range(40)]
    assert np.allclose(rates, expected, rtol=1e-12)


def test_checks_name_the_value():
    with pytest.raises(ValueError, match="period_s"):
        check_period(0.0)
    with pytest.raises(ValueError, match="joint"):
        joint_index("wrist")
    with pytest.raises(ValueError, match="at least one"):
        Law((), 0.01)
    assert Law.clip(100.0, 0) == SATURATION_V[0][0]
    assert Law.clip(-100.0, 0) == -SATURATION_V[0][1]
