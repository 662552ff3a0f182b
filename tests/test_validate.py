"""Model validation (thesis §4.7, eq. 4.7-4, SYSID3's modelled output) and OE refinement."""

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


def test_output_error_refinement_moves_toward_truth_under_output_noise():
    # Stable plant with white measurement noise: LS is biased, OE is consistent.
    b = np.array([0.2, 0.1, 0.05])
    den = np.poly([0.8, 0.5, 0.2])
    x = prbs.prbs_codes(1.0, 4095).astype(float)
    clean = scipy.signal.lfilter(np.r_[0.0, b], den, x)
    y = clean + np.random.default_rng(0).normal(0.0, 20.0, x.size)
    ls = arx.least_squares(x, y, 0.05)
    ref = validate.refine_output_error(ls, x, y)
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
    ref = validate.refine_output_error(MODEL, x, y)
    assert ref.max_change_percent < 1e-3
    assert ref.fit_after_percent == pytest.approx(100.0, abs=1e-6)


def test_bad_initial():
    x, y = _record(100)
    with pytest.raises(ValueError, match="initial"):
        validate.simulate(MODEL, x, y, initial="first")
    with pytest.raises(ValueError, match="y is required"):
        validate.simulate(MODEL, x)


@pytest.mark.parametrize("k, t3, t4, dt", [(3.0, 0.02, 0.05, 0.05), (15.0, 0.01, 0.077, 0.02),
                                           (1.0, 0.03, 0.03, 0.05)])  # fmt: skip
def test_zoh_integrator_model_matches_sample_system(k, t3, t4, dt):
    import control

    model = validate.zoh_integrator_model(k, t3, t4, dt)
    g = control.tf([k], np.polymul([t3 * t4, t3 + t4, 1.0], [1.0, 0.0]))
    ref = control.sample_system(g, dt, "zoh")
    num, den = model.filter_coefficients()
    rden = ref.den[0][0] / ref.den[0][0][0]
    rnum = np.trim_zeros(ref.num[0][0], "f") / ref.den[0][0][0]
    assert np.allclose(den, rden, atol=1e-9)
    assert np.allclose(num[1:], rnum, rtol=1e-6, atol=1e-12)


def test_refine_integrator_model_recovers_time_constants():
    x = prbs.prbs_codes(0.5, 1500).astype(float)
    truth = validate.zoh_integrator_model(3.4, 0.023, 0.041, 0.05)
    from identification import d2c

    clean = validate.simulate(truth, x, initial="zero")
    # Exact data: exact recovery. ADC-quantised data (±½ code): within 6 %.
    for y, rel_k, rel_t in ((clean, 1e-6, 1e-4), (np.round(clean), 2e-3, 0.06)):
        ref = validate.refine_integrator_model(x, y, 0.05, start=(3.0, 0.0125, 0.05))
        assert ref.structure == "zoh-integrator"
        form = d2c.thesis_form(d2c.d2c(ref.model.tf(), integrator=True))
        assert form.k == pytest.approx(3.4, rel=rel_k)
        assert sorted([form.T3, form.T4]) == pytest.approx([0.023, 0.041], rel=rel_t)
        assert ref.fit_after_percent > 99.5


def test_increment_output_error_recovers_the_model_and_resists_velocity_disturbances():
    x = prbs.prbs_codes(0.5, 1500).astype(float)
    truth = validate.zoh_integrator_model(3.4, 0.023, 0.041, 0.05)
    from identification import d2c

    clean = validate.simulate(truth, x, initial="zero")
    ref = validate.refine_integrator_model(x, clean, 0.05, start=(3.0, 0.0125, 0.05),
                                           error="increments")  # fmt: skip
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
        r = validate.refine_integrator_model(x, y, 0.05, start=(3.0, 0.0125, 0.05), error=error)
        out[error] = d2c.thesis_form(d2c.d2c(r.model.tf(), integrator=True))
    inc, pos = out["increments"], out["output"]
    assert inc.k == pytest.approx(3.4, rel=0.02)
    assert sorted([inc.T3, inc.T4]) == pytest.approx([0.023, 0.041], rel=0.06)
    assert abs(pos.k / 3.4 - 1) > 3 * abs(inc.k / 3.4 - 1)
    assert abs(max(pos.T3, pos.T4) / 0.041 - 1) > 0.3


def test_increment_output_error_bad_arguments():
    x = prbs.prbs_codes(0.5, 100).astype(float)
    y = validate.simulate(validate.zoh_integrator_model(3.4, 0.023, 0.041, 0.05), x, initial="zero")
    with pytest.raises(ValueError, match="error must be"):
        validate.refine_integrator_model(x, y, 0.05, start=(3.0, 0.01, 0.05), error="velocity")
    with pytest.raises(ValueError, match="too few samples"):
        validate.refine_integrator_model(x[:5], y[:5], 0.05, start=(3.0, 0.01, 0.05),
                                         error="increments")  # fmt: skip


def test_motion_sign():
    s = validate.motion_sign(np.array([0.0, 2.0, 2.0, 1.0, 5.0]))
    assert s.tolist() == [1.0, 0.0, -1.0, 1.0, 0.0]
    with pytest.raises(ValueError, match="y must be"):
        validate.motion_sign(np.array([1.0]))


def test_coulomb_nuisance_term_recovers_friction_and_time_constants():
    # Data from y = G(z)(x - f·s) with s the sign of the motion of the data itself
    # (fixed point of the implicit friction law, reached by iteration), f = 12 codes of
    # a ±102-code PRBS. The plain fit is biased; the Coulomb term recovers the truth.
    from identification import d2c

    x = prbs.prbs_codes(0.5, 1500).astype(float)
    truth = validate.zoh_integrator_model(3.4, 0.023, 0.041, 0.05)
    y = validate.simulate(truth, x, initial="zero")
    for _ in range(50):
        s = validate.motion_sign(y)
        y_new = validate.simulate(truth, x - 12.0 * s, initial="zero")
        if np.array_equal(validate.motion_sign(y_new), s):
            y = y_new
            break
        y = y_new
    assert np.array_equal(validate.motion_sign(y), s)
    start = (3.0, 0.0125, 0.05)
    plain = validate.refine_integrator_model(x, y, 0.05, start=start)
    fitted = validate.refine_integrator_model(x, y, 0.05, start=start, coulomb=True)
    assert fitted.structure == "zoh-integrator+coulomb" and plain.coulomb_codes is None
    assert fitted.coulomb_codes == pytest.approx(12.0, rel=1e-4)
    form = d2c.thesis_form(d2c.d2c(fitted.model.tf(), integrator=True))
    assert form.k == pytest.approx(3.4, rel=1e-5)
    assert sorted([form.T3, form.T4]) == pytest.approx([0.023, 0.041], rel=1e-4)
    assert fitted.fit_after_percent > plain.fit_after_percent
    assert fitted.to_dict()["coulomb_codes"] == fitted.coulomb_codes
