"""Tests for controllers.compensation.loop_sim: Table 5.5-5, Table 5.2-2 ramps, analytic checks."""

import control
import numpy as np
import pytest

from controllers.compensation.loop_sim import LoopOptions, simulate_step, step_settings
from controllers.compensation.plants import DC_JOINTS, thesis_joint, thesis_table_5_5_5
from lab.steptest import step_metrics


@pytest.mark.parametrize("name", DC_JOINTS)
def test_table_5_5_5_reproduced(name):
    ref = thesis_table_5_5_5()[name]
    ch = simulate_step(thesis_joint(name), 5.0, duration_s=8.0).characteristics
    assert ch.overshoot_pct == pytest.approx(ref["overshoot_pct"], abs=1.5)
    assert ch.rise_time_s == pytest.approx(ref["rise_time_s"], rel=0.10)
    # °/s and °/s² columns, loosely (read off plots in the thesis)
    assert ch.peak_velocity_deg_s == pytest.approx(ref["peak_velocity_deg_s"], rel=0.15)
    assert ch.acceleration_deg_s2 == pytest.approx(ref["acceleration_deg_s2"], rel=0.15)
    assert ch.retardation_deg_s2 == pytest.approx(ref["retardation_deg_s2"], rel=0.2)


@pytest.mark.parametrize("name,expected", [("body", 1.0), ("shoulder", 2.1)])
def test_oscillation_time_definition_against_table(name, expected):
    # 0.2 % band (module docstring); the elbow's 3.1 s is not reproduced (1.35 s)
    ch = simulate_step(thesis_joint(name), 5.0, duration_s=10.0).characteristics
    assert ch.oscillation_time_s == pytest.approx(expected, abs=0.15)


def test_saturation_after_lag_does_not_reproduce():
    # docs/thesis-errata.md#saturation-before-lag: with the saturation after the lag network,
    # overshoot is 20-37 %. Equivalent here: no saturation before the lag, then the lag's output is
    # far larger.
    j = thesis_joint("elbow")
    ch = simulate_step(j, 5.0, options=LoopOptions(saturation=False)).characteristics
    assert ch.overshoot_pct > 15.0


@pytest.mark.parametrize("name", DC_JOINTS)
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_velocity_constant_from_saturated_ramp(name, sign):
    # Table 5.2-2: k = slope/Q, from an uncompensated step without gravity (axis vertical)
    j = thesis_joint(name)
    opts = LoopOptions(disturbance=False, compensated=False)
    ch = simulate_step(j, 5.0 * sign, duration_s=4.0, options=opts).characteristics
    q = j.sat_pos_v if sign > 0 else j.sat_neg_v
    k = ch.ramp_slope_v_per_s / q
    assert k == pytest.approx(j.k, rel=0.01)


def test_linear_region_matches_python_control():
    # no saturation, no lag: closed loop A G/(1 + A G); compare with control.step_response
    j = thesis_joint("body").with_(gain=10.0)
    resp = simulate_step(
        j, 1.0, duration_s=3.0, options=LoopOptions(saturation=False, compensated=False)
    )
    cl = control.feedback(10.0 * j.plant(), 1)
    _, y = control.step_response(cl, resp.t)
    # the loop is sampled every dt (1 ms): error O(dt), here < 0.05 % of the step
    assert np.max(np.abs(resp.c - y)) < 5e-4


def test_linear_lag_loop_matches_python_control():
    j = thesis_joint("shoulder")
    resp = simulate_step(
        j, 0.01, duration_s=3.0, options=LoopOptions(disturbance=False, dt_s=1e-4)
    )  # 0.01 V: A e = 0.7 V, never saturates
    cl = control.feedback(j.gain * j.lag() * j.plant(), 1)
    _, y = control.step_response(0.01 * cl, resp.t)
    assert np.max(np.abs(resp.c - y)) < 1e-5  # 0.1 % of the step; error is O(dt)


def test_deadspace_steady_state_within_bound():
    # eq 5.4-1: the threshold leaves at most D/(A Kb) degrees of error
    for name in DC_JOINTS:
        j = thesis_joint(name)
        ch = simulate_step(
            j, 5.0, duration_s=20.0, options=LoopOptions(deadspace=True, disturbance=False)
        ).characteristics
        assert abs(ch.steady_state_error_deg) <= j.deadspace_v / (j.gain * j.kb_v_per_deg) + 0.05


def test_disturbance_steady_state_error():
    # eq 5.3-1: the error holding the disturbance is Vd/(A Kb) (sign: Vd < 0 -> c short of r)
    j = thesis_joint("shoulder")
    ch = simulate_step(j, 5.0, duration_s=20.0).characteristics
    assert ch.steady_state_error_deg == pytest.approx(
        -j.vd_pos_v / (j.gain * j.kb_v_per_deg), abs=0.01
    )


def test_step_metrics_analytic_ramp_and_definitions():
    t = np.linspace(0, 4, 4001)
    c = np.minimum(t, 2.0) * 2.5  # reaches 5 V at t = 2 s exactly, slope 2.5 V/s
    ch = step_metrics(t, c, reference_v=5.0, kb_v_per_deg=0.1)
    assert ch.rise_time_s == pytest.approx(2.0, abs=1e-9)
    assert ch.overshoot_pct == pytest.approx(0.0, abs=1e-9)
    assert ch.ramp_slope_v_per_s == pytest.approx(2.5, rel=1e-6)
    assert ch.peak_velocity_deg_s == pytest.approx(25.0, rel=1e-3)
    # damped oscillation about the target: oscillation time ends when inside the 2 % band,
    # the envelope 5 e^-t falls to 0.1 V at t = ln 50 = 3.91 s (a record long enough to
    # settle: the final value is the mean over its last 0.5 s)
    t = np.linspace(0, 8, 8001)
    y = 5.0 * (1 - np.exp(-t) * np.cos(2 * np.pi * t))
    ch2 = step_metrics(t, y, reference_v=5.0, kb_v_per_deg=0.1, band_pct=2.0)
    assert ch2.settled and ch2.reached
    assert 2.5 < ch2.rise_time_s + ch2.oscillation_time_s < np.log(50.0)
    # stopping short: negative overshoot against the reference, the peak's time as rise
    short = step_metrics(t, 4.9 * (1 - np.exp(-t)), reference_v=5.0, kb_v_per_deg=0.1)
    peak = 4.9 * (1 - np.exp(-8.0))
    assert short.overshoot_pct == pytest.approx((peak - 5.0) / 5.0 * 100, rel=1e-9)
    assert not short.reached
    assert short.rise_time_s == pytest.approx(8.0)
    final = 4.9 - 4.9 * (np.exp(-7.5) - np.exp(-8.0)) / 0.5  # mean over the last 0.5 s
    assert short.steady_state_error_deg == pytest.approx((5.0 - final) / 0.1, abs=1e-3)


def test_negative_step_is_mirror_without_asymmetry():
    j = thesis_joint("body").with_(sat_neg_v=-12.0)
    p = simulate_step(j, 5.0, duration_s=4.0).characteristics
    n = simulate_step(j, -5.0, duration_s=4.0).characteristics
    assert n.overshoot_pct == pytest.approx(p.overshoot_pct, abs=1e-9)
    assert n.rise_time_s == pytest.approx(p.rise_time_s, abs=1e-9)


def test_progress_callback_and_to_dict():
    seen = []
    r = simulate_step(thesis_joint("body"), 5.0, duration_s=1.0, progress=seen.append)
    assert seen[-1] == 1.0 and len(seen) >= 10
    d = r.characteristics.to_dict()
    assert set(d) >= {"overshoot_pct", "rise_time_s", "peak_velocity_deg_s"}


@pytest.mark.parametrize(
    "kwargs",
    [dict(step_v=0.0), dict(step_v=30.0), dict(duration_s=0.0), dict(gain=-1.0)],
)
def test_bad_input(kwargs):
    args = dict(step_v=5.0) | kwargs
    with pytest.raises(ValueError):
        simulate_step(thesis_joint("body"), **args)
    with pytest.raises(ValueError):
        LoopOptions(disturbance_at="nowhere")


def test_step_settings_default_override_and_refusals():
    j = thesis_joint("elbow")
    assert step_settings(j, 5.0, None, None) == (j.gain, j.t1_s, j.t2_s)
    assert step_settings(j, -5.0, 30, (0.5, 2)) == (30.0, 0.5, 2.0)
    for step_v, gain, lag, what in [
        (0.0, None, None, "step_v"),
        (25.0, None, None, "step_v"),
        (5.0, 0.0, None, "gain"),
        (5.0, None, (-0.1, 1.0), "lag"),
    ]:
        with pytest.raises(ValueError, match=what):
            step_settings(j, step_v, gain, lag)


def test_step_metrics_smoothed_derivatives_of_quantised_data():
    # an ADC-quantised (1 LSB = 10/2048 V) parabola sampled every 5 ms: 10 V/s² within 20 %
    t = np.arange(0, 1, 0.005)
    c = np.round(5 * t**2 * 204.8) / 204.8
    ch = step_metrics(t, c, reference_v=5.0, kb_v_per_deg=1.0)
    assert ch.acceleration_deg_s2 == pytest.approx(10.0, rel=0.2)
    assert ch.peak_velocity_deg_s == pytest.approx(10.0, rel=0.05)


@pytest.mark.parametrize("name", DC_JOINTS)
def test_step_metrics_sampled_like_the_twin(name):
    # the model's step sampled as the twin's host sees it (5 ms, 12-bit codes)
    j = thesis_joint(name)
    r = simulate_step(j, 5.0, duration_s=6.0)
    exact = r.characteristics
    c = np.round(r.c[::5] * 204.8) / 204.8
    ch = step_metrics(r.t[::5], c, reference_v=5.0, kb_v_per_deg=j.kb_v_per_deg)
    assert ch.peak_velocity_deg_s == pytest.approx(exact.peak_velocity_deg_s, rel=0.03)
    assert ch.acceleration_deg_s2 == pytest.approx(exact.acceleration_deg_s2, rel=0.2)
    assert ch.retardation_deg_s2 == pytest.approx(exact.retardation_deg_s2, rel=0.2)
    assert ch.rise_time_s == pytest.approx(exact.rise_time_s, abs=0.01)


def test_complex_pole_plant_matches_python_control():
    from controllers.compensation.plants import joint_from_identified

    j = joint_from_identified("body", 0.19, wn_rad_s=15.0, zeta=0.8, gain=10.0)
    resp = simulate_step(
        j, 1.0, duration_s=3.0, options=LoopOptions(saturation=False, compensated=False, dt_s=1e-4)
    )
    _, y = control.step_response(control.feedback(10.0 * j.plant(), 1), resp.t)
    assert np.max(np.abs(resp.c - y)) < 1e-4
