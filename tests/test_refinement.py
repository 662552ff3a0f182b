"""Output-error refinement (thesis §4.7, eq. 4.7-4) and the integrator model class (eq. 5.2-5)."""

import numpy as np
import pytest
import scipy.signal

from identification import arx, d2c, prbs, refinement, validate

B = np.array([0.02507851, 0.03633119, 0.02122747])
DEN = np.poly([0.9999464, 0.0972323, 0.3817543])
MODEL = arx.ArxModel(b=B, a=-DEN[1:], dt=0.05)


def _record(n=2000):
    x = prbs.prbs_codes(0.5, n).astype(float)
    return x, scipy.signal.lfilter(np.r_[0.0, B], DEN, x)


def test_output_error_refinement_moves_toward_truth_under_output_noise():
    # Stable plant with white measurement noise: LS is biased, OE is consistent.
    b = np.array([0.2, 0.1, 0.05])
    den = np.poly([0.8, 0.5, 0.2])
    x = prbs.prbs_codes(1.0, 4095).astype(float)
    clean = scipy.signal.lfilter(np.r_[0.0, b], den, x)
    y = clean + np.random.default_rng(0).normal(0.0, 20.0, x.size)
    ls = arx.least_squares(x, y, 0.05)
    ref = refinement.refine_output_error(ls, x, y)
    truth = np.r_[b, -den[1:]]
    err_ls = np.linalg.norm(ls.theta - truth)
    err_oe = np.linalg.norm(ref.model.theta - truth)
    assert err_oe < 0.5 * err_ls
    assert ref.fit_after_percent >= ref.fit_before_percent
    expected = 100 * (ref.model.theta - ls.theta) / np.abs(ls.theta)
    assert np.allclose(ref.change_percent, expected)
    assert ref.max_change_percent == pytest.approx(np.max(np.abs(expected)))
    assert ref.converged


def test_refinement_of_exact_model_does_not_move():
    x, y = _record(1000)
    ref = refinement.refine_output_error(MODEL, x, y)
    assert ref.max_change_percent < 1e-3
    assert ref.fit_after_percent == pytest.approx(100.0, abs=1e-6)


@pytest.mark.parametrize(
    "k, t3, t4, dt", [(3.0, 0.02, 0.05, 0.05), (15.0, 0.01, 0.077, 0.02), (1.0, 0.03, 0.03, 0.05)]
)
def test_zoh_integrator_model_matches_sample_system(k, t3, t4, dt):
    import control

    model = refinement.zoh_integrator_model(k, t3, t4, dt)
    g = control.tf([k], np.polymul([t3 * t4, t3 + t4, 1.0], [1.0, 0.0]))
    ref = control.sample_system(g, dt, "zoh")
    num, den = model.filter_coefficients()
    rden = ref.den[0][0] / ref.den[0][0][0]
    rnum = np.trim_zeros(ref.num[0][0], "f") / ref.den[0][0][0]
    assert np.allclose(den, rden, atol=1e-9)
    assert np.allclose(num[1:], rnum, rtol=1e-6, atol=1e-12)


def _zoh_by_polymul(k, t3, t4, dt):
    """The ZOH model's coefficients by numpy's polynomial products (the reference)."""
    if abs(t3 - t4) < 1e-7 * max(t3, t4):
        t4 = t3 * (1 + 1e-7)
    c3, c4 = np.exp(-dt / t3), np.exp(-dt / t4)
    z1, p3, p4 = np.array([1.0, -1.0]), np.array([1.0, -c3]), np.array([1.0, -c4])
    den = np.polymul(z1, np.polymul(p3, p4))
    z1sq = np.polymul(z1, z1)
    num = np.polysub(dt * np.polymul(p3, p4), (t3 + t4) * den)
    num = np.polyadd(num, t3**2 / (t3 - t4) * np.polymul(z1sq, p4))
    num = np.polysub(num, t4**2 / (t3 - t4) * np.polymul(z1sq, p3))
    return k * num[1:], -den[1:]


def test_zoh_integrator_model_is_the_polynomial_products_bit_for_bit():
    """Written out term by term, the coefficients are np.polymul's to the last bit (the
    fits difference them), signed zeros of an underflowed pole included."""
    rng = np.random.default_rng(4)
    for i in range(400):
        k, t3, t4 = rng.lognormal(0, 3), np.exp(rng.uniform(-9, 3)), np.exp(rng.uniform(-9, 3))
        if i % 2:
            k, t3, t4 = float(k), float(t3), float(t4)
        if i % 5 == 0:
            t4 = t3 * (1 + rng.uniform(-1e-8, 1e-8))
        dt = (0.05, 0.02, rng.uniform(1e-4, 1.0))[i % 3]
        model = refinement.zoh_integrator_model(k, t3, t4, dt)
        b, a = _zoh_by_polymul(k, t3, t4, dt)
        assert model.b.tobytes() == b.tobytes() and model.a.tobytes() == a.tobytes()


def test_a_residual_within_bounds_is_kept_and_one_beyond_them_replaced_bit_for_bit():
    """The residual's guard: within ±big it returns the vector itself (what the clipping
    would return, signed zeros included); a NaN, an infinity or a value past ±big is
    replaced by ±big as np.nan_to_num and np.clip do."""
    big = 1e6
    inside = np.array([0.0, -0.0, 1.5, -big, big, -3e5])
    assert refinement._bounded(inside, big) is inside
    reference = np.clip(np.nan_to_num(inside, nan=big, posinf=big, neginf=-big), -big, big)
    assert reference.tobytes() == inside.tobytes()
    for bad in (np.nan, np.inf, -np.inf, 2 * big, -np.nextafter(big, np.inf)):
        err = np.r_[inside, bad]
        want = np.clip(np.nan_to_num(err, nan=big, posinf=big, neginf=-big), -big, big)
        got = refinement._bounded(err, big)
        assert got is not err and got.tobytes() == want.tobytes()


def test_refine_integrator_model_recovers_time_constants():
    x = prbs.prbs_codes(0.5, 1500).astype(float)
    truth = refinement.zoh_integrator_model(3.4, 0.023, 0.041, 0.05)
    clean = validate.simulate(truth, x, initial="zero")
    # Exact data: exact recovery. ADC-quantised data (±½ code): within 6 %.
    for y, rel_k, rel_t in ((clean, 1e-6, 1e-4), (np.round(clean), 2e-3, 0.06)):
        ref = refinement.refine_integrator_model(x, y, 0.05, start=(3.0, 0.0125, 0.05))
        assert ref.structure == "zoh-integrator"
        form = d2c.thesis_form(d2c.d2c(ref.model.tf(), integrator=True))
        assert form.k == pytest.approx(3.4, rel=rel_k)
        assert sorted([form.T3, form.T4]) == pytest.approx([0.023, 0.041], rel=rel_t)
        assert ref.fit_after_percent > 99.5


def test_increment_output_error_recovers_the_model_and_resists_velocity_disturbances():
    x = prbs.prbs_codes(0.5, 1500).astype(float)
    truth = refinement.zoh_integrator_model(3.4, 0.023, 0.041, 0.05)
    clean = validate.simulate(truth, x, initial="zero")
    ref = refinement.refine_integrator_model(
        x, clean, 0.05, start=(3.0, 0.0125, 0.05), error="increments"
    )
    assert ref.structure == "zoh-integrator/increments"
    form = d2c.thesis_form(d2c.d2c(ref.model.tf(), integrator=True))
    assert form.k == pytest.approx(3.4, rel=1e-6)
    assert sorted([form.T3, form.T4]) == pytest.approx([0.023, 0.041], rel=1e-4)
    assert ref.increment_fit_percent > 99.9 and ref.fit_after_percent > 99.9
    # A disturbance on the velocity (white in the increments, a random walk in position,
    # like the dead-space's loss at each reversal): the position output error of eq. 4.7-4
    # bends the model to follow the drift, the increment output error does not.
    y = clean + np.cumsum(np.random.default_rng(1).normal(0.0, 2.0, x.size))
    out = {}
    for error in ("output", "increments"):
        r = refinement.refine_integrator_model(x, y, 0.05, start=(3.0, 0.0125, 0.05), error=error)
        out[error] = d2c.thesis_form(d2c.d2c(r.model.tf(), integrator=True))
    inc, pos = out["increments"], out["output"]
    assert inc.k == pytest.approx(3.4, rel=0.02)
    assert sorted([inc.T3, inc.T4]) == pytest.approx([0.023, 0.041], rel=0.06)
    assert abs(pos.k / 3.4 - 1) > 3 * abs(inc.k / 3.4 - 1)
    assert abs(max(pos.T3, pos.T4) / 0.041 - 1) > 0.3


def test_increment_output_error_bad_arguments():
    x = prbs.prbs_codes(0.5, 100).astype(float)
    y = validate.simulate(
        refinement.zoh_integrator_model(3.4, 0.023, 0.041, 0.05), x, initial="zero"
    )
    with pytest.raises(ValueError, match="error must be"):
        refinement.refine_integrator_model(x, y, 0.05, start=(3.0, 0.01, 0.05), error="velocity")
    with pytest.raises(ValueError, match="too few samples"):
        refinement.refine_integrator_model(
            x[:5], y[:5], 0.05, start=(3.0, 0.01, 0.05), error="increments"
        )


def test_motion_sign():
    s = refinement.motion_sign(np.array([0.0, 2.0, 2.0, 1.0, 5.0]))
    assert s.tolist() == [1.0, 0.0, -1.0, 1.0, 0.0]
    with pytest.raises(ValueError, match="y must be"):
        refinement.motion_sign(np.array([1.0]))


def test_coulomb_nuisance_term_recovers_friction_and_time_constants():
    # Data from y = G(z)(x - f·s) with s the sign of the motion of the data itself
    # (fixed point of the implicit friction law, reached by iteration), f = 12 codes of
    # a ±102-code PRBS. The plain fit is biased; the Coulomb term recovers the truth.
    x = prbs.prbs_codes(0.5, 1500).astype(float)
    truth = refinement.zoh_integrator_model(3.4, 0.023, 0.041, 0.05)
    y = validate.simulate(truth, x, initial="zero")
    for _ in range(50):
        s = refinement.motion_sign(y)
        y_new = validate.simulate(truth, x - 12.0 * s, initial="zero")
        if np.array_equal(refinement.motion_sign(y_new), s):
            y = y_new
            break
        y = y_new
    assert np.array_equal(refinement.motion_sign(y), s)
    start = (3.0, 0.0125, 0.05)
    plain = refinement.refine_integrator_model(x, y, 0.05, start=start)
    fitted = refinement.refine_integrator_model(x, y, 0.05, start=start, coulomb=True)
    assert fitted.structure == "zoh-integrator+coulomb" and plain.coulomb_codes is None
    assert fitted.coulomb_codes == pytest.approx(12.0, rel=1e-4)
    form = d2c.thesis_form(d2c.d2c(fitted.model.tf(), integrator=True))
    assert form.k == pytest.approx(3.4, rel=1e-5)
    assert sorted([form.T3, form.T4]) == pytest.approx([0.023, 0.041], rel=1e-4)
    assert fitted.fit_after_percent > plain.fit_after_percent
    assert fitted.to_dict()["coulomb_codes"] == fitted.coulomb_codes
