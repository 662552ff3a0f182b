"""Tests of tasrobot.fidelity.ch7: the effect of eq. 7.2b-2's printed divisor, the latches."""

from __future__ import annotations

import math

import thesis
from tasrobot.fidelity import ch7, chapter_items
from tasrobot.fidelity.item import DEVIATION


def test_roll_divisor_effect_matches_a_brute_force_count() -> None:
    off = thesis.EQ_7_2B_2_ROLL.offset_codes
    pots = [p for p in range(-2048, 2048) if p + off >= 0]

    def nint(x):
        return math.floor(x + 0.5)

    moved = [
        nint((p + off) / thesis.EQ_7_2B_2_ROLL.codes_per_step)
        for p in pots
        if nint((p + off) / thesis.EQ_7_2B_2_ROLL.codes_per_step)
        != nint((p + off) / thesis.EQ_7_2B_2_ROLL_TEXT_CODES_PER_STEP)
    ]
    share, first = ch7.roll_divisor_effect()
    assert share == len(moved) / len(pots) and first == min(moved)


def test_the_wrist_latches_and_roll_maximum_are_the_deviations() -> None:
    dev = {i.key for i in chapter_items(7) if i.verdict == DEVIATION}
    assert {"ch7.table-7-1b-1.1", "ch7.table-7-1b-1.3", "ch7.table-7-2a-1.maximum.roll"} <= dev
    assert "ch7.table-7-2a-1.reference.pitch" not in dev
