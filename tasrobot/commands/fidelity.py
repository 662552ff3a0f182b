"""``tasrobot fidelity``: the thesis reproduced, chs 3-7 item by item (the reproduction report).

    tasrobot fidelity [--only CH[,CH]] [--out DIR] [--json]

Measures every figure of chapters 3 to 7 that the twin (or the project's code) can
recompute (`tasrobot.fidelity`): per item the section that prints it, the thesis's value
(read from ``thesis/``), the twin's value, the band it is judged in (with the band's own
source and reason), the verdict — reproduced, a deviation documented in
docs/thesis-errata.md, or not reproduced — and the command that measures it. Writes
``fidelity.md`` and ``fidelity.json`` into ``--out`` (default docs/measurements, the
files ``make measurements`` writes); ``--json`` prints the items instead. Shared
experiments (the calibration's figures, the designs, the dwell scan) run once; progress
goes to stderr.
"""

from __future__ import annotations

import sys
from pathlib import Path

from tasrobot.commands.options import add_json
from tasrobot.fidelity import CHAPTERS
from tasrobot.output import print_json

__all__ = ["HELP", "add_arguments", "run"]

_CHAPTERS = ",".join(str(c) for c in CHAPTERS)  # "3,4,5,6,7"


#: The command's line in ``tasrobot --help``.
HELP = "the reproduction report: chs 3-7's figures beside the twin's, with verdicts"


def add_arguments(p) -> None:
    p.add_argument(
        "--only", metavar="CH[,CH]", help=f"chapters to measure, of {_CHAPTERS} (default all)"
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("docs") / "measurements",
        help="folder for fidelity.md and fidelity.json (default docs/measurements)",
    )
    add_json(p, help="print the items as one JSON object")


def _chapters(text: str | None) -> list[int] | None:
    if text is None:
        return None
    try:
        chosen = [int(c) for c in text.split(",") if c.strip()]
    except ValueError:
        chosen = []
    if not chosen or any(c not in CHAPTERS for c in chosen):
        raise ValueError(f"--only must name chapters of {_CHAPTERS}, got {text!r}")
    return chosen


def run(args) -> int:
    import time

    from tasrobot.fidelity import counts, measure, sections, sources
    from tasrobot.measurements import Topic, stamp, write_topic

    only = _chapters(args.only)
    sources.clear()
    t0 = time.perf_counter()
    items = measure(only, progress=lambda s: print(s, file=sys.stderr, flush=True))
    rows = None
    if only is None or 7 in only:
        print("fidelity: GO's dwell scan ...", file=sys.stderr, flush=True)
        rows = sources.dwell_rows()
    wall = time.perf_counter() - t0
    if args.json:
        doc = {"counts": counts(items), "items": [i.to_dict() for i in items]}
        if rows is not None:
            doc["dwell_scan"] = [r.to_dict() for r in rows]
        print_json(doc)
        return 0
    topic = Topic("fidelity", "The thesis reproduced: chs 3-7 item by item", lambda: [])
    written = write_topic(args.out, topic, stamp(wall), sections(items, rows))
    c = counts(items)
    print(", ".join(f"{v} {k}" for k, v in c.items()))
    for path in written:
        print(f"written {path}")
    return 0
