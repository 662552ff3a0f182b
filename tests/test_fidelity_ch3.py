"""Tests of tasrobot.fidelity.ch3: chapter 3's items on the twin's boards, verdicts both ways."""

from __future__ import annotations

import pytest

from tasrobot.fidelity import chapter_items
from tasrobot.fidelity.item import DEVIATION, NOT_REPRODUCED, REPRODUCED


@pytest.fixture(scope="module")
def items():
    return {i.key: i for i in chapter_items(3)}


def test_the_documented_deviations_are_the_gripper_bits_and_the_wrist_latches(items) -> None:
    deviations = sorted(k for k, i in items.items() if i.verdict == DEVIATION)
    assert deviations == [
        "ch3.table-3-1b-1.01",
        "ch3.table-3-1b-1.10",
        "ch3.table-3-3a-2.1",
        "ch3.table-3-3a-2.3",
    ]
    assert all(i.verdict == REPRODUCED for k, i in items.items() if k not in deviations)


def test_the_clock_is_eq_3_2d_i_1_evaluated_independently(items) -> None:
    f = 1.0 / (1.386 * 22e3 * 1.5e-6)  # eq. 3.2d(i)-1 by hand
    assert items["ch3.eq-3-2d-i-1.frequency"].twin == pytest.approx(f, rel=1e-12)


def test_a_wrong_gate_is_not_reproduced(monkeypatch) -> None:
    import twin.digital_board as db

    monkeypatch.setattr(db, "pulse_generator", lambda e0, e1, clk: (e0, e1, clk))
    rows = [i for i in chapter_items(3) if i.key.startswith("ch3.table-3-2d-ii-1.")]
    # the identity gate agrees with the table where (P0, P1, STEP) = (E0, E1, CLK)
    assert {i.key[-3:] for i in rows if i.verdict == NOT_REPRODUCED} == {
        "000", "001", "011", "101", "110"
    }  # fmt: skip
