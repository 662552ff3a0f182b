"""Tests for controllers.compensation.inertia (§5.6): bilinear discretisation and the inertia
claim."""

import control
import numpy as np
import pytest

from controllers.compensation.inertia import (
    claim_holds,
    discrete_lag,
    discrete_plant,
    inertia_comparison,
    simulate_discrete_step,
)
from controllers.compensation.plants import thesis_joint


def test_bilinear_lag_matches_formula():
    t1, t2, dt = 0.47, 1.0, 0.05
    gz = discrete_lag(t1, t2, dt)
    # Tustin: s = (2/T)(z-1)/(z+1) -> ((2T1/T + 1) z + (1 - 2T1/T)) / ((2T2/T + 1) z + (1 - 2T2/T))
    a1, b1 = 2 * t1 / dt, 2 * t2 / dt
    num = np.array([a1 + 1, 1 - a1]) / (b1 + 1)
    den = np.array([b1 + 1, 1 - b1]) / (b1 + 1)
    assert np.asarray(gz.num[0][0]) == pytest.approx(num, rel=1e-12)
    assert np.asarray(gz.den[0][0]) == pytest.approx(den, rel=1e-12)
    assert gz.dt == dt


def test_discrete_loop_matches_control_in_linear_region():
    j = thesis_joint("body")
    plant = discrete_plant("max")
    t, y, _ = simulate_discrete_step(plant, j, step_v=0.01, duration_s=3.0)
    cl = control.feedback(j.gain * discrete_lag(j.t1_s, j.t2_s) * plant, 1)
    _, yr = control.step_response(0.01 * cl, t)
    assert np.max(np.abs(y - yr)) < 1e-9


def test_nominal_discrete_close_to_continuous_table():
    # ZOH-sampled eq 5.2-9 at 0.05 s; the discrete loop is slightly less damped
    c = inertia_comparison()
    assert c.compensated["nominal"].rise_time_s == pytest.approx(2.82, rel=0.05)


def test_compensator_reduces_inertia_effect():
    c = inertia_comparison()
    vc, vu = c.variation("compensated"), c.variation("uncompensated")
    assert vc["overshoot_pct"] < vu["overshoot_pct"]
    assert vc["rise_time_rel"] < vu["rise_time_rel"]
    assert c.compensator_reduces_variation
    assert vu["overshoot_pct"] == pytest.approx(1.12, abs=0.05)
    assert vc["overshoot_pct"] == pytest.approx(0.85, abs=0.05)
    # docs/thesis-errata.md#inertia-variation: absolute rise-time changes nearly equal,
    # relative ones not
    assert vc["rise_time_s"] == pytest.approx(0.089, abs=0.002)
    assert vu["rise_time_s"] == pytest.approx(0.087, abs=0.002)
    assert vc["rise_time_rel"] == pytest.approx(0.035, abs=0.001)
    assert vu["rise_time_rel"] == pytest.approx(0.042, abs=0.001)


def test_claim_holds_logic():
    a = {"overshoot_pct": 1.0, "rise_time_rel": 0.01}
    b = {"overshoot_pct": 2.0, "rise_time_rel": 0.02}
    assert claim_holds(a, b) and not claim_holds(b, a)


@pytest.mark.parametrize(
    "kwargs, what",
    [(dict(step_v=0.0), "step_v"), (dict(gain=-1.0), "gain"), (dict(lag=(1.0, -2.0)), "lag")],
)
def test_the_discrete_step_refuses_what_the_continuous_one_does(kwargs, what):
    """The same checks as loop_sim.simulate_step (one step_settings)."""
    with pytest.raises(ValueError, match=what):
        simulate_discrete_step(discrete_plant("max"), thesis_joint("body"), **kwargs)


def test_bad_input():
    with pytest.raises(ValueError):
        discrete_plant("huge")
    with pytest.raises(ValueError):
        simulate_discrete_step(thesis_joint("body").plant(), thesis_joint("body"))
    with pytest.raises(ValueError):
        inertia_comparison().variation("half")
