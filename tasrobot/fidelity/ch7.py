"""Chapter 7's items: the latches, the wrist's codes, LEARN's conversions and limits (ch. 7).

Table 7.1b-1's latch map as the twin's host routines write it (`twin.host`), §7.2a's
wrist ranges and levels and Table 7.2a-1's codes from the MJCF (`twin.arm.Arm`),
eqs 7.2b-1/2 as LEARN computes them (`controllers.trajectory.programs.common`) and the
text's 8.066 against the listing's divisor, LEARN's 50 sets and 45-set warning.
"""

from __future__ import annotations

import math

import numpy as np

import thesis
from tasrobot.fidelity.item import Band, Item, item

__all__ = ["PARTS", "roll_divisor_effect"]

_EXACT = Band("equal", 0.0, "thesis", "a code or a count")
_CMD = "tasrobot fidelity --only 7"


def _latches() -> list[Item]:
    from tasrobot.fidelity.ch3 import latch_item
    from twin.host import ARMOUT_LATCHES

    out = []
    for n in thesis.TABLE_7_1B_1_LATCHES:
        label = f"joint energised by latch {n}" + (
            " (written by ARMOUT)" if n in ARMOUT_LATCHES else " (DIGOUT)"
        )
        ref = f"TABLE_7_1B_1_LATCHES.{n}"
        out.append(latch_item(f"ch7.table-7-1b-1.{n}", label, "Table 7.1b-1", ref, n, _EXACT, _CMD))
    return out


def _wrist() -> list[Item]:
    from twin.arm import Arm

    arm = Arm()
    return _wrist_joint(arm, "pitch") + _wrist_joint(arm, "roll")


#: A wrist axis's figures: key, label, section, unit; the thesis's value (``{j}`` the
#: axis), band (`_WRIST_BANDS`), and the errata of a deviation for pitch and for roll.
_WRIST_FIGURES = (
    ("s7-2a.range", "range of motion", "§7.2a", "deg", "SECTION_7_2A_WRIST.{j}_range_deg",
     "step", "thesis-errata.md#wrist-ranges", "thesis-errata.md#wrist-ranges"),
    ("s7-2a.levels", "levels over the range at the 0.6° step", "§7.2a", "",
     "SECTION_7_2A_WRIST.{j}_levels", "count", "thesis-errata.md#wrist-ranges",
     "thesis-errata.md#wrist-ranges"),
    ("table-7-2a-1.zero", "zero position code", "Table 7.2a-1", "",
     "TABLE_7_2A_1_WRIST_CODES.{j}.0", "exact", None, None),
    ("table-7-2a-1.reference", "reference position code (ALIGN's preset)", "Table 7.2a-1", "",
     "TABLE_7_2A_1_WRIST_CODES.{j}.1", "exact", None, None),
    ("table-7-2a-1.maximum", "maximum position code", "Table 7.2a-1", "",
     "TABLE_7_2A_1_WRIST_CODES.{j}.2", "exact", "thesis-errata.md#wrist-ranges",
     "thesis-errata.md#roll-max-300"),
)  # fmt: skip
_WRIST_BANDS = {
    "step": Band("abs", 0.6, "thesis", "one step of the wrist (0.6°)"),
    "count": Band("abs", 1, "thesis", "a count of steps, the end one either way"),
    "exact": _EXACT,
}


def _wrist_joint(arm, joint: str) -> list[Item]:
    """§7.2a's range and levels and Table 7.2a-1's codes of one wrist axis."""
    lo, hi = arm.joint_range(joint)
    top = arm.wrist_code(joint, hi)
    twin = {
        "s7-2a.range": math.degrees(hi - lo),
        "s7-2a.levels": top,
        "table-7-2a-1.zero": arm.wrist_code(joint, lo),
        "table-7-2a-1.reference": arm.wrist_reference_codes()[joint == "roll"],
        "table-7-2a-1.maximum": top,
    }
    roll = joint == "roll"
    return [
        item(
            f"ch7.{key}.{joint}",
            f"{joint}: {label}",
            section,
            unit,
            ref.format(j=joint),
            twin[key],
            _WRIST_BANDS[band],
            "tasrobot info",
            errata=errata[roll],
        )
        for key, label, section, unit, ref, band, *errata in _WRIST_FIGURES
    ]


def roll_divisor_effect() -> tuple[float, int]:
    """What the text's 8.066 would change against the listing's divisor, over every roll
    pot code that gives a non-negative step code.

    Returns
    -------
    tuple
        (share of those pot codes whose step code differs, the lowest step code that
        differs).
    """
    from controllers.trajectory.programs.common import _nint

    off = thesis.EQ_7_2B_2_ROLL.offset_codes
    pots = np.arange(-2048, 2048)
    pots = pots[pots + off >= 0]
    listing = np.array([_nint((p + off) / thesis.EQ_7_2B_2_ROLL.codes_per_step) for p in pots])
    text = np.array([_nint((p + off) / thesis.EQ_7_2B_2_ROLL_TEXT_CODES_PER_STEP) for p in pots])
    moved = listing != text
    return float(moved.mean()), int(listing[moved].min()) if moved.any() else -1


def _learn() -> list[Item]:
    from controllers.trajectory.programs import common

    share, first = roll_divisor_effect()
    return [
        item(
            "ch7.eq-7-2b-2.divisor",
            f"roll: LEARN's eq. 7.2b-2 divisor (the listings'; the text's 8.066 would move "
            f"{100 * share:.1f} % of the roll codes, from step code {first} up)",
            "eq. 7.2b-2",
            "codes/step",
            "EQ_7_2B_2_ROLL_TEXT_CODES_PER_STEP",
            thesis.EQ_7_2B_2_ROLL.codes_per_step,
            Band("rel", 1e-4, "thesis", "the text prints four digits"),
            _CMD,
            errata="thesis-errata.md#roll-8-066",
        ),
        item(
            "ch7.s7-2b.max-sets",
            "LEARN's most data sets",
            "§7.2b",
            "sets",
            "SECTION_7_2B_LEARN.max_sets",
            common.MAX_SETS,
            _EXACT,
            "tasrobot teach SESSION --out REC.DAT",
        ),
        item(
            "ch7.s7-2b.warning-sets",
            "LEARN's warning after this many sets",
            "§7.2b",
            "sets",
            "SECTION_7_2B_LEARN.warning_sets",
            common.WARN_SETS,
            _EXACT,
            "tasrobot teach SESSION --out REC.DAT",
            errata="thesis-errata.md#learn-45-warning",
        ),
    ]


#: The chapter's item groups in its order (`tasrobot.fidelity.chapter_items` runs them).
PARTS = (
    _latches,
    _wrist,
    _learn,
)
