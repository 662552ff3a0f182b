"""ARX(3,3,1) estimation (thesis §4.3, SYSID3): batch LS, RLS with window factor, bad data."""

import control
import numpy as np
import pytest
import scipy.signal

from identification import arx, prbs

# Eq. 4.7-1 (body joint, T = 0.05 s) as the test plant, in thesis parametrisation.
B_BODY = np.array([0.02507851, 0.03633119, 0.02122747])
DEN_BODY = np.poly([0.9999464, 0.0972323, 0.3817543])
A_BODY = -DEN_BODY[1:]


def _record(b=B_BODY, a=A_BODY, n=4095, noise=0.0, seed=0):
    x = prbs.prbs_codes(0.5, n).astype(float)
    y = scipy.signal.lfilter(np.r_[0.0, b], np.r_[1.0, -a], x)
    if noise:
        y = y + np.random.default_rng(seed).normal(0.0, noise, n)
    return x, y


def test_regressors_follow_eq_4_3_9():
    h, target = arx.regressors(np.arange(20.0), np.arange(20.0) ** 2)
    assert h.shape == (17, 6)
    # First row: k = 3 (0-based) -> [x2, x1, x0, y2, y1, y0]
    assert h[0].tolist() == [2.0, 1.0, 0.0, 4.0, 1.0, 0.0]
    assert target[0] == 9.0


def test_least_squares_recovers_noise_free_plant():
    x, y = _record()
    model = arx.least_squares(x, y, 0.05)
    assert np.allclose(model.b, B_BODY, rtol=1e-7)
    assert np.allclose(model.a, A_BODY, rtol=1e-9)
    g = model.tf()
    assert isinstance(g, control.TransferFunction)
    assert g.dt == 0.05
    assert np.allclose(g.den[0][0], DEN_BODY, atol=1e-9)
    assert np.allclose(np.trim_zeros(g.num[0][0], "f"), B_BODY, rtol=1e-7)


def test_least_squares_matches_numpy_reference_on_noisy_record():
    x, y = _record(noise=0.5)
    h, target = arx.regressors(x, y)
    ref = np.linalg.lstsq(h, target, rcond=None)[0]
    model = arx.least_squares(x, y, 0.05)
    assert np.linalg.norm(model.theta - ref) / np.linalg.norm(ref) < 1e-9


def test_rls_window_one_p0_1e6_agrees_with_batch_ls():
    x, y = _record(noise=0.5)
    batch = arx.least_squares(x, y, 0.05)
    for method in ("information", "covariance"):
        rls = arx.recursive_least_squares(x, y, 0.05, window=1.0, p0=1e6, method=method)
        rel = np.linalg.norm(rls.model.theta - batch.theta) / np.linalg.norm(batch.theta)
        assert rel < 1e-6, method


def test_rls_information_form_equals_weighted_least_squares():
    x, y = _record(noise=0.5)
    h, target = arx.regressors(x, y)
    for window, p0 in ((1.0, 100.0), (0.98, 100.0), (0.9, 1e4)):
        rls = arx.recursive_least_squares(x, y, 0.05, window=window, p0=p0)
        for j in (20, 500, 4000):
            w = np.sqrt(window ** (j - np.arange(j + 1)))
            lhs = np.vstack([h[: j + 1] * w[:, None], np.sqrt(window ** (j + 1) / p0) * np.eye(6)])
            rhs = np.concatenate([target[: j + 1] * w, np.zeros(6)])
            ref = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
            got = rls.theta_history[j]
            assert np.linalg.norm(got - ref) / np.linalg.norm(ref) < 1e-8, (window, j)


def test_rls_covariance_loop_equals_information_form_without_forgetting():
    x, y = _record(noise=0.5)
    a = arx.recursive_least_squares(x, y, 0.05, p0=100.0, method="information")
    b = arx.recursive_least_squares(x, y, 0.05, p0=100.0, method="covariance")
    assert np.allclose(a.theta_history[100:], b.theta_history[100:], rtol=1e-6, atol=1e-9)
    assert np.allclose(a.p_diag_history[-1], b.p_diag_history[-1], rtol=1e-5)
    assert np.allclose(a.equation_error, b.equation_error, atol=1e-6)


def test_rls_histories_and_equation_errors():
    x, y = _record(noise=0.5)
    rls = arx.recursive_least_squares(x, y, 0.05, p0=100.0)
    assert rls.theta_history.shape == (4092, 6)
    assert rls.p_diag_history.shape == (4092, 6)
    assert rls.equation_error.shape == (4095,)
    assert np.all(rls.equation_error[:3] == 0.0)
    # First a-priori error is y_3 itself (θ0 = 0); late errors are at the noise level.
    assert rls.equation_error[3] == pytest.approx(y[3])
    assert np.std(rls.equation_error[-1000:]) == pytest.approx(0.5 * np.sqrt(1 + 1.314**2), rel=0.3)
    # P's diagonal shrinks from 100 by many orders (thesis: 1e-9..1e-5 at the end).
    assert np.all(rls.p_diag_history[-1] < 1e-3)
    assert np.all(np.diff(rls.p_diag_history[:, 0]) <= 1e-12)
    assert rls.sample_index[0] == 3 and rls.sample_index[-1] == 4094


def test_rls_theta0_vector_and_scalar():
    x, y = _record(noise=0.5)
    a = arx.recursive_least_squares(x, y, 0.05, theta0=0.1, p0=1.0)
    b = arx.recursive_least_squares(x, y, 0.05, theta0=np.full(6, 0.1), p0=1.0)
    assert np.array_equal(a.theta_history, b.theta_history)
    c = arx.recursive_least_squares(x, y, 0.05, theta0=0.0, p0=1.0)
    assert not np.allclose(a.theta_history[0], c.theta_history[0])


def test_forgetting_tracks_a_parameter_change_mid_record():
    x = prbs.prbs_codes(0.5, 4095).astype(float)
    den2 = np.poly([0.9999464, 0.25, 0.6])  # slower poles after the change
    b2 = B_BODY * 0.6
    y1 = scipy.signal.lfilter(np.r_[0.0, B_BODY], DEN_BODY, x)
    # The second plant continues from the first plant's last samples.
    y = np.empty_like(x)
    y[:2048] = y1[:2048]
    for k in range(2048, 4095):
        y[k] = b2 @ x[k - 1 : k - 4 : -1] - den2[1:] @ y[k - 1 : k - 4 : -1]
    y += np.random.default_rng(1).normal(0.0, 0.01, y.size)
    tracked = arx.recursive_least_squares(x, y, 0.05, window=0.99, p0=100.0)
    frozen = arx.recursive_least_squares(x, y, 0.05, window=1.0, p0=100.0)
    truth = np.concatenate([b2, -den2[1:]])
    err_tracked = np.linalg.norm(tracked.model.theta - truth) / np.linalg.norm(truth)
    err_frozen = np.linalg.norm(frozen.model.theta - truth) / np.linalg.norm(truth)
    assert err_tracked < 0.01
    assert err_frozen > 5 * err_tracked
    # Before the change the windowed estimate sat on the first plant.
    first = np.concatenate([B_BODY, A_BODY])
    before = tracked.theta_history[2040]
    assert np.linalg.norm(before - first) / np.linalg.norm(first) < 0.01


@pytest.mark.parametrize(
    "x, y, match",
    [
        (np.ones(100), np.arange(100.0), "rank-deficient"),
        (np.where(prbs.prbs_bits(100), 1.0, -1.0), np.zeros(100), "rank-deficient"),
        (np.zeros(100), np.zeros(100), "rank-deficient"),
        (np.arange(10.0), np.arange(10.0), "too few samples"),
        (np.r_[np.arange(50.0), np.nan], np.arange(51.0), "finite"),
        (np.arange(50.0), np.r_[np.arange(49.0), np.inf], "finite"),
        (np.arange(50.0), np.arange(49.0), "equal length"),
    ],
)
def test_bad_data_gives_clear_error(x, y, match):
    with pytest.raises(ValueError, match=match):
        arx.least_squares(x, y, 0.05)
    with pytest.raises(ValueError, match=match):
        arx.recursive_least_squares(x, y, 0.05)


def test_checked_records_gives_float_copies_of_good_records_and_names_each_fault():
    x, y = arx.checked_records([1, -1, 1], np.array([0, 2, 3], dtype=np.int32))
    assert x.dtype == y.dtype == np.float64
    np.testing.assert_array_equal(y, [0.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="1-D"):
        arx.checked_records(np.ones((3, 2)), np.ones((3, 2)))
    with pytest.raises(ValueError, match="equal length, got 3 and 2"):
        arx.checked_records(np.ones(3), np.ones(2))
    with pytest.raises(ValueError, match="finite; 2 samples are not"):
        arx.checked_records(np.r_[np.nan, 1.0], np.r_[1.0, np.inf])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"window": 0.0}, "window"),
        ({"window": 1.01}, "window"),
        ({"p0": -1.0}, "p0"),
        ({"method": "qr"}, "method"),
        ({"na": -1}, "na"),
    ],
)
def test_bad_settings(kwargs, match):
    x, y = _record(n=200)
    with pytest.raises(ValueError, match=match):
        arx.recursive_least_squares(x, y, 0.05, **kwargs)
    with pytest.raises(ValueError, match="dt"):
        arx.least_squares(x, y, 0.0)


def test_other_orders_and_delay():
    x = prbs.prbs_codes(1.0, 2000).astype(float)
    y = scipy.signal.lfilter([0.0, 0.0, 0.3, 0.1], [1.0, -0.5], x)
    model = arx.least_squares(x, y, 0.01, na=1, nb=2, nk=2)
    assert np.allclose(model.b, [0.3, 0.1], rtol=1e-9)
    assert np.allclose(model.a, [0.5], rtol=1e-9)
    g = model.tf()
    assert np.allclose(np.trim_zeros(g.num[0][0], "f"), [0.3, 0.1])
    assert np.allclose(g.den[0][0], [1.0, -0.5, 0.0, 0.0])
