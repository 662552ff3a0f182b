"""Tests of tasrobot.fidelity.sources: each experiment runs once per report."""

from __future__ import annotations

from tasrobot.fidelity import sources


def test_an_experiment_is_cached_until_cleared() -> None:
    sources.clear()
    first = sources.model_step("body")
    assert sources.model_step("body") is first
    assert sources.model_step.cache_info().hits == 1
    sources.clear()
    assert sources.model_step.cache_info().currsize == 0
    again = sources.model_step("body")
    assert again == first and again is not first
