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
