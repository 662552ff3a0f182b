"""Tests of tasrobot.fidelity.item: the thesis's value read by path, the verdict both ways."""

from __future__ import annotations

import math

import pytest

import thesis
from tasrobot.fidelity.item import (
    DEVIATION,
    NOT_REPRODUCED,
    REPRODUCED,
    Band,
    item,
    judge,
    plain,
    section_chapter,
    thesis_value,
)


def test_thesis_value_reads_mappings_attributes_and_indices() -> None:
    assert (
        thesis_value("TABLE_5_5_6.body.overshoot_pct") == thesis.TABLE_5_5_6["body"].overshoot_pct
    )
    assert thesis_value("SMOOTH_LIMITS.v_max.1") == thesis.SMOOTH_LIMITS.v_max[1]
    assert thesis_value("TABLE_3_3A_2_REGISTERS.3") == "roll"
    with pytest.raises(KeyError, match="no public name"):
        thesis_value("NOT_IN_THESIS.x")


@pytest.mark.parametrize(
    ("band", "twin", "ref", "inside"),
    [
        (Band("rel", 0.1, "s", "r"), 1.09, 1.0, True),
        (Band("rel", 0.1, "s", "r"), 1.11, 1.0, False),
        (Band("abs", 0.5, "s", "r"), -2.4, -2.0, True),
        (Band("abs", 0.5, "s", "r"), -2.6, -2.0, False),
        (Band("max", 0.0, "s", "r"), 0.99, 1.0, True),
        (Band("max", 0.0, "s", "r"), 1.01, 1.0, False),
        (Band("min", 0.0, "s", "r"), 163932, 163000, True),
        (Band("min", 0.0, "s", "r"), 162999, 163000, False),
        (Band("equal", 0.0, "s", "r"), "roll", "roll", True),
        (Band("equal", 0.0, "s", "r"), "pitch", "roll", False),
        (Band("equal", 0.0, "s", "r"), True, True, True),
        (Band("equal", 0.0, "s", "r"), False, True, False),
    ],
)
def test_the_verdict_fires_where_outside_and_not_where_inside(band, twin, ref, inside) -> None:
    assert judge(twin, ref, band, None) == (REPRODUCED if inside else NOT_REPRODUCED)
    assert judge(twin, ref, band, "thesis-errata.md#kb-body") == (
        REPRODUCED if inside else DEVIATION
    )


def test_an_unmeasured_figure_is_never_reproduced() -> None:
    band = Band("rel", 1.0, "s", "r")
    assert judge(None, 1.0, band, None) == NOT_REPRODUCED
    assert judge(math.nan, 1.0, band, None) == NOT_REPRODUCED


def test_item_keeps_the_thesis_value_and_the_band_apart() -> None:
    it = item(
        "k", "label", "Table 5.5-6", "%", "TABLE_5_5_6.elbow.overshoot_pct", 10.0,
        Band("abs", 1.0, "project", "read off a plot"), "tasrobot step", "thesis-errata.md#kb-body",
    )  # fmt: skip
    assert it.thesis == thesis.TABLE_5_5_6["elbow"].overshoot_pct
    assert (it.band_source, it.band_reason, it.verdict, it.chapter) == (
        "project",
        "read off a plot",
        DEVIATION,
        5,
    )


def test_plain_writes_bit_tuples_as_strings_only() -> None:
    assert plain((0, 1, 1)) == "011"
    assert plain((1e-9, 1e-5)) == (1e-9, 1e-5)
    assert section_chapter("Table 3.2d(ii)-1") == 3 and section_chapter("§7.2a") == 7
    with pytest.raises(ValueError, match="no chapter"):
        section_chapter("App. B")
