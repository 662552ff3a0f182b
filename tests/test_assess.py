"""Tests of identification.assess: on an exact model the intervals hold the truth and the
residuals are white; on the twin the residual tests tell friction from none."""

import numpy as np
import pytest

from identification import assess, validate
from identification.experiment import run_experiment, thesis_settings
from identification.prbs import prbs_codes
from identification.workflow import analyse_record
from twin.plant import PlantChanges, write_altered_model
from twin.system import Twin


def test_exact_model_with_quantised_output_is_covered_and_white():
    k, t3, t4, dt = 3.0, 0.02, 0.05, 0.05
    x = prbs_codes(0.5, 4095, 0).astype(float)
    y_true = validate.simulate(validate.zoh_integrator_model(k, t3, t4, dt), x, initial="zero")
    y = np.round(y_true / 1.0 * 1.0 + 0.3)  # ADC codes with a fractional start
    fit = validate.refine_integrator_model(x, y, dt, start=(2.5, 0.03, 0.04), error="increments")
    form = __import__("identification.d2c", fromlist=["d2c"])
    f = form.thesis_form(form.d2c(fit.model.tf(), integrator=True))
    a = assess.assess_blackbox(x, y, dt, f.k, f.T3, f.T4)
    u = a.uncertainty
    assert u.k.contains(k) and u.T3_plus_T4.contains(t3 + t4) and u.T3_times_T4.contains(t3 * t4)
    assert a.residuals.autocorrelation_ok and a.residuals.cross_correlation_ok
    assert a.noise_ma1 > 0.9  # quantisation: white in position, MA(1) in increments


def test_complex_pair_is_detected():
    """Plant k/(s(a2 s² + a1 s + 1)) with ζ = 0.5 fitted in the real-pole class."""
    dt, k, wn, zeta = 0.05, 3.0, 25.0, 0.5
    x = prbs_codes(0.5, 2000, 0).astype(float)
    y = validate.simulate(assess._second_order(k, 2 * zeta / wn, 1 / wn**2, dt), x, initial="zero")
    y = np.round(y)
    fit = validate.refine_integrator_model(x, y, dt, start=(2.5, 0.02, 0.06), error="increments")
    from identification import d2c

    f = d2c.thesis_form(d2c.d2c(fit.model.tf(), integrator=True))
    a = assess.assess_blackbox(x, y, dt, f.k, f.T3, f.T4)
    assert a.complex_better
    assert any("complex" in w for w in a.warnings)


@pytest.fixture(scope="module")
def body_records(tmp_path_factory):
    path = write_altered_model(
        PlantChanges(joint="body", friction=False), tmp_path_factory.mktemp("p") / "s.xml"
    )
    settings = thesis_settings("body", samples=2000)
    return {
        "smooth": run_experiment(Twin(model_path=path), settings),
        "friction": run_experiment(Twin(), settings),
    }


@pytest.mark.xfail(
    strict=True,
    reason="on the calibrated motor numbers the frictionless body's increments keep a lag-1 "
    "autocorrelation of -0.11 (bound 0.058) after the MA(1) of quantisation is taken out "
    "(docs/thesis-notes.md#frictionless-body-resid)",
)
def test_residual_tests_pass_without_friction_and_flag_the_friction(body_records):
    smooth = analyse_record(body_records["smooth"], step_test=False).assessment
    rough = analyse_record(body_records["friction"], step_test=False).assessment
    assert smooth.residuals.autocorrelation_ok and smooth.residuals.cross_correlation_ok
    assert not (rough.residuals.autocorrelation_ok and rough.residuals.cross_correlation_ok)
    assert any("residuals fail" in w for w in rough.warnings)
    assert not any("residuals fail" in w for w in smooth.warnings)


def test_residual_tests_pass_on_the_frictionless_elbow_and_flag_the_friction(tmp_path):
    path = write_altered_model(PlantChanges(joint="elbow", friction=False), tmp_path / "e.xml")
    settings = thesis_settings("elbow", samples=1400)
    smooth = analyse_record(run_experiment(Twin(model_path=path), settings), step_test=False)
    rough = analyse_record(run_experiment(Twin(), settings), step_test=False)
    s, r = smooth.assessment.residuals, rough.assessment.residuals
    assert s.autocorrelation_ok and s.cross_correlation_ok
    assert not (r.autocorrelation_ok and r.cross_correlation_ok)
