"""Tests of lab.open_loop: the step response against scipy's simulation of the same plant,
the ramp and transient fits recovering a known plant, k's definition."""

import math

import numpy as np
import pytest
import scipy.signal

from lab.open_loop import fit_ramp, fit_transient, step_response, velocity_constant

K, Q, T3, T4 = 0.185, 12.0, 0.0215, 0.0519  # a body-like plant and drive


def _simulated(t: np.ndarray) -> np.ndarray:
    """k/(s(T3 s+1)(T4 s+1)) driven by Q from rest, by scipy.signal.lsim."""
    den = np.polymul([T3 * T4, T3 + T4, 1.0], [1.0, 0.0])
    _, y, _ = scipy.signal.lsim(([K], den), np.full(t.size, Q), t)
    return y


def test_step_response_is_the_plants_response():
    t = np.linspace(0.0, 1.0, 2001)
    assert step_response(t, K, Q, T3, T4) == pytest.approx(_simulated(t), abs=1e-6)
    equal = step_response(t, K, Q, 0.03, 0.03)  # the double pole's limit
    assert equal == pytest.approx(step_response(t, K, Q, 0.03, 0.03 * (1 + 1e-6)), abs=1e-6)
    with pytest.raises(ValueError, match="positive"):
        step_response(t, K, Q, 0.0, T4)


def test_the_fits_recover_the_plant():
    t = np.arange(0.0, 2.0, 0.001)
    y = 0.4 + _simulated(t)
    ramp = fit_ramp(t, y, 0.5)
    assert ramp.samples == int(np.sum(t >= 0.5))
    assert ramp.slope_v_per_s == pytest.approx(K * Q, rel=1e-6)
    assert ramp.intercept_v == pytest.approx(0.4 - K * Q * (T3 + T4), abs=1e-5)
    tr = fit_transient(t, y, Q, ramp)
    assert (tr.t3_s, tr.t4_s) == pytest.approx((T3, T4), rel=1e-3)
    assert tr.dead_time_s == 0.0 and tr.rms_v < 1e-4
    late = fit_transient(np.r_[t, t[-1] + 0.001], np.r_[0.4, y], Q, ramp, fit_dead_time=True)
    assert 0.0 <= late.dead_time_s <= 0.2


def test_velocity_constant_and_short_records():
    assert velocity_constant(-2.4, -12.0) == pytest.approx(0.2, rel=1e-15)
    assert math.isnan(velocity_constant(2.4, 0.0))
    assert math.isnan(velocity_constant(math.nan, 12.0))
    few = fit_ramp(np.array([0.0, 0.1]), np.array([0.0, 1.0]), 0.05)
    assert few.samples == 1 and math.isnan(few.slope_v_per_s)
