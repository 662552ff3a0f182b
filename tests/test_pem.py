"""Prediction-error estimates of OE, ARMAX, BJ and ARX on simulated systems of known
coefficients: the truth within the 95 % intervals."""

import numpy as np
import pytest
import scipy.signal

from identification import pem

DT = 0.05


def _polys(**kw):
    return {p: np.asarray(kw.get(p, []), dtype=float) for p in "abcdf"}


#: Each class's true polynomials (1 + c1 q⁻¹ + … convention) and its orders.
CASES = {
    "armax": (_polys(a=[-1.5, 0.7], b=[1.0, 0.5], c=[-0.2]), {"na": 2, "nb": 2, "nc": 1}),
    "oe": (_polys(b=[0.5, 0.3], f=[-1.2, 0.5]), {"nb": 2, "nf": 2}),
    "bj": (
        _polys(b=[0.5, 0.3], c=[0.4], d=[-0.7], f=[-1.2, 0.5]),
        {"nb": 2, "nc": 1, "nd": 1, "nf": 2},
    ),
    "arx": (_polys(a=[-1.5, 0.7], b=[1.0, 0.5]), {"na": 2, "nb": 2}),
}


def simulate(p, nk, n, seed, noise=0.1):
    """y of A y = B/F u(t−nk) + C/D e for a random ±1 input."""
    rng = np.random.default_rng(seed)
    u = rng.choice([-1.0, 1.0], n)
    e = noise * rng.standard_normal(n)
    monic = lambda c: np.r_[1.0, c]  # noqa: E731
    w = scipy.signal.lfilter(np.r_[np.zeros(nk), p["b"]], monic(p["f"]), u)
    v = scipy.signal.lfilter(monic(p["c"]), monic(p["d"]), e)
    return u, scipy.signal.lfilter([1.0], monic(p["a"]), w + v)


@pytest.mark.parametrize("kind", sorted(CASES))
def test_the_truth_lies_in_the_intervals(kind):
    polys, orders = CASES[kind]
    truth = np.concatenate([polys[p] for p in "abcdf"])
    inside = total = 0
    for seed in range(10):
        u, y = simulate(polys, 1, 1000, seed)
        ci = pem.estimate(kind, u, y, DT, **orders).intervals()
        inside += int(np.sum((ci[:, 0] <= truth) & (truth <= ci[:, 1])))
        total += truth.size
    assert inside >= 0.9 * total


def test_oe_of_a_noise_free_system_is_exact_and_its_tf_is_b_over_f():
    polys, orders = CASES["oe"]
    u, y = simulate(polys, 2, 400, 0, noise=0.0)
    m = pem.estimate("oe", u, y, DT, nk=2, **orders)
    assert m.b == pytest.approx(polys["b"], abs=1e-8) and m.f == pytest.approx(polys["f"], abs=1e-8)
    g = m.tf()
    z = np.exp(1j * np.array([0.3, 3.0]) * DT)
    ref = (
        np.polyval(polys["b"][::-1], 1 / z)
        * z**-2
        / np.polyval(np.r_[1.0, polys["f"]][::-1], 1 / z)
    )
    assert g(z) == pytest.approx(ref, rel=1e-7)


def test_bad_class_orders_and_records_are_refused():
    u, y = simulate(*CASES["oe"][:1], 1, 200, 0)
    with pytest.raises(ValueError, match="unknown model class"):
        pem.estimate("narx", u, y, DT, nb=2)
    with pytest.raises(ValueError, match="needs every order"):
        pem.estimate("bj", u, y, DT, nb=2, nf=2)
    with pytest.raises(ValueError, match="equal length"):
        pem.estimate("oe", u[:-1], y, DT, nb=2, nf=2)


def _layout(kind, orders):
    free = pem.CLASSES[kind]
    return pem._Layout({p: orders.get(f"n{p}", 0) if p in free else 0 for p in "abcdf"})


@pytest.mark.parametrize("nk", [1, 2])
@pytest.mark.parametrize("kind", sorted(CASES))
def test_the_gradient_is_the_finite_difference_of_the_error(kind, nk):
    from identification.uncertainty import jacobian_fd

    polys, orders = CASES[kind]
    u, y = simulate(polys, nk, 300, 0)
    layout = _layout(kind, orders)
    theta = np.concatenate([polys[p] for p in "abcdf"]) + 0.01
    fd = jacobian_fd(lambda t: pem._prediction_error(t, layout, u, y, nk), theta)
    exact = pem._gradient(theta, layout, u, y, nk)
    np.testing.assert_allclose(exact, fd, atol=1e-7 * np.max(np.abs(fd)))


def test_on_white_errors_the_covariance_is_lambda_times_the_inverse():
    rng = np.random.default_rng(1)
    psi = rng.standard_normal((500, 3)) * [1.0, 1e3, 1e-3]
    e = rng.standard_normal(500)
    lam = e @ e / (500 - 3)
    np.testing.assert_allclose(
        pem.asymptotic_covariance(psi, e, lags=0), lam * np.linalg.inv(psi.T @ psi), rtol=1e-9
    )
    assert pem.lag_window(4000) == 63
    with pytest.raises(ValueError, match="more errors"):
        pem.asymptotic_covariance(psi[:3], e[:3])


def _oe_with_coloured_noise(seed, n=1000, hold=6, pole=0.9):
    """The OE case's plant, a PRBS-like input held ``hold`` samples, AR(1) output noise."""
    polys = CASES["oe"][0]
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.choice([-1.0, 1.0], n // hold + 1), hold)[:n]
    w = scipy.signal.lfilter(np.r_[0.0, polys["b"]], np.r_[1.0, polys["f"]], u)
    return u, w + scipy.signal.lfilter([0.1], [1.0, -pole], rng.standard_normal(n))


def test_oe_intervals_hold_on_coloured_noise_where_the_white_figure_understates():
    """OE of a record whose disturbance is coloured (the model's noise description is
    wrong): over 40 seeds the variance of F's estimate matches the spread with the
    errors' autocovariance, and the white λ(ΨᵀΨ)⁻¹ understates it."""
    polys, orders = CASES["oe"]
    truth = np.r_[polys["b"], polys["f"]]
    layout = _layout("oe", orders)
    thetas, ljung, white = [], [], []
    for seed in range(40):
        u, y = _oe_with_coloured_noise(seed)
        m = pem.estimate("oe", u, y, DT, **orders)
        psi = pem._gradient(m.theta, layout, u, y, 1)
        e = pem._prediction_error(m.theta, layout, u, y, 1)
        thetas.append(m.theta)
        ljung.append(np.diag(m.covariance))
        white.append(np.diag(pem.asymptotic_covariance(psi, e, lags=0)))
    spread = np.mean((np.array(thetas) - truth) ** 2, axis=0)[2:]
    assert np.all(
        (np.mean(ljung, axis=0)[2:] / spread > 0.75) & (np.mean(ljung, axis=0)[2:] / spread < 1.5)
    )
    assert np.all(np.mean(white, axis=0)[2:] / spread < 0.65)
    inside = np.abs(np.array(thetas) - truth) <= 1.96 * np.sqrt(np.array(ljung))
    assert inside.mean() >= 0.9


def test_on_the_quantised_joint_model_the_oe_intervals_hold_the_truth():
    """The body's linear model at a 10 ms clock, its output rounded to whole ADC codes
    (the twin's only disturbance on a frictionless joint): OE(3,3,1)'s 95 % intervals
    hold every true coefficient in 9 of 10 PRBS rotations (the twin itself: the slow
    test of test_structures)."""
    from conftest import BODY_PARAMS

    from identification import prbs, refinement, validate, workflow

    lin = workflow.linearised_model(BODY_PARAMS)
    truth = refinement.zoh_integrator_model(lin.k, lin.T3, lin.T4, 0.01)
    coefficients = np.r_[truth.b, -truth.a]
    held = 0
    for r in range(10):
        x = prbs.prbs_codes(0.5, 4095, (1200 * r) % 4095)[:1200].astype(float)
        y = np.round(validate.simulate(truth, x, initial="zero"))
        ci = pem.estimate("oe", x, y, 0.01, nk=1, nb=3, nf=3).intervals()
        held += bool(np.all((ci[:, 0] <= coefficients) & (coefficients <= ci[:, 1])))
    assert held >= 9


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(CASES))
def test_over_a_hundred_seeds_the_intervals_hold_the_truth(kind):
    """Each class on its own simulated system, 100 seeds: the 95 % intervals hold at
    least 93 % of the true coefficients (docs/decisions.md#pem-covariance)."""
    polys, orders = CASES[kind]
    truth = np.concatenate([polys[p] for p in "abcdf"])
    inside = []
    for seed in range(100):
        ci = pem.estimate(kind, *simulate(polys, 1, 1000, seed), DT, **orders).intervals()
        inside.append((ci[:, 0] <= truth) & (truth <= ci[:, 1]))
    assert np.mean(inside) >= 0.93


def test_a_constant_input_offset_is_estimated_with_its_interval():
    """OE of an integrating plant driven by u + o (a load torque is a drive offset): the
    offset and F within their intervals; without the offset F takes a root beyond 1."""
    polys = {"b": np.array([0.02, 0.03]), "f": np.poly([1.0, 0.8])[1:]}
    rng = np.random.default_rng(4)
    u = rng.choice([-1.0, 1.0], 1500)
    y = scipy.signal.lfilter([0.0, *polys["b"]], [1.0, *polys["f"]], u + 0.1)
    y = y + 0.01 * rng.standard_normal(u.size)
    m = pem.estimate("oe", u, y, DT, nb=2, nf=2, offset=True)
    truth = np.r_[polys["b"], polys["f"], 0.1]
    ci = m.intervals()
    assert m.theta.size == 5 and np.all((ci[:, 0] <= truth) & (truth <= ci[:, 1]))
    assert m.to_dict()["offset"] == pytest.approx(0.1, abs=0.01)
    plain = pem.estimate("oe", u, y, DT, nb=2, nf=2)
    assert plain.offset is None and "offset" not in plain.to_dict()
    assert np.max(np.abs(np.roots(np.r_[1.0, plain.f]))) > 1.0 + 1e-5


@pytest.mark.parametrize("kind", ["oe", "bj", "armax"])
def test_with_an_offset_the_gradient_is_the_finite_difference_of_the_error(kind):
    from identification.uncertainty import jacobian_fd

    polys, orders = CASES[kind]
    u, y = simulate(polys, 1, 300, 0)
    free = pem.CLASSES[kind]
    layout = pem._Layout({p: orders.get(f"n{p}", 0) if p in free else 0 for p in "abcdf"}, True)
    theta = np.r_[np.concatenate([polys[p] for p in "abcdf"]) + 0.01, 0.2]
    fd = jacobian_fd(lambda t: pem._prediction_error(t, layout, u, y, 1), theta)
    np.testing.assert_allclose(
        pem._gradient(theta, layout, u, y, 1), fd, atol=1e-7 * np.max(np.abs(fd))
    )
