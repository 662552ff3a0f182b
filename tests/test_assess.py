"""Tests of identification.assess: on an exact model the intervals hold the truth and the
residuals are white; on the twin (body, shoulder, elbow, altered bodies) the residual tests
tell friction from none, and coloured sensor noise from white."""

import dataclasses

import numpy as np
import pytest
import scipy.signal

from identification import assess, refinement, validate
from identification.experiment import run_experiment, thesis_settings
from identification.prbs import prbs_codes
from identification.second_order import zoh_model
from identification.workflow import analyse_record
from twin.modelling.altered import PlantChanges, write_altered_model
from twin.system import Twin


def test_exact_model_with_quantised_output_is_covered_and_white():
    k, t3, t4, dt = 3.0, 0.02, 0.05, 0.05
    x = prbs_codes(0.5, 4095, 0).astype(float)
    y_true = validate.simulate(refinement.zoh_integrator_model(k, t3, t4, dt), x, initial="zero")
    y = np.round(y_true / 1.0 * 1.0 + 0.3)  # ADC codes with a fractional start
    fit = refinement.refine_integrator_model(x, y, dt, start=(2.5, 0.03, 0.04), error="increments")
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
    y = validate.simulate(zoh_model(k, 2 * zeta / wn, 1 / wn**2, dt), x, initial="zero")
    y = np.round(y)
    fit = refinement.refine_integrator_model(x, y, dt, start=(2.5, 0.02, 0.06), error="increments")
    from identification import d2c

    f = d2c.thesis_form(d2c.d2c(fit.model.tf(), integrator=True))
    a = assess.assess_blackbox(x, y, dt, f.k, f.T3, f.T4)
    assert a.complex_better


@pytest.fixture(scope="module")
def body_records(tmp_path_factory):
    path = write_altered_model(
        PlantChanges(joint="body", friction=False), tmp_path_factory.mktemp("p") / "s.xml"
    )
    # The thesis's own record (4095 samples): at 2000 the committed MJCF's friction-laden
    # body still passes both tests (docs/decisions.md#frictionless-body-resid).
    settings = thesis_settings("body")
    return {
        "smooth": run_experiment(Twin(model_path=path), settings),
        "friction": run_experiment(Twin(), settings),
    }


def test_residual_tests_pass_without_friction_and_flag_the_friction(body_records):
    smooth = analyse_record(body_records["smooth"], step_test=False).assessment
    rough = analyse_record(body_records["friction"], step_test=False).assessment
    assert smooth.residuals.autocorrelation_ok and smooth.residuals.cross_correlation_ok
    assert not (rough.residuals.autocorrelation_ok and rough.residuals.cross_correlation_ok)


def _tests_pass(record) -> bool:
    r = analyse_record(record, step_test=False).assessment.residuals
    return r.autocorrelation_ok and r.cross_correlation_ok


#: The claim of the test above on the other joints, in ``-m slow`` (the body's stands for it
#: in the default suite).
@pytest.mark.slow
@pytest.mark.parametrize("joint", ["shoulder", "elbow"])
def test_residual_tests_pass_on_the_frictionless_joint_and_flag_the_friction(tmp_path, joint):
    path = write_altered_model(PlantChanges(joint=joint, friction=False), tmp_path / "j.xml")
    settings = thesis_settings(joint, samples=1400)
    assert _tests_pass(run_experiment(Twin(model_path=path), settings))
    assert not _tests_pass(run_experiment(Twin(), settings))


#: The same claim on altered bodies, in ``-m slow`` (the committed body's stands for it in
#: the default suite); the armature x 2 is the case the record length was chosen for.
@pytest.mark.slow
@pytest.mark.parametrize(
    "changes",
    [
        pytest.param(dict(resistance=1.5), id="R x 1.5"),
        pytest.param(dict(link_mass=20.0), id="link mass x 20"),
        pytest.param(dict(armature=2.0), id="armature x 2"),
    ],
)
def test_residual_tests_on_altered_bodies_pass_without_friction_and_flag_it(tmp_path, changes):
    """Plants the noise model was not derived on: T3 or T4 moved by 30 % or more."""
    smooth = write_altered_model(PlantChanges(friction=False, **changes), tmp_path / "s.xml")
    rough = write_altered_model(PlantChanges(**changes), tmp_path / "r.xml")
    # 2000 samples: at 1200 the frictionless armature x 2 fails the autocorrelation test
    # on the committed MJCF (docs/decisions.md#frictionless-body-resid).
    settings = thesis_settings("body", samples=2000)
    assert _tests_pass(run_experiment(Twin(model_path=smooth), settings))
    assert not _tests_pass(run_experiment(Twin(model_path=rough), settings))


def _with_sensor_noise(record, std_codes: float, a: float, seed: int = 0):
    """The record's codes plus AR(1) noise (pole ``a``, std ``std_codes``), re-rounded."""
    rng = np.random.default_rng(seed)
    w = rng.normal(0.0, std_codes * np.sqrt(1 - a * a), record.samples)
    noise = scipy.signal.lfilter([1.0], [1.0, -a], w)
    codes = np.round(record.output_codes + noise).astype(record.output_codes.dtype)
    return dataclasses.replace(record, output_codes=codes)


def test_coloured_noise_fails_the_whiteness_test_and_white_noise_does_not(body_records):
    """The test can fail: a frictionless record with an AR(1) sensor noise (a = 0.5, 0.3
    codes) is flagged; the same noise made white passes (the quantisation filter does not
    whiten away, nor invent, a colour)."""
    smooth = body_records["smooth"]
    coloured = analyse_record(_with_sensor_noise(smooth, 0.3, 0.5), step_test=False)
    white = analyse_record(_with_sensor_noise(smooth, 0.3, 0.0), step_test=False)
    assert not coloured.assessment.residuals.autocorrelation_ok
    assert white.assessment.residuals.autocorrelation_ok


def test_quantiser_covariance_of_a_ramp_is_the_bernoulli_polynomial():
    """A ramp of 0.3 codes a sample, rounded from random starts: the rounding error's
    lag-τ covariance is ½ B₂(frac 0.3 τ), lag 1: (1 − 6·0.3·0.7)/12 = −0.26/12."""
    ramp = 0.3 * np.arange(4000)
    c = assess.quantiser_covariance(ramp, 3)
    assert c[0] == pytest.approx(1 / 12, rel=1e-9)
    assert c[1] == pytest.approx(-0.26 / 12, rel=1e-9)
    rng = np.random.default_rng(1)
    q = np.concatenate([np.round(ramp + p) - (ramp + p) for p in rng.random(20)])
    q = q.reshape(20, -1)
    measured = [float(np.mean(q[:, t:] * q[:, : q.shape[1] - t])) for t in range(4)]
    assert measured == pytest.approx(c, abs=2e-3)


@pytest.mark.parametrize("n", [52, 60, 80, 200])
def test_short_records_get_a_shorter_quantisation_filter(n):
    """The workflow accepts 52 samples: the filter shrinks (to none) so that the tested
    residual keeps more than twice the 25 lags."""
    x = prbs_codes(0.5, n, 0).astype(float)
    m = refinement.zoh_integrator_model(3.0, 0.02, 0.05, 0.05)
    y = np.round(validate.simulate(m, x, initial="zero") + 0.3)
    a = assess.assess_blackbox(x, y, 0.05, 3.0, 0.02, 0.05)
    order = assess.quantiser_order(n - 1)
    assert order == min(25, max(0, n - 1 - 51))
    assert a.residuals.lags.size == 25 and a.residuals.cross_lags.size == 51
