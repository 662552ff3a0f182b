"""``tasrobot teach``: teach the twin a task from a scripted teach-arm session (§7.2b, LEARN).

    tasrobot teach SESSION --out FILE.DAT [--overwrite] [--json]

A scripted operator (:mod:`controllers.operator`; format in its docstring, example in
``examples/pick_and_place.session``) moves the twin's teach arm and presses GRIP, MEM
and ESC while OPFILE and LEARN run on the host. The recording is written in LEARN's
``(I5,5I10,I5)`` records; an existing file is replaced only with ``--overwrite`` (or
the session's ``answer overwrite yes``).
"""

from __future__ import annotations

import argparse

from tasrobot.output import print_json
from tasrobot.progress import Progress

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "teach",
        help="teach the twin a task from a teach-arm session file (LEARN)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("session", help="session file of timed teach-arm poses and switch presses")
    p.add_argument("--out", required=True, help="recording to write (XXX.DAT)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing recording")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from controllers.replay import teach

    bar = Progress(50, "teach", enabled=not args.json)
    with bar:
        result, _ = teach(
            args.session,
            args.out,
            overwrite=True if args.overwrite else None,
            progress=lambda n, _total: bar.set(n),
        )
    out = result.to_dict()
    if args.json:
        print_json(out)
        return 0 if result.status in ("done", "full") else 1
    print(f"recording      {out['path']}")
    print(f"status         {out['status']}")
    print(f"sets taught    {out['n_taught']}")
    print(f"records        {out['n_records']} (end point: {out['end_point']})")
    print(f"teaching time  {out['duration_s']:.1f} s simulated")
    for w in out["warnings"]:
        print(f"warning        {w}")
    print("   #      body  shoulder     elbow     pitch      roll  grip")
    for i, s in enumerate(out["sets"], start=1):
        print(f"{i:4d}" + "".join(f"{v:10d}" for v in s[:5]) + f"{s[5]:6d}")
    return 0 if result.status in ("done", "full") else 1
