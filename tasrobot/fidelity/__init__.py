"""The reproduction report: every figure of chs 3-7 the twin can recompute, beside the thesis.

``tasrobot fidelity`` and ``make measurements`` (topic ``fidelity``) run the chapter
modules `ch3` .. `ch7` (`ch5_design` holds §5.5-§5.6), which read the experiments of
`sources` (each run once per report) and give `item.Item` s: the figure, the section
that prints it, the thesis's value read from `thesis`, the twin's, the band with its
own source and reason, the verdict (reproduced / deviation with its errata anchor / not
reproduced) and the command that measures it. `sections` turns the items into the
measurement file's sections, the verdict counts first; `dwell` is the GO dwell scan
(docs/decisions.md#go-dwell-scan).
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Sequence

__all__ = ["CHAPTERS", "chapter_items", "counts", "measure", "measure_sections", "sections"]

#: The chapters measured and the module that holds each one's items.
CHAPTERS: dict[int, str] = {
    3: "tasrobot.fidelity.ch3",
    4: "tasrobot.fidelity.ch4",
    5: "tasrobot.fidelity.ch5",
    6: "tasrobot.fidelity.ch6",
    7: "tasrobot.fidelity.ch7",
}

_TITLES = {
    3: "Chapter 3: the controller unit",
    4: "Chapter 4: identification",
    5: "Chapter 5: model analysis and compensator design",
    6: "Chapter 6: trajectory planning",
    7: "Chapter 7: software control",
}


def chapter_items(chapter: int) -> list:
    """Every item of one chapter: its module's ``PARTS`` run in the chapter's order.

    Parameters
    ----------
    chapter
        A chapter number of `CHAPTERS`.

    Returns
    -------
    list of tasrobot.fidelity.item.Item
        The items of each part in turn.
    """
    import importlib

    return [i for part in importlib.import_module(CHAPTERS[chapter]).PARTS for i in part()]


def measure(
    only: Sequence[int] | None = None, progress: Callable[[str], None] | None = None
) -> list:
    """Every item of the chosen chapters.

    Parameters
    ----------
    only
        Chapter numbers (default all of `CHAPTERS`).
    progress
        Called with a line of text as each chapter starts and ends.

    Returns
    -------
    list of tasrobot.fidelity.item.Item
        Chapter by chapter.
    """
    chosen = [c for c in CHAPTERS if only is None or c in only]
    out = []
    for n, ch in enumerate(chosen, start=1):
        if progress is not None:
            progress(f"fidelity [{n}/{len(chosen)}] chapter {ch} ...")
        t0 = time.process_time()
        found = chapter_items(ch)
        out += found
        if progress is not None:
            progress(
                f"fidelity [{n}/{len(chosen)}] chapter {ch}: {len(found)} items "
                f"({time.process_time() - t0:.0f} CPU-s)"
            )
    return out


def counts(items: Sequence) -> dict[str, int]:
    """How many items have each verdict.

    Parameters
    ----------
    items
        The report's items.

    Returns
    -------
    dict
        Verdict -> count, every verdict present (0 when none), and ``items``: the total.
    """
    from tasrobot.fidelity.item import VERDICTS

    c = Counter(i.verdict for i in items)
    return {"items": len(items), **{v: c.get(v, 0) for v in VERDICTS}}


_COLUMNS = [
    "item",
    "section",
    "thesis",
    "twin",
    "unit",
    "verdict",
    "band (source: reason)",
    "errata",
    "command",
    "key",
    "thesis ref",
]


def _row(i) -> list:
    errata = f"[{i.errata.split('#')[1]}](../{i.errata})" if i.errata else None
    band = f"{i.band} ({i.band_source}: {i.band_reason})"
    return [
        i.item,
        i.section,
        i.thesis,
        i.twin,
        i.unit,
        i.verdict,
        band,
        errata,
        i.command,
        i.key,
        i.thesis_ref,
    ]


def sections(items: Sequence, dwell_rows: Sequence | None = None) -> list:
    """The measurement file's sections: the verdict counts, then one table per chapter.

    Parameters
    ----------
    items
        The report's items.
    dwell_rows
        The dwell scan's rows (`dwell.scan`), given as its own section when not None.

    Returns
    -------
    list of tasrobot.measurements.Section
        ``Verdicts``, one section per chapter present, and the dwell scan.
    """
    from tasrobot.measurements import Section

    c = counts(items)
    head = Section(
        "Verdicts",
        "`tasrobot fidelity`: every figure of chs 3-7 the twin or the project's code can "
        "recompute, the thesis's value read from `thesis/` (only what the thesis prints, "
        "with its section), the twin's, and the verdict: reproduced within the band (the "
        "band's own source and reason beside it), a deviation the errata page documents, "
        "or not reproduced.",
        list(c),
        [list(c.values())],
    )
    out = [head]
    for ch in sorted({i.chapter for i in items}):
        rows = [_row(i) for i in items if i.chapter == ch]
        c_ch = counts([i for i in items if i.chapter == ch])
        note = ", ".join(f"{v} {k}" for k, v in c_ch.items() if k != "items")
        out.append(Section(_TITLES[ch], f"{c_ch['items']} items: {note}.", _COLUMNS, rows))
    if dwell_rows is not None:
        from tasrobot.fidelity.dwell import dwell_section

        out.append(dwell_section(dwell_rows))
    return out


def measure_sections() -> list:
    """`measure` every chapter and give its `sections` (``make measurements``' topic).

    Returns
    -------
    list of tasrobot.measurements.Section
        As `sections`.
    """
    import sys

    from tasrobot.fidelity import sources

    def say(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    sources.clear()
    items = measure(progress=say)
    say("fidelity: GO's dwell scan ...")
    return sections(items, sources.dwell_rows())
