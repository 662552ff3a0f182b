"""Spectral estimate, stepped-sine gain and the model's band on a joint's exact linear
model (ZOH of k/(s(T3 s+1)(T4 s+1)), ADC-quantised)."""

import numpy as np
import pytest
import scipy.signal

from identification import frequency_response as fr
from identification import prbs, refinement, validate

DT = 0.05
K, T3, T4 = 3.0, 0.02, 0.05
TRUTH = refinement.zoh_integrator_model(K, T3, T4, DT)


def true_response(f):
    num, den = TRUTH.filter_coefficients()
    zi = np.exp(-2j * np.pi * np.asarray(f) * DT)
    return np.polyval(num[::-1], zi) / np.polyval(den[::-1], zi)


@pytest.fixture(scope="module")
def estimate():
    x = prbs.prbs_codes(0.5, 4095).astype(float)
    y = np.round(validate.simulate(TRUTH, x, initial="zero"))
    return fr.spectral_estimate(x, y, DT, segment=256)


def test_the_95_region_holds_the_true_response_on_nearly_every_line(estimate):
    inside = [estimate.contains(f, true_response(f)) for f in estimate.frequency_hz]
    assert estimate.segments == 15
    assert np.mean(inside) >= 0.9
    assert np.all(estimate.coherence[:50] > 0.99)


def test_a_stepped_sine_reads_the_exact_gain():
    t = np.arange(400) * DT
    for f in (0.5, 2.0):
        u = np.round(100 * np.sin(2 * np.pi * f * t))
        y = validate.simulate(TRUTH, u, initial="zero")
        g, radius = fr.sine_response(u, y, DT, f, settle_s=3.0)
        assert g == pytest.approx(true_response(f), rel=1e-4)
        assert abs(g - true_response(f)) <= radius < 1e-3 * abs(g)


def test_the_model_band_holds_the_model_and_grows_with_its_covariance():
    f = np.array([0.3, 1.0, 3.0])
    cov = np.diag([0.01, 0.01, 0.01]) ** 2
    band = fr.model_band(K, T3, T4, cov, DT, f)
    assert band.response == pytest.approx(true_response(f), rel=1e-12)
    assert all(band.contains(i, band.response[i]) for i in range(f.size))
    wide = fr.model_band(K, T3, T4, 100 * cov, DT, f)
    assert np.all(np.diff(wide.magnitude_band, axis=1) > 5 * np.diff(band.magnitude_band, axis=1))
    assert not band.contains(0, 1.2 * band.response[0])


def test_bad_records_are_refused():
    with pytest.raises(ValueError, match="segments"):
        fr.spectral_estimate(np.ones(500), np.ones(500), DT, segment=256)
    with pytest.raises(ValueError, match="equal length"):
        fr.spectral_estimate(np.ones(5), np.ones(4), DT)
    with pytest.raises(ValueError, match="whole period"):
        fr.sine_response(np.ones(40), np.ones(40), DT, 0.1, settle_s=1.0)


def test_a_drawn_band_matches_the_linearised_variance_of_the_response():
    """An OE model's band over draws of its coefficients: the spread of |G| is the delta
    method's ``√(gᵀ C g)`` (g the finite-difference gradient of |G| in θ)."""
    from identification import pem
    from identification.uncertainty import jacobian_fd

    rng = np.random.default_rng(0)
    u = rng.choice([-1.0, 1.0], 1000)
    y = scipy.signal.lfilter([0.0, 0.5, 0.3], [1.0, -1.2, 0.5], u) + 0.1 * rng.standard_normal(1000)
    m = pem.estimate("oe", u, y, 0.05, nb=2, nf=2)
    f = np.array([0.2, 2.0, 6.0])
    z = np.exp(2j * np.pi * f * 0.05)
    band = fr.drawn_band(m.response, m.theta, m.covariance, 0.05, f, draws=4000)
    g = jacobian_fd(lambda t: np.abs(m.response(t, z)), m.theta)
    sd = np.sqrt(np.einsum("ip,pq,iq->i", g, np.asarray(m.covariance), g))
    width = band.magnitude_band[:, 1] - band.magnitude_band[:, 0]
    np.testing.assert_allclose(width, 2 * 1.96 * sd, rtol=0.1)
    np.testing.assert_allclose(band.response, m.tf()(z), rtol=1e-9)
