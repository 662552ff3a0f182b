"""Model validation (thesis §4.7, eq. 4.7-4, SYSID3's modelled output)."""

import numpy as np
import pytest
import scipy.signal

from identification import arx, prbs, validate

B = np.array([0.02507851, 0.03633119, 0.02122747])
DEN = np.poly([0.9999464, 0.0972323, 0.3817543])
MODEL = arx.ArxModel(b=B, a=-DEN[1:], dt=0.05)


def _record(n=2000, noise=0.0, seed=3):
    x = prbs.prbs_codes(0.5, n).astype(float)
    y = scipy.signal.lfilter(np.r_[0.0, B], DEN, x)
    return x, y + np.random.default_rng(seed).normal(0.0, noise, n) if noise else y


def test_zero_initial_simulation_is_sysid3_loop():
    x, y = _record(300)
    th = MODEL.theta
    ref = np.zeros(300)
    ref[1] = th[0] * x[0] + th[3] * ref[0]
    ref[2] = th[0] * x[1] + th[1] * x[0] + th[3] * ref[1] + th[4] * ref[0]
    for j in range(3, 300):
        ref[j] = th[:3] @ x[j - 3 : j][::-1] + th[3:] @ ref[j - 3 : j][::-1]
    sim = validate.simulate(MODEL, x, initial="zero")
    assert np.allclose(sim, ref, rtol=1e-12, atol=1e-12)
    assert np.allclose(sim, y, atol=1e-9)


def test_record_initial_conditions_remove_an_offset():
    # With an exact integrator a constant offset is a trajectory of the model.
    den = np.poly([1.0, 0.0972323, 0.3817543])
    model = arx.ArxModel(b=B, a=-den[1:], dt=0.05)
    x = prbs.prbs_codes(0.5, 500).astype(float)
    y = scipy.signal.lfilter(np.r_[0.0, B], den, x) + 250.0
    assert np.allclose(validate.simulate(model, x, y), y, atol=1e-6)
    zero = validate.simulate(model, x, y, initial="zero")
    assert np.max(np.abs(zero - y)) > 200.0


def test_output_error_is_equation_error_through_1_over_a_eq_4_7_4():
    x, y = _record(1500, noise=1.0)
    model = arx.least_squares(x, y, 0.05)
    oe = validate.output_error(model, x, y)
    ee = validate.equation_error(model, x, y)
    num, den = model.filter_coefficients()
    assert np.allclose(oe, scipy.signal.lfilter([1.0], den, ee), atol=1e-8)
    assert np.all(ee[:3] == 0.0)


def test_fit_percent():
    y = np.array([0.0, 1.0, 2.0, 3.0])
    assert validate.fit_percent(y, y) == 100.0
    assert validate.fit_percent(y, np.full(4, 1.5)) == pytest.approx(0.0)
    assert validate.fit_percent(y, y + 0.5) == pytest.approx(100 * (1 - 1.0 / np.sqrt(5)))
    with pytest.raises(ValueError, match="varies"):
        validate.fit_percent(np.ones(4), np.ones(4))


def test_validate_summary_on_exact_model():
    x, y = _record(1000)
    v = validate.validate(MODEL, x, y)
    assert v.fit_percent == pytest.approx(100.0, abs=1e-6)
    assert v.equation_error_rms < 1e-9
    assert set(v.to_dict()) == {
        "fit_percent",
        "equation_error_mean",
        "equation_error_rms",
        "output_error_rms",
    }


def test_bad_initial():
    x, y = _record(100)
    with pytest.raises(ValueError, match="initial"):
        validate.simulate(MODEL, x, y, initial="first")
    with pytest.raises(ValueError, match="y is required"):
        validate.simulate(MODEL, x)


def test_estimated_start_recovers_a_record_that_was_moving_at_its_start():
    """compare's 'e': a record started mid-motion (position offset and speed) is matched
    exactly by the model's forced response plus the fitted free response."""
    den = np.poly([1.0, 0.0972323, 0.3817543])  # an exact integrator: an offset is free
    model = arx.ArxModel(b=B, a=-den[1:], dt=0.05)
    x = prbs.prbs_codes(0.5, 600).astype(float)
    y = scipy.signal.lfilter(np.r_[0.0, B], den, x)
    tail_x, tail_y = x[200:], y[200:] + 37.0  # the state at sample 200 is not rest
    sim = validate.simulate_estimated_start(model, tail_x, tail_y)
    assert np.allclose(sim, tail_y, atol=1e-7)
    # from rest it is off by the state it leaves out
    assert validate.fit_percent(tail_y, validate.simulate(model, tail_x, initial="zero")) < 50


def _predict_loop(model, x, y, k):
    """ŷ(t | t − k) by restarting the difference equation at every t − k (brute force)."""
    n = model.order
    out = y.astype(float).copy()
    for t in range(n + k, y.size):
        hist = list(y[t - k - n + 1 : t - k + 1])  # the last n measured, up to t − k
        for s in range(t - k + 1, t + 1):
            past = hist[::-1]
            v = sum(a * past[i] for i, a in enumerate(model.a))
            v += sum(b * x[s - j - model.nk] for j, b in enumerate(model.b))
            hist.append(v)
        out[t] = hist[-1]
    return out


@pytest.mark.parametrize("k", [1, 3, 10])
def test_k_step_prediction_matches_a_brute_force_restart(k):
    x, y = _record(120, noise=0.3)
    assert np.allclose(
        validate.predict(MODEL, x, y, k)[k + 3 :], _predict_loop(MODEL, x, y, k)[k + 3 :], atol=1e-9
    )


def test_one_step_prediction_of_the_exact_model_is_the_record():
    x, y = _record(300)
    assert np.allclose(validate.predict(MODEL, x, y, 1), y, atol=1e-9)
    with pytest.raises(ValueError, match="horizon"):
        validate.predict(MODEL, x, y, 0)


def _random_filters(count, seed=11):
    """Random filters of orders 1..5 (some den[0] ≠ 1, some zero and -0.0 coefficients)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.integers(1, 6))
        num = rng.standard_normal(n + 1) * 10.0 ** rng.integers(-4, 4)
        num[rng.random(n + 1) < 0.2] = 0.0
        num[rng.random(n + 1) < 0.1] = -0.0
        den = rng.standard_normal(n + 1)
        den[0] = 1.0 if rng.random() < 0.7 else rng.uniform(0.5, 2.0)
        yield n, num, den, rng.standard_normal((2, n)) * 1e3


def test_record_state_is_lfiltic_bit_for_bit():
    for n, num, den, (x0, y0) in _random_filters(500):
        want = scipy.signal.lfiltic(num, den, y0[::-1], x0[::-1])
        got = validate.record_state(num, den, x0, y0)
        assert got.tobytes() == want.tobytes(), (n, num, den)
        floats = (num.tolist(), den.tolist(), x0[::-1].tolist(), y0[::-1].tolist())
        assert validate.state_from_floats(*floats).tobytes() == want.tobytes()
    assert validate.record_state([0, 1, 2], [1, 0.5, 0.25], [1, 2], [3, 4]).tobytes() == (
        scipy.signal.lfiltic([0, 1, 2], [1, 0.5, 0.25], [4.0, 3.0], [2.0, 1.0]).tobytes()
    )
    with pytest.raises(ValueError, match="x0, y0"):
        validate.record_state(np.ones(4), np.ones(4), np.ones(2), np.ones(3))


def test_filter_from_is_lfilter_bit_for_bit():
    rng = np.random.default_rng(5)
    for _n, num, den, (zi, _) in _random_filters(300):
        x = rng.standard_normal(int(rng.integers(1, 400))) * 100.0
        want, want_zf = scipy.signal.lfilter(num, den, x, zi=zi)
        for through in (validate.filter_from, validate.filter_floats):
            got, got_zf = through(num, den, x, zi)
            assert got.tobytes() == want.tobytes() and got_zf.tobytes() == want_zf.tobytes()
    # anything but 1-D float64 arrays goes through lfilter itself
    got, got_zf = validate.filter_from([1.0, 0.5], [1, -0.25], np.arange(6), [0.5])
    want, want_zf = scipy.signal.lfilter([1.0, 0.5], [1, -0.25], np.arange(6), zi=[0.5])
    assert got.tobytes() == want.tobytes() and got_zf.tobytes() == want_zf.tobytes()


def test_simulate_is_the_lfiltic_lfilter_simulation_bit_for_bit():
    x, y = _record(700, noise=0.4)
    num, den = MODEL.filter_coefficients()
    zi = scipy.signal.lfiltic(num, den, y[:3][::-1], x[:3][::-1])
    want = np.r_[y[:3], scipy.signal.lfilter(num, den, x[3:], zi=zi)[0]]
    assert validate.simulate(MODEL, x, y).tobytes() == want.tobytes()
    zero = validate.simulate(MODEL, x, initial="zero")
    assert zero.tobytes() == scipy.signal.lfilter(num, den, x).tobytes()
