"""SYSID1's PRBS (thesis §4.4, App. D): period, states, eq. 4.4-1 and eq. 4.4-2."""

import numpy as np
import pytest

from identification import prbs


def test_period_is_4095_and_starts_with_register_all_ones():
    bits = prbs.prbs_bits(2 * prbs.PERIOD)
    assert prbs.PERIOD == 4095
    assert np.array_equal(bits[:4095], bits[4095:])
    # No shorter period divides 4095 = 3²·5·7·13.
    for d in (
        3,
        5,
        7,
        9,
        13,
        15,
        21,
        35,
        39,
        45,
        63,
        65,
        91,
        105,
        117,
        195,
        273,
        315,
        455,
        585,
        819,
        1365,
    ):
        assert not np.array_equal(bits[:4095], np.roll(bits[:4095], d))
    # Register all ones: the first 12 outputs are stage 12, 11, ... of the start, all ones.
    assert bits[:12].all()


def test_every_nonzero_state_once():
    states = prbs.register_states()
    codes = states.astype(np.int64) @ (1 << np.arange(12))
    assert len(set(codes.tolist())) == 4095
    assert 0 not in codes
    assert codes[0] == 4095


def test_feedback_is_b2_b10_b11_b12():
    states = prbs.register_states(50)
    for k in range(49):
        s = states[k]
        assert states[k + 1][0] == (s[1] ^ s[9] ^ s[10] ^ s[11])
        assert np.array_equal(states[k + 1][1:], s[:-1])


def test_balance_one_more_one_than_zero():
    bits = prbs.prbs_bits()
    assert bits.sum() == 2048


@pytest.mark.parametrize(
    "level, high, low",
    [(0.5, 102, -102), (10.0, 2047, -2048), (1.0, 205, -205), (2.5, 512, -512), (0.05, 10, -10)],
)
def test_levels_as_sysid1(level, high, low):
    assert prbs.prbs_levels(level) == (high, low)
    codes = prbs.prbs_codes(level)
    assert set(np.unique(codes).tolist()) == {high, low}


@pytest.mark.parametrize("level", [0.0, -1.0, 10.01, float("nan")])
def test_bad_level(level):
    with pytest.raises(ValueError, match="level_v"):
        prbs.prbs_levels(level)


def test_rotation_matches_sysid2_restart():
    base = prbs.prbs_codes(0.5)
    nstart = 17
    rotated = prbs.rotate(base, nstart)
    # SYSID2: X(I) = PRBS(I+NSTART) for I = 1..4095−NSTART, then PRBS(1..NSTART).
    assert np.array_equal(rotated[: 4095 - nstart], base[nstart:])
    assert np.array_equal(rotated[4095 - nstart :], base[:nstart])
    assert np.array_equal(prbs.prbs_codes(0.5, rotation=nstart), rotated)
    with pytest.raises(ValueError, match="delay"):
        prbs.rotate(base, 0)
    with pytest.raises(ValueError, match="rotation"):
        prbs.prbs_bits(rotation=4095)


def test_autocorrelation_is_two_valued_eq_4_4_1():
    x = np.where(prbs.prbs_bits(), 1.0, -1.0)
    acf = prbs.periodic_autocorrelation(x)
    assert acf[0] == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(acf[1:], -1.0 / 4095, atol=1e-12)
    clock = 0.05
    theory = prbs.autocorrelation_eq_4_4_1(np.arange(4095) * clock, clock)
    assert np.allclose(acf, theory, atol=1e-12)
    # Between clock instants eq. 4.4-1 is the triangle: half-way at τ = Tc/2.
    half = prbs.autocorrelation_eq_4_4_1(np.array([clock / 2, 4095 * clock]), clock)
    assert half[0] == pytest.approx(0.5 * (1 - 1 / 4095), rel=1e-12)
    assert half[1] == pytest.approx(1.0, abs=1e-12)


def test_line_spectrum_eq_4_4_2():
    x = np.where(prbs.prbs_bits(), 1.0, -1.0)
    lines = np.arange(0, 3 * 4095)
    measured = prbs.held_line_power(x, lines)
    theory = prbs.line_power_eq_4_4_2(lines)
    assert measured[0] == pytest.approx(1 / 4095**2, rel=1e-9)
    big = theory > 1e-12
    assert np.allclose(measured[big], theory[big], rtol=1e-9)
    # Nulls at multiples of the clock frequency f_c = L/(L·Tc).
    assert np.all(measured[[4095, 8190]] < 1e-20)
    # Parseval for the held signal: the two-sided lines sum to the mean square 1; the
    # tail beyond |r| = 3L holds about 2/(6π²) = 0.034 of it.
    two_sided = theory[0] + 2 * theory[1:].sum()
    assert two_sided == pytest.approx(1.0 - 1 / (3 * np.pi**2), abs=0.003)
