"""Tests of identification.uncertainty against exact linear-regression results and
Monte-Carlo coverage."""

import numpy as np
import pytest
import scipy.signal
import scipy.stats

from identification import uncertainty as unc


def _regression(rng, n, noise):
    x = np.column_stack([np.ones(n), np.linspace(-1, 1, n)])
    theta = np.array([2.0, -1.0])
    y = x @ theta + noise
    est = np.linalg.lstsq(x, y, rcond=None)[0]
    return x, theta, est, y - x @ est


def test_white_residuals_give_the_classical_covariance():
    rng = np.random.default_rng(1)
    x, _, _, e = _regression(rng, 4000, rng.normal(0, 0.3, 4000))
    classical = (e @ e / (e.size - 2)) * np.linalg.inv(x.T @ x)
    sandwich = unc.covariance(-x, e)
    assert np.sqrt(np.diag(sandwich)) == pytest.approx(np.sqrt(np.diag(classical)), rel=0.1)


def test_sandwich_covers_the_truth_under_coloured_noise():
    """AR(1) noise with a = 0.8: s²(JᵀJ)⁻¹ covers far below 95 %, the sandwich near it."""
    rng = np.random.default_rng(2)
    hits_sandwich = hits_classical = 0
    runs = 200
    for _ in range(runs):
        w = rng.normal(0, 1, 1000)
        noise = np.zeros(1000)
        for i in range(1, 1000):
            noise[i] = 0.8 * noise[i - 1] + w[i]
        x, theta, est, e = _regression(rng, 1000, noise)
        sd_s = np.sqrt(unc.covariance(-x, e, lags=40)[1, 1])
        sd_c = np.sqrt((e @ e / 998) * np.linalg.inv(x.T @ x)[1, 1])
        hits_sandwich += abs(est[1] - theta[1]) < 1.96 * sd_s
        hits_classical += abs(est[1] - theta[1]) < 1.96 * sd_c
    assert hits_classical / runs < 0.75
    assert hits_sandwich / runs > 0.85


def test_intervals_of_the_combinations_by_the_delta_method():
    cov = np.diag([1e-4, 4e-4, 1e-4])
    u = unc.model_uncertainty(3.0, 0.02, 0.05, cov, 4000)
    assert u.k.std == pytest.approx(1e-2)
    # ln(T3·T4) has variance 4e-4 + 1e-4
    assert u.T3_times_T4.std == pytest.approx(0.001 * np.sqrt(5e-4))
    assert u.T3_plus_T4.std == pytest.approx(np.hypot(0.02 * 0.02, 0.05 * 0.01))
    assert u.T3.ci95[0] < 0.02 < u.T3.ci95[1]
    assert u.to_dict()["T3_plus_T4"]["value"] == pytest.approx(0.07)


def test_residual_tests_pass_white_noise_and_fail_coloured_or_input_driven():
    rng = np.random.default_rng(3)
    u = np.sign(rng.normal(size=4000))
    white = unc.residual_analysis(rng.normal(size=4000), u)
    assert white.autocorrelation_ok and white.cross_correlation_ok
    assert white.bound == pytest.approx(2.5758 / np.sqrt(4000), rel=1e-4)
    e = rng.normal(size=4000)
    coloured = unc.residual_analysis(np.convolve(e, np.ones(5), "same"), u)
    assert not coloured.autocorrelation_ok
    leaky = unc.residual_analysis(rng.normal(size=4000) + 0.3 * np.roll(u, 2), u)
    assert not leaky.cross_correlation_ok
    assert leaky.cross_correlation[list(leaky.cross_lags).index(2)] > 0.2
    with pytest.raises(ValueError, match="equal lengths"):
        unc.residual_analysis(np.ones(100), np.ones(99))


def _drift(rng, n, a=0.98):
    """A slowly drifting error (AR(1), a = 0.98: correlated over ~50 samples, far beyond
    the sandwich's 6 lags, well inside a 240-sample block) plus white noise: what an
    unmodelled friction leaves in an output-error residual."""
    w = rng.normal(0, 1, n + 200)
    slow = scipy.signal.lfilter([1.0], [1.0, -a], w)[200:]
    return 0.1 * slow + rng.normal(0, 0.3, n)


def test_block_jackknife_covers_a_drifting_error_where_the_sandwich_does_not():
    """A slowly drifting residual error: the sandwich (its default lags) covers the slope
    far below 95 %, the 5-block jackknife with t(4) at 90 % or more."""
    rng = np.random.default_rng(7)
    t4 = scipy.stats.t.ppf(0.975, 4)
    hits_nw = hits_jk = 0
    runs = 300
    for _ in range(runs):
        x, theta, est, e = _regression(rng, 1200, _drift(rng, 1200))
        sd_nw = np.sqrt(unc.covariance(-x, e)[1, 1])
        sd_jk = np.sqrt(unc.block_jackknife_covariance(-x, e)[1, 1])
        hits_nw += abs(est[1] - theta[1]) < 1.96 * sd_nw
        hits_jk += abs(est[1] - theta[1]) < t4 * sd_jk
    assert hits_nw / runs < 0.6
    assert hits_jk / runs >= 0.90


def test_block_jackknife_agrees_with_the_classical_covariance_on_white_noise():
    rng = np.random.default_rng(8)
    x, _, _, e = _regression(rng, 6000, rng.normal(0, 0.3, 6000))
    classical = (e @ e / (e.size - 2)) * np.linalg.inv(x.T @ x)
    jk = unc.block_jackknife_covariance(-x, e, blocks=60)
    assert np.sqrt(np.diag(jk)) == pytest.approx(np.sqrt(np.diag(classical)), rel=0.2)
    with pytest.raises(ValueError, match="blocks"):
        unc.block_jackknife_covariance(-x[:8], e[:8])


def test_wider_is_the_hull_of_two_sets_of_intervals():
    a = unc.model_uncertainty(3.0, 0.02, 0.05, np.diag([1e-4, 1e-4, 1e-4]), 4000)
    b = unc.model_uncertainty(3.0, 0.02, 0.05, np.diag([4e-6, 4e-4, 1e-6]), 4000, dof=4)
    w = unc.wider(a, b)
    for key in ("k", "T3", "T4", "T3_plus_T4", "T3_times_T4"):
        ia, ib, iw = getattr(a, key), getattr(b, key), getattr(w, key)
        assert iw.ci95[0] == min(ia.ci95[0], ib.ci95[0])
        assert iw.ci95[1] == max(ia.ci95[1], ib.ci95[1])
        assert iw.value == ia.value
    assert w.k.ci95 == a.k.ci95  # a's k is the wider
    assert w.T3.ci95 == b.T3.ci95  # b's T3 is the wider (and its t has 4 dof)
