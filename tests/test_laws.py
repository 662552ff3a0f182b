"""The law catalogue: every name builds, the period lengthens or is refused, the tunings."""

from __future__ import annotations

import pytest

from controllers.digital.host_time import MODERN, loop_timing
from controllers.digital.laws import LAW_NAMES, LawSetup, build_law, lag_crossover_rad_s


@pytest.mark.slow
def test_every_law_builds_at_a_period_the_1987_host_keeps():
    setup = LawSetup()
    for name in LAW_NAMES:
        law = build_law(name, ("elbow",), setup)
        assert loop_timing(law, setup.host).keepable, name


def test_model_based_laws_are_slower_on_the_1987_host_than_on_a_modern_one():
    old = build_law("computed_torque", ("elbow",), LawSetup())
    new = build_law("computed_torque", ("elbow",), LawSetup(host=MODERN))
    assert old.period_s > new.period_s == 0.005
    with pytest.raises(ValueError, match="shorter than"):
        build_law("computed_torque", ("elbow",), LawSetup(), strict=True)


def test_unknown_law_and_crossover():
    with pytest.raises(ValueError, match="law must be one of"):
        build_law("fuzzy", ("body",))
    assert 1.0 < lag_crossover_rad_s("body") < 100.0
