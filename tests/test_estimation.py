"""SYSID3's estimates of one record and the models made from them (thesis §4.7, eq. 5.2-5)."""

import numpy as np
import pytest

import thesis
from identification import arx, estimation, prbs, refinement, validate
from identification.record_file import ExperimentRecord

#: Eq. 4.7-1, the body's model: numerator and poles.
THESIS_BODY = (list(thesis.EQ_4_7_DISCRETE["body"].num), list(thesis.EQ_4_7_DISCRETE["body"].poles))


def _linear_record(k=3.4, t3=0.023, t4=0.041, n=800):
    """A friction-free ADC-quantised record of ``k/(s(T3 s+1)(T4 s+1))`` at T = 0.05 s."""
    truth = refinement.zoh_integrator_model(k, t3, t4, 0.05)
    x = prbs.prbs_codes(0.5, n)
    y = np.round(validate.simulate(truth, x.astype(float), initial="zero"))
    return ExperimentRecord("body", x, y.astype(int), 25000, 2, 0.5, requested_samples=n)


def test_start_guess_from_thesis_model():
    num, poles = THESIS_BODY
    den = np.poly(poles)
    model = arx.ArxModel(b=np.array(num), a=-den[1:], dt=0.05)
    k, t3, t4 = estimation.start_guess(model)
    assert k == pytest.approx(2.961, rel=1e-3)
    assert (t3, t4) == pytest.approx((0.02145, 0.05192), rel=5e-3)


def test_start_guess_without_real_fast_poles_falls_back_to_t_over_4_and_t():
    den = np.poly([0.999, -0.3, 0.2])
    model = arx.ArxModel(b=np.array([0.1, 0.1, 0.1]), a=-den[1:], dt=0.05)
    k, t3, t4 = estimation.start_guess(model)
    assert (t3, t4) == (0.0125, 0.05)
    assert k == pytest.approx(0.3 / ((1 + 0.3) * (1 - 0.2) * 0.05), rel=1e-3)


def test_thesis_form_or_error():
    num, poles = THESIS_BODY
    den = np.poly(poles)
    form, err = estimation.thesis_form_or_error(arx.ArxModel(b=np.array(num), a=-den[1:], dt=0.05))
    assert err is None and form.T3 == pytest.approx(0.02145, rel=5e-3)
    den = np.poly([0.9999, -0.3, 0.2])
    form, err = estimation.thesis_form_or_error(arx.ArxModel(b=np.array(num), a=-den[1:], dt=0.05))
    assert form is None and err


def test_estimate_is_rls_then_its_refinement():
    rec = _linear_record()
    est = estimation.estimate(rec)
    x, y = rec.input_codes.astype(float), rec.output_codes.astype(float)
    alone = arx.recursive_least_squares(x, y, 0.05, window=1.0, theta0=0.0, p0=100.0)
    np.testing.assert_array_equal(est.rls.model.theta, alone.model.theta)
    assert est.refinement.start is est.rls.model


def test_fit_models_recovers_a_linear_joint_and_reports_progress():
    rec = _linear_record()
    seen = []
    fits = estimation.fit_models(
        rec,
        window=1.0,
        p0=100.0,
        coulomb=False,
        progress=lambda d, n: seen.append((d, n)),
        samples=800,
        total=803,
    )
    assert seen == [(801, 803), (802, 803)]
    assert fits.refinement.structure == "zoh-integrator/increments"
    assert fits.form.k == pytest.approx(3.4, rel=2e-3)
    assert sorted([fits.form.T3, fits.form.T4]) == pytest.approx([0.023, 0.041], rel=0.05)
    assert fits.validation.fit_percent > 99.0
    assert fits.position_refinement.structure == "zoh-integrator"
    assert "reported model: output-error fit" in fits.conversion_note
    assert f"increment fit {fits.refinement.increment_fit_percent:.2f} %" in fits.conversion_note
