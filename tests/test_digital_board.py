"""Digital board (thesis §3.2): Tables 3.2d(ii)-1, 3.2d(iii)-2/3, eqs. 3.2d(i)-1 .. 3.2d(iii)-4."""

import itertools
import math

import pytest

from twin.digital_board import (
    DigitalBoard,
    clock_frequency_hz,
    comparator,
    direction_generator,
    pulse_generator,
)

# Table 3.2d(ii)-1: (E0, E1, CLK) -> (P0, P1, STEP)
TABLE_3_2D_II_1 = {
    (0, 0, 0): (0, 1, 0),
    (0, 0, 1): (1, 1, 1),
    (0, 1, 0): (0, 1, 0),
    (0, 1, 1): (1, 1, 1),
    (1, 0, 0): (1, 0, 0),
    (1, 0, 1): (1, 1, 1),
    (1, 1, 0): (1, 1, 1),
    (1, 1, 1): (1, 1, 1),
}

# Table 3.2d(iii)-3 rows with defined outputs: (D3, D2, D1, D0) -> (DIRL, DIRR).
# docs/thesis-errata.md#digital-truth-table: the second "0 0 1 1" row is 0 0 1 0 (pitch clockwise),
# as the equations say.
TABLE_3_2D_III_3 = {
    (0, 0, 0, 1): (1, 1),
    (0, 0, 1, 0): (0, 0),
    (0, 1, 0, 0): (1, 0),
    (0, 1, 0, 1): (1, 1),
    (0, 1, 1, 0): (0, 0),
    (1, 0, 0, 0): (0, 1),
    (1, 0, 0, 1): (1, 1),
    (1, 0, 1, 0): (0, 0),
}
# Table 3.2d(iii)-2: (DIRL, DIRR) -> motion
TABLE_3_2D_III_2 = {
    (0, 0): "pitch+",
    (0, 1): "roll",
    (1, 0): "roll",
    (1, 1): "pitch-",
}


def test_clock_frequency_from_components():
    f = clock_frequency_hz()
    assert f == pytest.approx(1.0 / (1.386 * 22e3 * 1.5e-6), rel=1e-12)
    assert f == pytest.approx(22.0, abs=0.2)  # "about 22 Hz"
    with pytest.raises(ValueError, match="r3_ohm"):
        clock_frequency_hz(0.0, 1e-6)


@pytest.mark.parametrize(("inputs", "outputs"), sorted(TABLE_3_2D_II_1.items()))
def test_pulse_generator_truth_table(inputs, outputs):
    assert pulse_generator(*inputs) == outputs


def test_direction_generator_against_table_for_every_reachable_input():
    # reachable: each comparator is below, equal or above (D0·D1 and D2·D3 never occur)
    checked = 0
    for pitch, roll in itertools.product(("eq", "above", "below"), repeat=2):
        d0, d1 = int(pitch == "above"), int(pitch == "below")
        d2, d3 = int(roll == "above"), int(roll == "below")
        dirl, dirr, u0, u1 = direction_generator(d0, d1, d2, d3)
        assert (u0, u1) == (1 - d1, 1 - d3)  # eqs. 3.2d(iii)-3/4
        key = (d3, d2, d1, d0)
        if key in TABLE_3_2D_III_3:
            assert (dirl, dirr) == TABLE_3_2D_III_3[key]
            checked += 1
            motion = TABLE_3_2D_III_2[(dirl, dirr)]
            if d0 or d1:  # pitch has priority
                assert motion == ("pitch-" if d0 else "pitch+")
            else:
                assert motion == "roll"
    assert checked == 8  # every defined row; only 0000 (both done) is left as don't-care


def test_comparator():
    assert comparator(5, 5) == (1, 0, 0)
    assert comparator(5, 7) == (0, 1, 0)
    assert comparator(5, 2) == (0, 0, 1)


def _board(pitch=100, roll=150):
    steps = []
    b = DigitalBoard(on_step=lambda a, c: steps.append((a, c)), seed=3)
    b.set_align(True)
    b.power_on(0.0, (pitch, roll))
    b.set_align(False)
    return b, steps


def _run(b, t, t_end):
    edges = 0
    while True:
        te = b.next_event_time(t)
        if te > t_end:
            return t, edges
        b.clock_edge(te)
        t = te
        edges += 1


@pytest.mark.parametrize(("n_pitch", "m_roll"), [(7, 5), (-4, 9), (12, -3), (0, 6), (5, 0)])
def test_wrist_move_takes_n_plus_m_periods_pitch_first(n_pitch, m_roll):
    b, steps = _board()
    t_cmd = 0.3 * b.period_s + 2.0
    b.set_command(0, 100 + n_pitch, t_cmd)
    b.set_command(1, 150 + m_roll, t_cmd)
    t_done, edges = _run(b, t_cmd, t_cmd + 10.0)
    total = abs(n_pitch) + abs(m_roll)
    assert edges == total and len(steps) == total
    assert (t_done - t_cmd) / b.period_s == pytest.approx(total, abs=1.0)
    pitch_steps = [s for s in steps if s[0] == s[1]]
    assert steps[: abs(n_pitch)] == pitch_steps  # pitch first
    # shaft positions from the steps: pitch = (a + b)/2, roll = (a - b)/2
    a = sum(s[0] for s in steps)
    c = sum(s[1] for s in steps)
    assert (a + c) // 2 == n_pitch and (a - c) // 2 == m_roll
    assert b.counters == [100 + n_pitch, 150 + m_roll]
    assert b.spurious_counts == 0


def test_idle_board_has_no_events():
    b, steps = _board()
    assert b.next_event_time(0.0) == math.inf
    b.set_command(0, 101, 1.0)
    assert b.next_event_time(1.0) > 1.0


def test_align_switch_loads_instead_of_commanding():
    b, steps = _board()
    b.set_align(True)
    b.set_command(0, 222, 1.0)
    b.set_command(1, 33, 1.0)
    assert b.counters == [222, 33] and b.next_event_time(1.0) == math.inf
    b.set_align(False)
    assert b.idle and steps == []


def test_power_cycle_leaves_arbitrary_counters():
    b, steps = _board()
    seen = set()
    for k in range(5):
        b.power_off()
        assert b.next_event_time(0.0) == math.inf
        b.power_on(float(k), (0, 0))
        assert all(0 <= c <= 4095 for c in b.counters)
        seen.add(tuple(b.counters))
    assert len(seen) == 5  # not a fixed value


def test_counter_wraps_at_12_bits():
    b, steps = _board(pitch=0, roll=0)
    b.set_command(0, 4095, 0.0)  # 4095 is above 0: counts up 4095 times
    b.set_align(True)
    b.set_command(0, 4095, 0.0)
    b.set_align(False)
    b.set_command(0, 0, 0.0)
    _run(b, 0.0, 1.0e3)
    assert b.counters[0] == 0


def test_printed_equations_hazard_counts_roll_without_a_step():
    # roll moving, clock low, pitch command written: P1 = ¬E0 + E1 + CLK rises once
    b, steps = _board()
    b.set_command(1, 160, 0.0)
    t, _ = _run(b, 0.0, 2.2 * b.period_s)  # two roll steps done
    assert b.counters[1] == 152
    t_low = t + 0.75 * b.period_s  # clock low
    assert b.clock_level(t_low) == 0
    n_steps = len(steps)
    b.set_command(0, 103, t_low)
    assert b.counters[1] == 153 and len(steps) == n_steps  # a count without a step
    assert b.spurious_counts == 1


def test_synchronous_option_has_no_hazard():
    steps = []
    b = DigitalBoard(on_step=lambda a, c: steps.append((a, c)), seed=3, hazards=False)
    b.set_align(True)
    b.power_on(0.0, (100, 150))
    b.set_align(False)
    b.set_command(1, 160, 0.0)
    t, _ = _run(b, 0.0, 2.2 * b.period_s)
    b.set_command(0, 103, t + 0.75 * b.period_s)
    assert b.counters[1] == 152 and b.spurious_counts == 0
    _run(b, t, t + 5.0)
    assert b.counters == [103, 160]
    a = sum(s[0] for s in steps)
    c = sum(s[1] for s in steps)
    assert ((a + c) // 2, (a - c) // 2) == (3, 10)  # the shafts agree with the registers
