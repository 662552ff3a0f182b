"""``tasrobot teach``: teach the twin a task from a scripted teach-arm session (§7.2b, LEARN).

    tasrobot teach SESSION --out FILE.DAT [--overwrite] [--json]

A scripted operator (:mod:`controllers.trajectory.operator`; format in its docstring, example in
``examples/pick_and_place.session``) moves the twin's teach arm and presses GRIP, MEM
and ESC while OPFILE and LEARN run on the host. The recording is written in LEARN's
``(I5,5I10,I5)`` records. The session is checked first (angles within the joints'
ranges, an ``esc`` to end LEARN; errors name the session file and line). An existing
recording (or an OPFILE name file ``NAME.JOB`` naming another recording) is replaced
only with ``--overwrite``, and then only if the session's answer to OPFILE's question
(``answer overwrite``, yes when absent) is yes; the recording is written beside the
target and renamed into place, so an error leaves the old file as it was (Ctrl-C keeps
the sets taught so far). Exit 2 when LEARN recorded fewer than two sets; such a session
never replaces an existing recording, and ``NAME.JOB`` is written only with the
recording. A session lasts at most an hour (LEARN's time limit): an event ending later is
refused before the twin starts.
"""

from __future__ import annotations

import sys

from tasrobot.commands.learn_summary import print_learn_summary
from tasrobot.commands.options import add_json, add_recording_out
from tasrobot.live_options import LiveRun, add_live_arguments
from tasrobot.output import print_json
from tasrobot.progress import Progress

__all__ = ["HELP", "add_arguments", "run"]


#: The command's line in ``tasrobot --help``.
HELP = "teach the twin a task from a teach-arm session file (LEARN)"


def add_arguments(p) -> None:
    p.add_argument("session", help="session file of timed teach-arm poses and switch presses")
    add_recording_out(p, "recording and NAME.JOB")
    add_json(p)
    add_live_arguments(p)


def run(args) -> int:
    from controllers.trajectory.replay import recording_written, teach
    from tasrobot.layouts import new_recording
    from twin.system import Twin

    bar = Progress(50, "teach", enabled=not args.json)
    twin = Twin()
    live = LiveRun(args, new_recording(app_id="tasrobot-teach"))  # --live: the arm following
    try:
        live.attach(twin, prefix=None, trace_rate_hz=50.0)
        live.show_on(bar)
        with bar:
            result, _ = teach(
                args.session,
                args.out,
                twin=twin,
                overwrite=args.overwrite,
                progress=lambda n, _total: bar.set(n),
            )
    finally:
        live.close(quiet=args.json)
    out = result.to_dict()
    code = 0
    if result.status == "not_enough":
        kept = "" if recording_written(result) else f"; the existing {args.out} is kept"
        print(
            f"tasrobot teach: error: {args.session}: LEARN recorded {result.n_taught} set(s); "
            f"a job needs at least 2 (press mem or grip at two poses){kept}",
            file=sys.stderr,
        )
        code = 2
    if args.json:
        print_json(out)
        return code
    print_learn_summary(out)
    return code
