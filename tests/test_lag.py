"""Tests for controllers.compensation.lag: the classical lag design meets its target, evaluation."""

import control
import pytest

from controllers.compensation.lag import design_lag, evaluate_lag
from controllers.compensation.plants import DC_JOINTS, thesis_joint


@pytest.mark.parametrize("name", DC_JOINTS)
@pytest.mark.parametrize("target", [35.0, 45.0, 60.0])
@pytest.mark.parametrize("zero_ratio", [4.0, 10.0])
def test_design_meets_target_pm(name, target, zero_ratio):
    j = thesis_joint(name)
    d = design_lag(j, target, zero_ratio=zero_ratio)
    assert d.t2_s > d.t1_s > 0
    loop = j.gain * control.tf([d.t1_s, 1], [d.t2_s, 1]) * j.plant()
    _, pm, _, wcp = control.margin(loop)
    assert pm == pytest.approx(target, abs=1.0)
    assert wcp == pytest.approx(d.crossover_rad_s, rel=1e-4)
    assert d.t1_s * d.crossover_rad_s == pytest.approx(zero_ratio, rel=1e-9)


def test_higher_target_needs_more_attenuation():
    j = thesis_joint("shoulder")
    r1 = design_lag(j, 35.0)
    r2 = design_lag(j, 60.0)
    assert r2.t2_s / r2.t1_s > r1.t2_s / r1.t1_s


def test_evaluate_thesis_network():
    j = thesis_joint("body")
    e = evaluate_lag(j, j.t1_s, j.t2_s)
    assert e.exact.phase_margin_deg == pytest.approx(45.26, abs=0.05)
    assert e.asymptotic.gain_margin_db == pytest.approx(12.0, abs=1.0)
    assert e.step.overshoot_pct == pytest.approx(2.96, abs=0.05)
    assert set(e.to_dict()) == {"T1", "T2", "gain", "exact", "asymptotic", "step"}


def test_design_smooths_shoulder_step():
    j = thesis_joint("shoulder")
    d = design_lag(j, 45.0)
    e = evaluate_lag(j, d.t1_s, d.t2_s)
    u = evaluate_lag(j, 0.0, 0.0)
    assert e.exact.phase_margin_deg > u.exact.phase_margin_deg + 30
    # a smoother transient (§5.5: "short and smooth"): retardation less than half
    assert e.step.retardation_deg_s2 < 0.5 * u.step.retardation_deg_s2
    assert e.step.peak_velocity_deg_s < u.step.peak_velocity_deg_s


@pytest.mark.parametrize("target", [0.0, 95.0])
def test_bad_target(target):
    with pytest.raises(ValueError, match="target_pm_deg"):
        design_lag(thesis_joint("body"), target)


def test_unreachable_and_already_met():
    with pytest.raises(ValueError, match="not reachable"):
        design_lag(thesis_joint("body"), 89.0)
    with pytest.raises(ValueError, match="already met"):
        design_lag(thesis_joint("body"), 20.0)
