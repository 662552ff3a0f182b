"""ARX structure selection (arxstruc/selstruc): the true orders of simulated ARX systems."""

import numpy as np
import pytest
import scipy.signal

from identification import structures

DT = 0.05
#: (A's coefficients in the "+A_i y" sign of eq. 4.3-8, B, nk) of three ARX systems.
SYSTEMS = {
    "arx221": ([1.5, -0.7], [1.0, 0.5], 1),
    "arx322": ([0.9, 0.2, -0.3], [0.6, -0.4], 2),
    "arx131": ([0.8], [0.3, 0.5, 0.2], 1),
}


def simulate_arx(a, b, nk, n, seed, noise=0.1):
    """u: a random ±1 sequence; y: the ARX system with white equation noise."""
    rng = np.random.default_rng(seed)
    u = rng.choice([-1.0, 1.0], n)
    e = noise * rng.standard_normal(n)
    den = np.r_[1.0, -np.asarray(a)]
    y = scipy.signal.lfilter(np.r_[np.zeros(nk), b], den, u) + scipy.signal.lfilter([1.0], den, e)
    return u, y


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_mdl_selects_the_true_orders_in_nine_of_ten_seeds(name):
    a, b, nk = SYSTEMS[name]
    hits = 0
    for seed in range(10):
        u, y = simulate_arx(a, b, nk, 1200, seed)
        rows = structures.arx_grid((u[:600], y[:600]), (u[600:], y[600:]), DT)
        chosen = structures.select(rows)
        hits += (chosen.na, chosen.nb, chosen.nk) == (len(a), len(b), nk)
    assert hits >= 9


def test_scores_follow_their_definitions():
    u, y = simulate_arx(*SYSTEMS["arx221"], 800, 3)
    (row,) = structures.arx_grid((u[:400], y[:400]), (u[400:], y[400:]), DT, na=[2], nb=[2], nk=[1])
    n, d, v = row.equations, row.params, row.loss
    assert d == 4 and n == 400 - 2
    assert row.aic == pytest.approx(n * np.log(v) + 2 * d)
    assert row.fpe == pytest.approx(v * (1 + d / n) / (1 - d / n))
    assert row.mdl == pytest.approx(n * np.log(v) + d * np.log(n))
    assert v == pytest.approx(0.01, rel=0.25)  # the equation noise's variance


def test_bad_criterion_and_an_unfittable_grid_are_refused():
    u, y = simulate_arx(*SYSTEMS["arx221"], 100, 0)
    with pytest.raises(ValueError, match="criterion"):
        structures.select(structures.arx_grid((u, y), (u, y), DT), "bic")
    with pytest.raises(ValueError, match="no structure"):
        structures.arx_grid((u[:20], y[:20]), (u, y), DT, na=[9], nb=[9], nk=[1])
