"""The record of one joint's identification and its JSON form (thesis §4.7, eq. 5.1-1)."""

import json

import numpy as np
import pytest

from identification import workflow
from identification.result import IdentificationResult

#: The keys ``tasrobot identify --json`` promises for one joint, in order.
KEYS = [
    "joint", "dt", "samples", "requested_samples", "stopped_by_limit", "fit_percent",
    "fit_percent_rls", "discrete", "discrete_rls", "continuous", "conversion_note",
    "continuous_rls", "continuous_rls_error", "discrete_arx_oe", "fit_percent_arx_oe",
    "continuous_arx_oe", "continuous_arx_oe_error", "continuous_position_oe",
    "fit_percent_position_oe", "refinement", "twin_linearised", "thesis",
    "time_constant_errors", "gain", "dead_space_note", "settings", "window", "p0",
    "p_diag_final", "record", "wall_s", "simulated_s", "uncertainty", "residuals",
    "validation", "greybox", "second_order", "warnings",
]  # fmt: skip


@pytest.fixture(scope="module")
def result(linear_record) -> IdentificationResult:
    """The analysis of a 300-sample friction-free body record."""
    return workflow.analyse_record(linear_record(300), step_test=False)


def test_the_json_keys_and_their_sources(result):
    d = result.to_dict()
    assert list(d) == KEYS
    json.dumps(d)
    assert d["dt"] == result.dt == 0.05 and d["samples"] == 300
    assert d["gain"] == result.gain_comparison().to_dict()
    assert d["time_constant_errors"] == result.time_constant_errors().to_dict()
    assert d["warnings"] == result.warnings() and d["dead_space_note"] == result.dead_space_note()
    assert d["fit_percent"] == result.validation.fit_percent
    assert d["validation"] is None and d["greybox"] is None
    assert list(d["second_order"]) == ["blackbox"]
    assert d["second_order"]["blackbox"]["T3_plus_T4"] == pytest.approx(
        result.form.T3 + result.form.T4
    )
    assert "model" not in d["refinement"] and d["refinement"]["structure"].startswith("zoh")


def test_the_summaries_are_the_reported_models(result):
    s = result.discrete_summary
    assert s.B == result.discrete.b.tolist() and s.A == result.discrete.a.tolist()
    num, den = result.discrete.filter_coefficients()
    np.testing.assert_allclose(np.array(s.den) / s.den[0], den, rtol=1e-12)
    got_num = np.trim_zeros(np.array(s.num), "f") / s.den[0]
    np.testing.assert_allclose(got_num, np.trim_zeros(num, "f"), rtol=1e-12)
    c = result.continuous_summary
    f = result.form
    assert (c.k, c.T3, c.T4, c.b1, c.b2) == (f.k, f.T3, f.T4, f.b1, f.b2)
    # k/(s(T3 s+1)(T4 s+1))·(b2 s² + b1 s + 1): the denominator's s³ term is T3·T4
    assert c.den[0] / c.den[2] == pytest.approx(f.T3 * f.T4, rel=1e-6)
