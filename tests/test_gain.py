"""Tests for controllers.compensation.gain: eqs 5.3-1, 5.4-1 against Tables 5.4-1, 5.5-1 and
§5.3."""

import pytest

from controllers.compensation.gain import (
    deadspace_error_deg,
    disturbance_error_deg,
    gain_report,
    minimum_gain,
)
from controllers.compensation.plants import DC_JOINTS, thesis_joint, thesis_table_5_5_1


@pytest.mark.parametrize("name", DC_JOINTS)
def test_table_5_5_1_errors_reproduce(name):
    ref = thesis_table_5_5_1()[name]
    r = gain_report(thesis_joint(name))
    assert r.deadspace_error_deg == pytest.approx(ref["deadspace_error_deg"], abs=0.006)
    assert r.disturbance_error_deg == pytest.approx(ref["disturbance_error_deg"], abs=0.006)
    assert r.total_error_deg == pytest.approx(ref["total_error_deg"], abs=0.011)
    assert r.within_tolerance


def test_section_5_3_minimum_gains_13_and_10():
    assert minimum_gain(thesis_joint("shoulder"), deadspace=False) == 14.0  # 13.4 -> 14
    assert minimum_gain(thesis_joint("elbow"), deadspace=False) == 11.0  # 10.2 -> 11
    # the thesis prints 13 and 10 (truncated); the exact quotients:
    j = thesis_joint("shoulder")
    assert 2.98 / j.kb_v_per_deg == pytest.approx(13.41, abs=0.01)


def test_deadspace_min_gain_36_not_18():
    r = gain_report(thesis_joint("shoulder"))
    assert r.min_gain_deadspace == 36.0
    assert r.thesis_min_gain_deadspace == 18.0
    assert "min_gain_deadspace" in r.differences()
    r_e = gain_report(thesis_joint("elbow"))
    assert r_e.min_gain_deadspace == 36.0


def test_body_kb_difference_reported():
    r = gain_report(thesis_joint("body"))
    assert r.differences()["kb_v_per_deg"] == pytest.approx((20 / 270, 0.07274))
    assert r.min_gain_deadspace == 63.0  # 62.1 rounded up; thesis prints 62


def test_error_scales_inversely_with_gain():
    j = thesis_joint("elbow")
    assert deadspace_error_deg(j, 27) == pytest.approx(2 * deadspace_error_deg(j, 54))
    assert disturbance_error_deg(j, 54) == pytest.approx(2.26 / (54 * 20 / 90))


def test_min_gain_meets_tolerance_and_one_less_does_not():
    for name in DC_JOINTS:
        j = thesis_joint(name)
        a = minimum_gain(j, 0.5)
        tot = deadspace_error_deg(j, a) + disturbance_error_deg(j, a)
        tot_less = deadspace_error_deg(j, a - 1) + disturbance_error_deg(j, a - 1)
        assert tot <= 0.5 < tot_less


@pytest.mark.parametrize("bad", [0.0, -3.0, float("inf")])
def test_bad_gain(bad):
    with pytest.raises(ValueError, match="gain"):
        deadspace_error_deg(thesis_joint("body"), bad)
    with pytest.raises(ValueError):
        minimum_gain(thesis_joint("body"), bad)
