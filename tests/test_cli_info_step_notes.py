"""``tasrobot info``'s notes: every printed mismatch commented, silent where the figures agree."""

from __future__ import annotations

import thesis
from tasrobot.commands.info import MISMATCH_REL, mismatch_notes


def _joint(**twin) -> dict:
    th = {
        "k": thesis.PLANTS["elbow"].k,
        "T3": thesis.PLANTS["elbow"].t3_s,
        "T4": thesis.PLANTS["elbow"].t4_s,
        "breakaway_v_max": thesis.DEAD_SPACE["elbow"].deadspace_v,
        "pot_v_per_deg": thesis.DEAD_SPACE["elbow"].kb_v_per_deg,
    }
    return {**th, "pot_v_per_rad": 12.7, "ramp_slope_v_per_s": 11.2, "voltage_v": 11.75,
            "gravity_home_v": -0.4, **twin, "thesis": th}  # fmt: skip


def test_a_mismatch_is_named_with_its_like_for_like_sum() -> None:
    t3 = thesis.PLANTS["elbow"].t3_s
    notes = mismatch_notes({"elbow": _joint(T3=t3 / 60.0)})
    named = [n for n in notes if n.startswith("elbow time constant T3")]
    assert len(named) == 1 and "T3 + T4 twin" in named[0]


def test_no_note_where_the_twin_agrees_within_the_threshold() -> None:
    k = thesis.PLANTS["elbow"].k * (1 + 0.5 * MISMATCH_REL)
    notes = mismatch_notes({"elbow": _joint(k=k)})
    assert not any(n.startswith("elbow ") for n in notes)
    assert any("eq. 5.2-5" in n for n in notes) and any("Table 5.3-1" in n for n in notes)


def test_design_notes_name_a_design_that_is_not_the_thesiss() -> None:
    from tasrobot.commands.design import step_notes

    th = {"gain": 54.0, "lag": {"T1": 0.47, "T2": 1.5}}
    own = {
        "thesis": th,
        "gain": 54.0,
        "lag": {"T1": 0.47, "T2": 1.5},
        "plant": {"source": "thesis"},
    }
    assert len(step_notes(own, 5.0)) == 1  # only which table sits beside which column
    other = {**own, "gain": 30.0, "plant": {"source": "identified on the twin"}}
    notes = step_notes(other, 3.0)
    assert any("+3 V" in n for n in notes) and any("gain and network" in n for n in notes)
    assert any("identified plant" in n for n in notes)
