"""N4SID (nfoursid) with jackknife intervals: a known second-order system."""

import control
import numpy as np
import pytest

from identification import subspace

DT = 0.05
TRUE = control.tf([0.5, 0.3], [1.0, -1.2, 0.5], DT)  # poles 0.6 ± 0.374j


def _record(seed, n=1000, noise=0.05):
    rng = np.random.default_rng(seed)
    u = rng.choice([-1.0, 1.0], n)
    _, y = control.forced_response(TRUE, U=u)
    return u, y + noise * rng.standard_normal(n)


def test_poles_and_response_of_a_known_system_within_intervals():
    m = subspace.n4sid(*_record(0), DT, 2, block_rows=6)
    ci = np.array(m.poly_ci95)
    truth = np.array([-1.2, 0.5])
    assert np.all((ci[:, 0] <= truth) & (truth <= ci[:, 1]))
    z = np.exp(1j * np.array([0.5, 5.0, 30.0]) * DT)
    assert np.abs(m.ss()(z)) == pytest.approx(np.abs(TRUE(z)), rel=0.02)


@pytest.mark.slow
def test_the_intervals_hold_the_truth_over_ten_seeds():
    truth = np.array([-1.2, 0.5])
    inside = 0
    for seed in range(10):
        ci = np.array(subspace.n4sid(*_record(seed, 2000), DT, 2).poly_ci95)
        inside += int(np.sum((ci[:, 0] <= truth) & (truth <= ci[:, 1])))
    assert inside >= 18


def test_bad_orders_and_records_are_refused():
    u, y = _record(0, 200)
    with pytest.raises(ValueError, match="order"):
        subspace.n4sid(u, y, DT, 0)
    with pytest.raises(ValueError, match="too few"):
        subspace.n4sid(u, y, DT, 2, block_rows=10)
    with pytest.raises(ValueError, match="equal length"):
        subspace.n4sid(u[:-1], y, DT, 2)


def test_the_transfer_coefficients_and_their_covariance_follow_the_state_space_model():
    m = subspace.n4sid(*_record(1), DT, 2, block_rows=6)
    c = np.array(m.tf_coefficients)
    z = np.exp(1j * np.array([0.5, 5.0]) * DT)
    zi = 1 / z
    g = np.polyval(c[:3][::-1], zi) / np.polyval(np.r_[1.0, c[3:]][::-1], zi)
    np.testing.assert_allclose(g, m.ss()(z), rtol=1e-9)
    np.testing.assert_allclose(m.response(c, z), g, rtol=1e-12)
    cov = np.array(m.tf_covariance)
    assert cov.shape == (5, 5) and np.all(np.linalg.eigvalsh(cov) > -1e-12)
    assert subspace.n4sid(*_record(1), DT, 2, block_rows=6, intervals=False).tf_covariance == []
