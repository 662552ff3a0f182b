"""SYSID3's estimates of one record and the models made from them (thesis §4.7, eq. 5.2-5)."""

import numpy as np
import pytest

import thesis
from identification import arx, d2c, estimation, prbs, refinement, validate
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


def test_the_reported_form_is_the_fits_form_and_the_conversions_d2cs_bit_for_bit():
    """reported_form is fit_models's form, and the conversions on coefficients are
    d2c's of the same models through python-control, to the bit."""
    rec = _linear_record()
    fits = estimation.fit_models(
        rec, window=1.0, p0=100.0, coulomb=False, progress=None, samples=800, total=803
    )
    assert estimation.reported_form(rec) == fits.form
    ref = d2c.d2c(fits.refinement.model.tf(), integrator=True)
    for part in ("num", "den"):
        got, want = getattr(fits.continuous, part)[0][0], getattr(ref, part)[0][0]
        assert np.asarray(got).tobytes() == np.asarray(want).tobytes()
    assert fits.form == d2c.thesis_form(ref)
    for model in (fits.rls.model, fits.arx_refinement.model, fits.position_refinement.model):
        try:
            want = d2c.thesis_form(d2c.d2c(model.tf(), integrator=True)), None
        except ValueError as exc:
            want = None, str(exc)
        assert estimation.thesis_form_or_error(model) == want


def _candidate(model: arx.ArxModel, percent: float) -> refinement.OutputErrorRefinement:
    """A structured fit of ``model`` with the increment fit ``percent`` (%)."""
    return refinement.OutputErrorRefinement(
        start=model,
        model=model,
        fit_before_percent=0.0,
        fit_after_percent=0.0,
        change_percent=np.zeros(6),
        max_change_percent=0.0,
        norm_change_percent=0.0,
        evaluations=1,
        converged=True,
        increment_fit_percent=percent,
    )


def _in_turn(fits: list):
    """A stand-in for the structured fit returning ``fits`` one per call."""
    calls = iter(fits)
    return lambda *args, **kwargs: next(calls)


def test_the_reported_fit_is_the_best_increment_fit_with_a_pre_image(monkeypatch):
    """Of the three starts' fits, the best increment fit among those with a real ZOH
    pre-image (the first of equal ones), as a max over every conversion picks it; none
    with a pre-image is refused."""
    dt = 0.05
    good = refinement.zoh_integrator_model(3.4, 0.023, 0.041, dt)
    other = refinement.zoh_integrator_model(3.0, 0.02, 0.05, dt)
    negative = np.real(np.poly([1.0, 0.5, -0.3]))
    bad = arx.ArxModel(b=np.full(3, 1e-3), a=-negative[1:], dt=dt)
    x = y = np.zeros(10)
    cases = (
        [(bad, 99.0), (other, 90.0), (good, 95.0)],
        [(other, 95.0), (good, 95.0), (bad, 80.0)],
        [(good, 80.0), (bad, 99.0), (other, 85.0)],
    )
    for case in cases:
        fits = [_candidate(m, p) for m, p in case]
        monkeypatch.setattr(estimation, "refine_integrator_model", _in_turn(fits))
        fit, g = estimation.reported_fit(x, y, dt, good, other, False)
        usable = [f for f in fits if f.model is not bad]
        assert fit is max(usable, key=lambda f: f.increment_fit_percent)
        ref = d2c.d2c(fit.model.tf(), integrator=True)
        assert np.asarray(g.num[0][0]).tobytes() == np.asarray(ref.num[0][0]).tobytes()
    no_pre_image = [_candidate(bad, 90.0)] * 3
    monkeypatch.setattr(estimation, "refine_integrator_model", _in_turn(no_pre_image))
    with pytest.raises(ValueError, match="no structured output-error fit"):
        estimation.reported_fit(x, y, dt, good, other, False)
