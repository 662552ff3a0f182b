"""The control measurement's inertia verdict, both ways."""

from __future__ import annotations

import math

from controllers.digital.compare import LawRun
from tasrobot.measure_control import INERTIA_TOLERANCE_PP, inertia_verdict, verdict_text


def _row(law: str, scenario: str, overshoot: float) -> LawRun:
    nan = math.nan
    figures = dict.fromkeys(("rise_time_s", "settling_time_s", "steady_state_error_deg"), nan)
    figures.update(tracking_rms_deg=nan, goal_error_deg=nan, drive_rms_v=nan, saturated_pct=nan)
    return LawRun(
        law=law,
        scenario=scenario,
        joint="body",
        start_v=0.0,
        step_v=5.0,
        overshoot_pct=overshoot,
        loop_rate_hz=200.0,
        sample_s=1e-3,
        host="1987",
        **figures,
    )


def test_the_verdict_is_the_largest_change_from_nominal():
    rows = [_row("lag", "inertia-nominal", 3.0), _row("lag", "inertia-min", 0.5)]
    rows += [_row("lag", "inertia-max", 6.5), _row("pid", "inertia-nominal", 1.0)]
    rows += [_row("pid", "inertia-min", 1.5), _row("pid", "inertia-max", 0.2)]
    rows.append(_row("pid", "step", 50.0))  # not an inertia case
    dev = inertia_verdict(rows)
    assert dev["lag"] == 3.5 and dev["lag"] > INERTIA_TOLERANCE_PP  # fires
    assert dev["pid"] == 0.8 and dev["pid"] <= INERTIA_TOLERANCE_PP  # silent


def test_a_stopped_case_gives_no_verdict():
    rows = [_row("pid", "inertia-nominal", 1.0), _row("pid", "inertia-max", math.nan)]
    assert math.isnan(inertia_verdict(rows)["pid"])


def test_the_sentence_names_the_laws_that_hold_both_ways():
    moving = verdict_text({"lag": 3.5, "pid": 0.8, "independent": 2.5})
    assert "where it moves more: pid" in moving and "independent" not in moving
    still = verdict_text({"lag": 0.1, "pid": 0.8})
    assert "no law has to hold better" in still and "lag, pid" in still
