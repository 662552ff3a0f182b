"""The reproduction report (tasrobot.fidelity): its machinery on cheap items, and the
committed docs/measurements/fidelity.json checked against `thesis`.

The full report runs in ``make measurements`` (topic ``fidelity``); here chapter 3 (the
boards, under a second) drives the sections and the CLI, and every item of the committed
file is checked: its ``thesis`` value is what `thesis` holds at its ``thesis_ref`` (no
figure is labelled as the thesis's that the thesis does not print), its section is the
chapter it is filed under, and a deviation names an anchor of the errata or decisions page.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tasrobot.fidelity import counts, sections
from tasrobot.fidelity.item import VERDICTS, plain, thesis_value

ROOT = Path(__file__).resolve().parents[1]
REPORT = ROOT / "docs" / "measurements" / "fidelity.json"


def _items() -> list[dict]:
    doc = json.loads(REPORT.read_text(encoding="utf-8"))
    cols = None
    out = []
    for sec in doc["sections"]:
        if sec["title"].startswith("Chapter"):
            cols = sec["columns"]
            out += [dict(zip(cols, row, strict=True)) for row in sec["rows"]]
    return out


def test_the_committed_report_has_every_verdict_counted_and_110_items() -> None:
    doc = json.loads(REPORT.read_text(encoding="utf-8"))
    head = doc["sections"][0]
    assert head["title"] == "Verdicts" and head["columns"] == ["items", *VERDICTS]
    total, *by_verdict = head["rows"][0]
    items = _items()
    assert total == len(items) >= 110 and sum(by_verdict) == total
    assert all(i["command"].startswith(("tasrobot", "python")) for i in items)


def mislabelled(items: list[dict]) -> list[str]:
    """Keys of items whose ``thesis`` is not `thesis`'s value at their ``thesis ref``."""
    bad = []
    for i in items:
        try:
            expected = plain(thesis_value(i["thesis ref"]))
        except (KeyError, AttributeError, IndexError, ValueError):
            bad.append(i["key"])
            continue
        same = (
            i["thesis"] == pytest.approx(expected, rel=1e-12, abs=0)
            if isinstance(expected, float) and isinstance(i["thesis"], int | float)
            else i["thesis"] == expected
        )
        if not same:
            bad.append(i["key"])
    return bad


def test_each_thesis_value_of_the_report_is_what_thesis_prints() -> None:
    assert mislabelled(_items()) == []


def test_the_thesis_check_fires_on_a_figure_the_thesis_does_not_print() -> None:
    """The −5 V overshoot's 15 % and the 0.2° repeatability are the project's bounds."""
    fake = [
        {"key": "a", "thesis": 15.0, "thesis ref": "TABLE_5_5_6.body.overshoot_pct"},
        {"key": "b", "thesis": 0.2, "thesis ref": "SECTION_7_2B_REPEATABILITY_DEG"},
        {"key": "c", "thesis": -1.0, "thesis ref": "TABLE_5_5_6.body.overshoot_pct"},
    ]
    assert mislabelled(fake) == ["a", "b"]


def test_deviations_name_an_anchor_that_exists() -> None:
    pages = {
        name: set(re.findall(r'<a id="([^"]+)"', (ROOT / "docs" / name).read_text()))
        for name in ("thesis-errata.md", "decisions.md")
    }
    for i in _items():
        if i["verdict"] == "deviation":
            m = re.search(r"\(\.\./([\w.-]+)#([\w-]+)\)", i["errata"] or "")
            assert m and m.group(2) in pages[m.group(1)], i["key"]


def test_sections_and_counts_on_chapter_3() -> None:
    from tasrobot.fidelity import chapter_items

    items = chapter_items(3)
    c = counts(items)
    assert c["items"] == len(items) == sum(c[v] for v in VERDICTS)
    secs = sections(items)
    assert [s.title for s in secs] == ["Verdicts", "Chapter 3: the controller unit"]
    assert secs[0].rows == [list(c.values())] and len(secs[1].rows) == len(items)


def test_cli_prints_the_items_as_json_and_refuses_a_bad_chapter(capsys) -> None:
    from tasrobot.cli import main

    assert main(["fidelity", "--only", "3", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["counts"]["items"] == len(doc["items"]) and "dwell_scan" not in doc
    assert all(i["chapter"] == 3 for i in doc["items"])
    assert main(["fidelity", "--only", "2"]) == 2
    assert "--only must name chapters" in capsys.readouterr().err
