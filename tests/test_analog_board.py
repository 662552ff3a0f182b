"""Analog board (thesis §3.1, Tables 5.2-2, 5.5-1, 5.5-4, 3.1b-1; §4.2/§4.5 identification mode)."""

import math

import numpy as np
import pytest
from scipy import signal

from twin.analog_board import (
    DEFAULT_GAINS,
    DEFAULT_LAG_S,
    DEFAULT_SATURATION_V,
    AnalogBoard,
    GripperDrive,
)


def _board(rate=500.0):
    b = AnalogBoard(rate_hz=rate)
    b.power_on()
    return b


def test_defaults_are_the_thesis_components():
    b = _board()
    assert DEFAULT_GAINS == (124.0, 70.0, 54.0)  # Table 5.5-1
    assert DEFAULT_SATURATION_V == ((12.00, 12.25), (12.30, 12.50), (11.75, 12.80))  # 5.2-2
    assert DEFAULT_LAG_S == ((0.47, 1.0), (1.0, 2.2), (0.47, 1.5))  # Table 5.5-4
    for i, ch in enumerate(b.channels):
        assert (ch.gain, ch.sat_pos_v, ch.sat_neg_v) == (
            DEFAULT_GAINS[i],
            *DEFAULT_SATURATION_V[i],
        )
        assert (ch.lag_zero_s, ch.lag_pole_s) == DEFAULT_LAG_S[i]


@pytest.mark.parametrize("joint", [0, 1, 2])
def test_saturated_step_through_lag_matches_analytic(joint):
    # u = sat(A e) = Q; w(t) = Q (1 - (1 - T1/T2) exp(-t/T2)) at the sample instants
    b = _board(500.0)
    ch = b.channels[joint]
    h = b.period_s
    q = ch.sat_pos_v
    for k in range(400):
        v = b.update((9.0, 9.0, 9.0), (0.0, 0.0, 0.0), (0.0, 0.0))[joint]
        r = ch.lag_zero_s / ch.lag_pole_s
        expected = q * (1 - (1 - r) * math.exp(-k * h / ch.lag_pole_s))
        assert v == pytest.approx(expected, abs=1e-9)


def test_saturation_acts_before_the_lag_network():
    b = _board()
    ch = b.channels[0]
    v = b.update((5.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0))[0]
    # the first output is T1/T2 of the *saturated* amplifier output, not of A·e = 620 V
    assert v == pytest.approx(0.47 * ch.sat_pos_v, abs=1e-12)
    assert ch.amplified_v == ch.sat_pos_v
    v = b.update((-5.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0))[0]
    assert ch.amplified_v == -ch.sat_neg_v


def test_lag_discretisation_is_zoh_exact_against_scipy():
    rate = 400.0
    b = _board(rate)
    ch = b.channels[1]
    t1, t2 = ch.lag_zero_s, ch.lag_pole_s
    num, den, _ = signal.cont2discrete(([t1, 1.0], [t2, 1.0]), 1.0 / rate, method="zoh")
    rng = np.random.default_rng(1)
    errors = rng.uniform(-0.1, 0.1, 300)  # small: the amplifier stays linear
    u = ch.gain * errors
    ours = [b.update((0.0, e, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0))[1] for e in errors]
    ref = signal.lfilter(np.ravel(num), np.ravel(den), u)
    assert np.max(np.abs(np.array(ours) - ref)) < 1e-9


def test_dc_gain_and_error_sign():
    b = _board()
    for _ in range(20000):
        v = b.update((0.05, 0.05, 0.05), (0.0, 0.0, 0.0), (0.0, 0.0))
    for i in range(3):
        assert v[i] == pytest.approx(DEFAULT_GAINS[i] * 0.05, rel=1e-6)
    for _ in range(20000):
        v = b.update((0.0, 0.0, 0.0), (0.02, 0.02, 0.02), (0.0, 0.0))
    assert v[0] == pytest.approx(-124 * 0.02, rel=1e-6)


def test_settable_gain_and_lag():
    b = _board()
    b.set_gain("shoulder", 40.0)
    b.set_lag("shoulder", 0.5, 0.5)  # a unity network
    v = b.update((0.0, 0.1, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0))[1]
    assert v == pytest.approx(4.0, abs=1e-12)
    with pytest.raises(ValueError, match="gain"):
        b.set_gain("body", 0.0)
    with pytest.raises(ValueError, match="T2"):
        b.set_lag("elbow", 1.0, -1.0)
    with pytest.raises(ValueError, match="joint"):
        b.set_gain("wrist", 10.0)
    with pytest.raises(ValueError, match="rate_hz"):
        b.set_rate(1.0)


def test_identification_mode_opens_loop_and_bypasses_lag():
    b = _board()
    b.set_identification("elbow", True, dac_channel=1)
    ch = b.channels[2]
    assert ch.identification_gain == 16.0
    v = b.update((5.0, 5.0, 5.0), (3.0, 3.0, 3.0), (0.0, 0.5))[2]
    assert v == pytest.approx(16 * 0.5, abs=1e-12)  # no feedback, no lag
    v = b.update((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 2.0))[2]
    assert v == ch.sat_pos_v  # 32 V asked, the power stage saturates
    v = b.update((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, -2.0))[2]
    assert v == -ch.sat_neg_v
    with pytest.raises(ValueError, match="dac_channel"):
        b.set_identification("body", True, dac_channel=2)


@pytest.mark.parametrize(("register", "volts"), [(0, 0.0), (1, 12.0), (2, -12.0), (3, 0.0)])
def test_gripper_two_bit_drive(register, volts):
    # docs/thesis-errata.md#gripper-bits: GOPEN writes 1 (opens), GCLOSE writes 2 (closes); 00 and
    # 11
    # no action
    g = GripperDrive()
    assert g.voltage(register) == volts
    assert g.voltage(register | 0xFFC) == volts  # the 10 spare bits do nothing


def test_unpowered_board_gives_no_drive():
    b = AnalogBoard()
    assert b.update((5.0, 5.0, 5.0), (0.0, 0.0, 0.0), (0.0, 0.0)) == (0.0, 0.0, 0.0)
    assert b.gripper_voltage(1) == 0.0


def test_servo_function_is_update_bit_for_bit():
    """The scheduler's bound servo (AnalogBoard.servo_function) against update on a twin
    board, over changing references, Lab Master DAC volts and identification modes: the
    same armature voltages and channel states, bit for bit."""
    import random

    rng = random.Random(11)
    fast, general = _board(), _board()
    refs, lab = [0.0, 0.0, 0.0], [0.0, 0.0]
    servo = fast.servo_function(refs, lab)
    for k in range(2000):
        if k % 97 == 5:
            joint, on, dac = rng.randrange(3), rng.random() < 0.5, rng.randrange(2)
            for b in (fast, general):
                b.set_identification(joint, on, dac_channel=dac)
        refs[:] = [rng.uniform(-9, 9) for _ in range(3)]  # the live buffers change in place
        lab[:] = [rng.uniform(-9, 9) for _ in range(2)]
        pots = tuple(rng.uniform(-10, 10) for _ in range(3))
        assert servo(*pots) == general.update(tuple(refs), pots, tuple(lab))
        states = [(c.lag_state_v, c.armature_v) for c in fast.channels]
        assert states == [(c.lag_state_v, c.armature_v) for c in general.channels]
