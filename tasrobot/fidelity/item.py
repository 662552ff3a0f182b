"""One item of the reproduction report: a figure the thesis prints beside the twin's (chs 3-7).

An `Item` keeps its sources apart: ``thesis`` is what the thesis prints, read from
`thesis` by the dotted path ``thesis_ref`` (``TABLE_5_5_6.body.overshoot_pct``), with the
section that prints it; the band the twin's value is judged in is the project's, with its
own ``band_source`` and ``band_reason``. `judge` gives the verdict: *reproduced* (within
the band), *deviation* (outside it, with the errata anchor that documents why) or *not
reproduced* (outside it, with no documented reason).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import thesis
from records import Record

__all__ = [
    "DEVIATION",
    "NOT_REPRODUCED",
    "REPRODUCED",
    "VERDICTS",
    "Band",
    "Item",
    "item",
    "judge",
    "plain",
    "thesis_value",
]

REPRODUCED = "reproduced"
DEVIATION = "deviation"
NOT_REPRODUCED = "not reproduced"
VERDICTS = (REPRODUCED, DEVIATION, NOT_REPRODUCED)


@dataclass(frozen=True)
class Band:
    """How close the twin must come: ``kind`` ``rel`` (a fraction of the thesis's value),
    ``abs`` (in the item's unit), ``max`` (the thesis's value is an upper bound, plus
    ``width``), ``min`` (a lower bound, minus ``width``) or ``equal`` (the same value,
    a code, a bit or a claim), with the band's source and reason."""

    kind: str
    width: float
    source: str
    reason: str


@dataclass
class Item(Record):
    """One figure of the thesis beside the twin's, and the verdict."""

    key: str
    item: str
    section: str
    unit: str
    thesis_ref: str
    thesis: float | int | str | bool | None
    twin: float | int | str | bool | None
    band: str
    band_source: str
    band_reason: str
    verdict: str
    errata: str | None
    command: str
    chapter: int

    json_order = ("key", "item", "section", "thesis", "twin", "unit", "verdict")


def thesis_value(ref: str):
    """The value `thesis` holds at a dotted path (``TABLE_5_5_6.body.overshoot_pct``).

    Parameters
    ----------
    ref
        A public name of `thesis`, then mapping keys or attributes, or sequence indices.

    Returns
    -------
    object
        The value as `thesis` holds it.
    """
    name, *rest = ref.split(".")
    if name not in thesis.__all__:
        raise KeyError(f"thesis has no public name {name!r} (ref {ref!r})")
    value = getattr(thesis, name)
    for part in rest:
        if isinstance(value, tuple) and part.lstrip("-").isdigit():
            value = value[int(part)]
        elif hasattr(value, "keys"):
            value = value[part] if part in value else value[int(part)]
        else:
            value = getattr(value, part)
    return value


def plain(value):
    """A value as the report holds it: a tuple of bits as its string (``(0, 1, 0)`` ->
    ``"010"``), a numpy number as a Python one, anything else as it is.

    Parameters
    ----------
    value
        A thesis or twin value.

    Returns
    -------
    object
        The value for the report.
    """
    if isinstance(value, tuple | list) and all(isinstance(v, int) for v in value):
        return "".join(str(v) for v in value)
    if hasattr(value, "item") and not isinstance(value, str):
        return value.item()
    return value


def _inside(twin, ref, band: Band) -> bool:
    if twin is None or (isinstance(twin, float) and not math.isfinite(twin)):
        return False
    if band.kind == "equal":
        if isinstance(ref, float) or isinstance(twin, float):
            return abs(float(twin) - float(ref)) <= band.width
        return twin == ref
    if band.kind == "max":
        return float(twin) <= float(ref) + band.width
    if band.kind == "min":
        return float(twin) >= float(ref) - band.width
    width = band.width * abs(float(ref)) if band.kind == "rel" else band.width
    return abs(float(twin) - float(ref)) <= width + 1e-12


def judge(twin, ref, band: Band, errata: str | None) -> str:
    """The verdict of one item.

    Parameters
    ----------
    twin
        The twin's (or the project's computation's) value; ``None`` or NaN: not measured.
    ref
        The thesis's value.
    band
        The band it is judged in.
    errata
        The anchor of ``docs/thesis-errata.md`` (or ``docs/decisions.md``) that documents a
        deviation, or ``None``.

    Returns
    -------
    str
        `REPRODUCED`, `DEVIATION` (outside, documented) or `NOT_REPRODUCED`.
    """
    if _inside(twin, ref, band):
        return REPRODUCED
    return DEVIATION if errata else NOT_REPRODUCED


def _band_text(band: Band, unit: str) -> str:
    if band.kind == "rel":
        return f"±{100 * band.width:g} %"
    if band.kind == "equal":
        return "equal" if band.width == 0 else f"equal within {band.width:g} {unit}".strip()
    sign = {"abs": "±", "max": "≤ thesis +", "min": "≥ thesis −"}[band.kind]
    return f"{sign} {band.width:g} {unit}".strip() if band.width else sign.split()[0] + " thesis"


def item(
    key: str,
    label: str,
    section: str,
    unit: str,
    ref: str,
    twin,
    band: Band,
    command: str,
    errata: str | None = None,
) -> Item:
    """An `Item` with the thesis's value read from `thesis` and its verdict.

    Parameters
    ----------
    key
        A stable identifier (``ch5.table-5-5-6.body.overshoot``).
    label
        What the figure is.
    section
        Where the thesis prints it (``Table 5.5-6``).
    unit
        The figure's unit (empty for a code, bit or claim).
    ref
        The dotted path of the thesis's value in `thesis`.
    twin
        The twin's value.
    band
        The band it is judged in.
    command
        The command that measures the twin's value.
    errata
        The anchor documenting a deviation (``thesis-errata.md#kb-body``), if any.

    Returns
    -------
    Item
        The item, its verdict judged.
    """
    ref_value = plain(thesis_value(ref))
    twin = plain(twin)
    if isinstance(twin, float) and not math.isfinite(twin):
        twin = None
    return Item(
        key=key,
        item=label,
        section=section,
        unit=unit,
        thesis_ref=ref,
        thesis=ref_value,
        twin=twin,
        band=_band_text(band, unit),
        band_source=band.source,
        band_reason=band.reason,
        verdict=judge(twin, ref_value, band, errata),
        errata=errata,
        command=command,
        chapter=int(section_chapter(section)),
    )


def section_chapter(section: str) -> int:
    """The chapter a citation belongs to (``Table 5.5-6`` -> 5, ``§3.2d`` -> 3).

    Parameters
    ----------
    section
        The citation.

    Returns
    -------
    int
        The chapter number, the first digit run of the citation.
    """
    digits = ""
    for ch in section:
        if ch.isdigit():
            digits += ch
        elif digits:
            break
    if not digits:
        raise ValueError(f"no chapter in citation {section!r}")
    return int(digits)
