"""No page of docs/ or the README quotes a twin figure that no generated measurement holds.

A *twin figure* is a number with a unit (%, °, s, ms, V, V/s, dB) in a paragraph that
speaks of the twin (``twin``/``twin's``). Each must be held by a file of
docs/measurements/ (any of its numbers, at the precision the page prints it, also as a
percentage of a fraction), or be a number of `thesis` (the thesis's own, which a page
may set beside the twin's). A paragraph whose figures are computed from the thesis by
hand, not measured, says so with the marker ``<!-- figures: from the thesis -->``. A
figure typed into a page and not regenerated fails here when the measurement moves.
"""

from __future__ import annotations

import json
import re
from dataclasses import fields, is_dataclass
from pathlib import Path

import thesis

ROOT = Path(__file__).resolve().parents[1]
MEASUREMENTS = ROOT / "docs" / "measurements"
MARKER = "<!-- figures: from the thesis -->"
FIGURE = re.compile(r"(?<![\w.#/=-])(\d+(?:\.\d+)?)\s?(%|°|ms\b|s\b|V/s\b|V\b|dB\b)")
TWIN = re.compile(r"\btwin(?:'s)?\b", re.IGNORECASE)


def _numbers(obj, out: list[float]) -> None:
    if isinstance(obj, bool) or obj is None:
        return
    if isinstance(obj, int | float):
        out.append(abs(float(obj)))
    elif isinstance(obj, str):
        out += [abs(float(m)) for m in re.findall(r"\d+(?:\.\d+)?(?:e-?\d+)?", obj)]
    elif isinstance(obj, dict):
        for v in obj.values():
            _numbers(v, out)
    elif isinstance(obj, list | tuple):
        for v in obj:
            _numbers(v, out)
    elif is_dataclass(obj) and not isinstance(obj, type):
        for f in fields(obj):
            _numbers(getattr(obj, f.name), out)
    elif hasattr(obj, "values"):
        _numbers(list(obj.values()), out)


def held_numbers() -> list[float]:
    """Every number of the generated measurements and of `thesis`."""
    out: list[float] = []
    for path in sorted(MEASUREMENTS.glob("*.json")):
        _numbers(json.loads(path.read_text(encoding="utf-8")), out)
    for name in thesis.__all__:
        _numbers(getattr(thesis, name), out)
    return out


def _held(text: str, held: list[float]) -> bool:
    decimals = len(text.split(".")[1]) if "." in text else 0
    tol = 0.5 * 10.0**-decimals + 1e-12
    v = float(text)
    return any(abs(h - v) <= tol or abs(100.0 * h - v) <= tol for h in held)


def unheld_figures(text: str, held: list[float]) -> list[str]:
    """The twin figures of a page's text that no measurement holds.

    Parameters
    ----------
    text
        The page's Markdown.
    held
        `held_numbers`.

    Returns
    -------
    list of str
        Each unheld figure with the start of its paragraph.
    """
    bad = []
    for para in re.split(r"\n\s*\n", text):
        if not TWIN.search(para) or MARKER in para:
            continue
        for m in FIGURE.finditer(para):
            if not _held(m.group(1), held):
                bad.append(f"{m.group(0)!r} in: {para[:70]!r}")
    return bad


def _pages() -> list[Path]:
    docs = [p for p in (ROOT / "docs").rglob("*.md") if MEASUREMENTS not in p.parents]
    return sorted(docs) + [ROOT / "README.md"]


def test_no_page_quotes_a_twin_figure_no_measurement_holds() -> None:
    held = held_numbers()
    bad = [
        f"{p.relative_to(ROOT)}: {b}"
        for p in _pages()
        for b in unheld_figures(p.read_text(encoding="utf-8"), held)
    ]
    assert bad == []


def test_a_typed_twin_figure_is_found_and_a_measured_one_passes() -> None:
    held = [0.18488, 12.84]
    assert unheld_figures("The twin's k is 0.1849 V and its cycle 12.8 s.", held) == []
    typed = unheld_figures("The twin's cycle takes 7.3 s.", held)
    assert len(typed) == 1 and "7.3 s" in typed[0]
    assert unheld_figures("The thesis's cycle takes 7.3 s.", held) == []  # no twin
    assert unheld_figures(f"The twin's 7.3 s {MARKER}", held) == []
