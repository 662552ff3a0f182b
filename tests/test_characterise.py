"""Tests of lab.characterise: the thesis's bench experiments, and the twin's calibration."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import signal

from lab.characterise import (
    THESIS,
    THESIS_STEP_VOLTAGE,
    JointMeasurement,
    breakaway_voltages,
    fit_step,
    gravity_voltage,
    measure_all,
    step_response,
    step_test,
)
from twin.arm import DC_JOINTS, Arm


@pytest.fixture(scope="module")
def measured() -> dict[str, JointMeasurement]:
    return measure_all(Arm())


# -- the fit model ----------------------------------------------------------------------
@pytest.mark.parametrize("t3, t4", [(0.02145, 0.05192), (0.01038, 0.07682), (0.03, 0.03)])
def test_step_response_matches_scipy(t3, t4):
    t = np.linspace(0.0, 0.8, 401)
    k, q = 0.658, 12.3
    sys = signal.lti([k], np.polymul([t3 * t4, t3 + t4, 1.0], [1.0, 0.0]))
    _, ref = signal.step(sys, T=t)
    assert np.max(np.abs(step_response(t, k, q, t3, t4) - q * ref)) < 1e-9


def test_step_response_is_continuous_at_equal_poles():
    t = np.linspace(0.0, 0.5, 101)
    a = step_response(t, 1.0, 1.0, 0.03, 0.03)
    b = step_response(t, 1.0, 1.0, 0.03, 0.03 * (1 + 1e-6))
    assert np.max(np.abs(a - b)) < 1e-7


def test_step_response_rejects_bad_time_constants():
    with pytest.raises(ValueError, match="time constants must be positive"):
        step_response(np.zeros(3), 1.0, 1.0, -0.1, 0.2)


@pytest.mark.parametrize("joint", DC_JOINTS)
def test_fit_step_recovers_the_plant_from_its_exact_response(joint):
    th, q = THESIS[joint], THESIS_STEP_VOLTAGE[joint]
    t = np.arange(0, 1.5, 0.001)
    y = 3.0 + step_response(t, th["k"], q, th["T3"], th["T4"])
    slope, k, t3, t4, td, rms = fit_step(t, y, q)
    assert k == pytest.approx(th["k"], rel=1e-3)  # the exponential tail left at 0.5 s
    assert t3 == pytest.approx(th["T3"], rel=0.02)
    assert t4 == pytest.approx(th["T4"], rel=0.02)
    assert td == 0.0 and rms < 1e-3


def test_fit_step_finds_a_dead_time():
    t = np.arange(0, 1.5, 0.001)
    y = step_response(np.maximum(t - 0.01, 0.0), 0.658, 12.3, 0.02893, 0.03867)
    *_, td, rms = fit_step(t, y, 12.3, fit_dead_time=True)
    assert td == pytest.approx(0.01, abs=1e-3)
    with pytest.raises(ValueError, match="record too short"):
        fit_step(t[:400], y[:400], 12.3)


# -- calibration: the twin measured the thesis's way gives the thesis's plant --------------
@pytest.mark.parametrize("joint", DC_JOINTS)
def test_velocity_constant_within_5_percent(measured, joint):
    assert measured[joint].k == pytest.approx(THESIS[joint]["k"], rel=0.05)


@pytest.mark.parametrize("joint", DC_JOINTS)
def test_step_test_lag_is_the_thesis_plant_lengthened_by_the_breakaway(measured, joint):
    """The transient's T3 + T4 (the ramp's lag behind its asymptote): from 5 % below the
    thesis's to 35 % above. The thesis took T3, T4 from the identification (eqs 4.7-5,
    `tests/test_bench_identification.py`); a step from rest waits on the static friction,
    which the fit of k/(s(T3 s+1)(T4 s+1)) reads as a longer lag, and the design motor is
    slower than the thesis's where its friction shortens the identified T4
    (docs/decisions.md#identified-vs-linear); the shoulder's, on a design T4 only 6 %
    long, reads within 1 % of the thesis's."""
    m, th = measured[joint], THESIS[joint]
    lag, lag_thesis = m.T3 + m.T4, th["T3"] + th["T4"]
    assert 0.95 * lag_thesis <= lag <= 1.35 * lag_thesis


@pytest.mark.parametrize("joint", DC_JOINTS)
def test_ramp_is_well_fitted(measured, joint):
    m = measured[joint]
    # V: the ramp crosses the tight spot, whose Coulomb level slows it there for a moment;
    # within 2 % of the 16 V the ramp spans
    assert m.fit_rms_v < 0.02 * 16.0
    assert m.ramp_slope_v_per_s == pytest.approx(m.k * THESIS_STEP_VOLTAGE[joint], rel=1e-12)


@pytest.mark.parametrize("joint", DC_JOINTS)
def test_dead_space_within_15_percent_and_varies_with_position(measured, joint):
    m = measured[joint]
    assert m.breakaway_v_max == pytest.approx(THESIS[joint]["breakaway_v_max"], rel=0.15)
    both = np.array(m.breakaway_positive_v + m.breakaway_negative_v)
    assert np.all(np.isfinite(both))
    assert both.min() < 0.85 * both.max()  # static friction changes with position (§4.1)


def test_breakaway_voltages_are_each_direction_ramped_from_its_own_placement() -> None:
    """Both directions start from one placement (a snapshot): the voltages are those of a
    placement per direction, ramped and read through the arm's public calls."""
    arm, reference = Arm(), Arm()
    qs, pos, neg = breakaway_voltages(arm, "body", positions=2)
    dv = 4.0 * reference.dt  # the ramp, 4 V/s
    for p, q in enumerate(qs):
        for sign, got in ((1, pos[p]), (-1, neg[p])):
            reference.reset("home")
            reference.set_joint_angles({"body": float(q)})
            reference.set_fixture("body")
            reference.step(int(round(0.05 / reference.dt)))
            q0, s = reference.joint_angle(0), 0
            while abs(reference.joint_angle(0) - q0) <= np.radians(0.1):
                s += 1
                reference.set_armature_voltages(sign * s * dv, 0.0, 0.0)
                reference.step()
            assert got == s * dv


@pytest.mark.parametrize("joint", DC_JOINTS)
def test_feedback_constant_is_20_v_over_the_range(measured, joint):
    assert measured[joint].pot_v_per_deg == pytest.approx(THESIS[joint]["pot_v_per_deg"], rel=1e-9)


@pytest.mark.parametrize("joint, lo, hi", [("body", -1e-9, 1e-9), ("shoulder", 2.0, 3.0),
                                           ("elbow", 0.3, 2.0)])  # fmt: skip
def test_gravity_voltage_of_the_order_of_table_5_3_1(measured, joint, lo, hi):
    assert lo <= -measured[joint].gravity_home_v <= hi


def test_gravity_voltage_is_zero_in_the_fixture():
    arm = Arm(fixture="shoulder")
    assert abs(gravity_voltage(arm, "shoulder")) < 1e-12
    assert abs(gravity_voltage(arm, "elbow")) < 1e-12


@pytest.mark.parametrize("joint, clock_s", [("body", 0.05), ("shoulder", 0.05), ("elbow", 0.02)])
def test_identification_prbs_keeps_the_joint_moving(joint, clock_s):
    """±0.5 V PRBS through the identification gain of ~16 (±8 V, §4.7; the G_id inference)."""
    arm = Arm(fixture=joint)
    i = DC_JOINTS.index(joint)
    rng = np.random.default_rng(11)
    n = round(clock_s / arm.dt)
    stuck = total = 0
    for bit in rng.integers(0, 2, 60):
        v = [0.0, 0.0, 0.0]
        v[i] = 8.0 if bit else -8.0
        arm.set_armature_voltages(*v)
        for _ in range(n):
            arm.step()
            total += 1
            stuck += abs(arm.joint_velocities()[i]) < 1e-3
    assert stuck / total < 0.02


# -- results and arguments --------------------------------------------------------------
def test_to_dict_is_json_and_has_the_info_keys(measured):
    d = json.loads(json.dumps(measured["body"].to_dict()))
    for key in ("k", "T3", "T4", "breakaway_v_max", "pot_v_per_rad", "pot_v_per_deg"):
        assert isinstance(d[key], float)
    assert d["pot_v_per_rad"] == pytest.approx(20 / math.radians(270), rel=1e-12)


def test_measurement_restores_the_arm():
    arm = Arm()
    arm.set_joint_angles({"shoulder": 0.2})
    before = arm.snapshot()
    step_test(arm, "elbow")
    assert not np.array_equal(arm.snapshot().state, before.state)
    arm.restore(before)
    from lab.characterise import measure_joint

    measure_joint(arm, "elbow", positions=2)
    assert np.array_equal(arm.snapshot().state, before.state)


def test_bad_arguments():
    arm = Arm()
    with pytest.raises(ValueError, match="joint must be one of"):
        step_test(arm, "pitch")
    with pytest.raises(ValueError, match="voltage_v must have magnitude"):
        step_test(arm, "body", voltage_v=40.0)
    with pytest.raises(ValueError, match="duration_s must be"):
        step_test(arm, "body", duration_s=0.1)
