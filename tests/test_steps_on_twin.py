"""Tests for controllers.compensation.steps_on_twin: steps on the twin through Twin.host
(§5.5 bands, §5.6)."""

import numpy as np
import pytest

import twin.system as twin_mod
from controllers.compensation.steps_on_twin import (
    body_inertia_configurations,
    twin_inertia_comparison,
    twin_kb_v_per_deg,
    twin_step,
)
from twin.labmaster import CODES_PER_VOLT

# the band between Table 5.5-5 (simulated) and Table 5.5-6 (measured)
BANDS = {
    "body": (3.8, 2.0, 3.5),
    "shoulder": (4.9, 1.0, 1.6),
    "elbow": (10.7, 0.8, 2.4),
}


@pytest.fixture(scope="module")
def steps():
    return {name: twin_step(name, 5.0, duration_s=6.0, trace_rate_hz=20.0) for name in BANDS}


@pytest.mark.parametrize("name", list(BANDS))
def test_twin_step_inside_issue_3_bands(steps, name):
    os_max, rise_lo, rise_hi = BANDS[name]
    ch = steps[name].characteristics
    assert ch.overshoot_pct <= os_max
    assert rise_lo <= ch.rise_time_s <= rise_hi
    assert abs(ch.steady_state_error_deg) <= 1.0


@pytest.mark.parametrize("name", list(BANDS))
def test_one_definition_with_the_step_test(steps, name):
    # docs/thesis-errata.md#two-step-metrics: the step test's own figures of the same samples
    s, ch = steps[name].steptest, steps[name].characteristics
    for key in ("overshoot_pct", "rise_time_s", "steady_state_error_deg", "ramp_slope_v_per_s",
                "oscillation_time_s", "final_change_pct", "settled"):  # fmt: skip
        assert getattr(ch, key) == s[key], key
    # the step is measured from the pot just before it, the first point of the plotted series
    assert steps[name].c[0] == s["start_v"] and ch.step_v == s["reference_v"] - s["start_v"]


def test_step_logs_qpos_for_the_arm_view(steps):
    s = steps["elbow"]
    assert s.qpos is not None and s.qpos.shape[0] == s.qpos_times.size > 10
    assert np.all(np.diff(s.t) > 0) and s.t[0] == 0.0


def test_twin_kb_is_20_v_over_range():
    tw = twin_mod.Twin()
    assert twin_kb_v_per_deg(tw, "body") == pytest.approx(20 / 270, rel=1e-6)
    assert twin_kb_v_per_deg(tw, "shoulder") == pytest.approx(20 / 90, rel=1e-6)


def test_inertia_configurations_bracket_the_home_pose():
    tw = twin_mod.Twin()
    cfg = body_inertia_configurations(tw, n=5)
    assert cfg["max"]["inertia_kg_m2"] > cfg["min"]["inertia_kg_m2"]
    for k in ("min", "max"):
        assert -2048 <= cfg[k]["shoulder_code"] <= 2047
    with pytest.raises(ValueError, match="n must"):
        body_inertia_configurations(tw, n=1)


def test_section_5_6_on_the_twin():
    comp, cfg = twin_inertia_comparison(duration_s=5.0)
    vc, vu = comp.variation("compensated"), comp.variation("uncompensated")
    # overshoot is read from 12-bit ADC codes: 1 LSB = 0.098 % of a 5 V step, and the twin's
    # inertia span (about 4 %) moves it by 0-1 LSB, so the overshoot claim is checked to
    # one LSB; the rise time resolves the claim
    lsb_pct = 100.0 / CODES_PER_VOLT / 5.0
    assert vc["overshoot_pct"] <= vu["overshoot_pct"] + lsb_pct + 1e-9
    # the rise time is read on the 5 ms sample grid: over a 2-3 s rise one sample is about
    # 0.2 % of it, the size of the twin's whole inertia effect, so it is checked to a sample
    sample_rel = 0.005 / 2.0
    assert vc["rise_time_rel"] <= vu["rise_time_rel"] + sample_rel


def test_bad_joint():
    with pytest.raises(ValueError, match="joint"):
        twin_step("wrist")
