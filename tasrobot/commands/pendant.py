"""``tasrobot pendant``: teach the twin from the keyboard, a terminal teach pendant (§7.2b).

    tasrobot pendant --out FILE.DAT [--overwrite] [--end-point OPTION] [--speed N]
                     [--live] [--connect URL] [--realtime [FACTOR]] [--json]

The keyboard stands in for the teach arm (keys in :mod:`controllers.trajectory.pendant`;
the screen lists them; ``c`` switches between jogging the joints and jogging the gripper
centre along x, y, z, :mod:`controllers.trajectory.cartesian_jog`): LEARN runs on the
twin as in §7.2b — the arm follows the teach arm, MEM records a set, GRIP opens a closed
gripper for as long as it is held and closes an open one (recording a set either way),
45 sets bring the warning and 50 end teaching, ESC ends it. An existing recording is
refused unless ``--overwrite`` is given, and then OPFILE asks before it is replaced (the
answer decides: yes replaces it); LEARN asks the end-point option when the last set is
not the first (``--end-point`` answers it beforehand). Ctrl-C ends teaching as ESC does,
keeping the sets recorded so far, and exits with 130. A session of fewer than two sets
(ended or interrupted) never replaces an existing recording, and ``NAME.JOB`` is written
only with the recording. The run is held to wall time (``--realtime FACTOR``, default
1); ``--live`` shows the arm moving in a Rerun viewer.

The written file compiles (``tasrobot compile``) and replays (``tasrobot replay``) like
any other LEARN recording. Needs a terminal of at least 72x22 (works over SSH and in
tmux).
"""

from __future__ import annotations

import math
import os
import signal
import sys
from pathlib import Path

from tasrobot.commands.learn_summary import print_learn_summary
from tasrobot.commands.options import add_json, add_recording_out
from tasrobot.live_options import LiveRun, add_live_arguments
from tasrobot.output import print_json
from thesis import LEARN_END_POINT_OPTIONS

__all__ = ["HELP", "add_arguments", "run"]


#: The command's line in ``tasrobot --help``.
HELP = "teach the twin from the keyboard (a terminal teach pendant running LEARN)"


def add_arguments(p) -> None:
    add_recording_out(p, "recording")
    p.add_argument(
        "--end-point",
        choices=LEARN_END_POINT_OPTIONS,
        default=None,
        help="answer LEARN's end-point question beforehand (default: ask)",
    )
    p.add_argument(
        "--speed", type=int, choices=(1, 2, 3, 4), default=2, help="initial jog speed key"
    )
    add_json(p, help="print one JSON object at the end")
    add_live_arguments(p)
    p.set_defaults(realtime=1.0)


def _check_terminal() -> None:
    if not (sys.stdin.isatty() and sys.stdout.isatty()):
        raise ValueError("the pendant needs a terminal (stdin and stdout must be a tty)")
    if not os.environ.get("TERM") or os.environ.get("TERM") == "dumb":
        raise ValueError("the pendant needs a terminal that can draw (TERM is unset or dumb)")


def _teach(stdscr, args, live: LiveRun, twin):
    import curses

    from controllers.trajectory.operator import LabAssistant
    from controllers.trajectory.pendant import KeyboardTeachArm
    from controllers.trajectory.programs import learn, opfile, write_name_file
    from controllers.trajectory.replay import recording_written
    from tasrobot.pendant_tui import PendantConsole, PendantScreen

    curses.raw()  # Ctrl-C arrives as a key: it ends LEARN as ESC does
    operator = KeyboardTeachArm(twin, speed_index=args.speed - 1)
    screen = PendantScreen(stdscr, operator, pace=live.ratio_now, paused=live.paused)

    def on_sigint(_sig, _frame):  # a SIGINT from outside the terminal: the same as Ctrl-C
        screen.interrupted = True
        operator.esc()

    signal.signal(signal.SIGINT, on_sigint)
    operator.poll = screen.poll
    out = Path(args.out)  # checked by run (a trailing separator names a folder)
    screen.draw()

    def consent(existing: Path) -> bool:  # OPFILE's question, asked only with --overwrite
        return screen.ask_yes_no(f"{existing.name} EXISTS. OVERWRITE IT?")

    try:
        path = opfile(
            out.name, out.parent, consent=consent, overwrite=args.overwrite, name_file=False
        )
    except FileExistsError:
        if screen.interrupted:  # Ctrl-C at OPFILE's question: nothing taught, nothing written
            raise KeyboardInterrupt from None
        raise
    answers = {"end_point": args.end_point} if args.end_point else {}
    console = PendantConsole(screen, answers, on_pause=LabAssistant(twin, operator).on_pause)
    operator.attach()
    try:
        result = learn(
            twin.host,
            path,
            console,
            timeout_s=math.inf,  # a person at the keys: teaching ends at ESC, however long
            progress=lambda n, _m: operator.sets_recorded(n),
            overwrite=args.overwrite,  # OPFILE asked, and was answered yes
        )
    finally:
        operator.detach()
    if recording_written(result):
        write_name_file(path, out.parent, overwrite=args.overwrite)
    return result, screen


def run(args) -> int:
    from files import check_output_path

    check_output_path(args.out, "recording")  # before the terminal is taken over
    _check_terminal()
    import curses

    from controllers.trajectory.replay import recording_written
    from tasrobot.layouts import new_recording
    from tasrobot.pendant_tui import TerminalTooSmall
    from twin.system import Twin

    os.environ.setdefault("ESCDELAY", "25")  # a lone ESC is ESC after 25 ms, not 1 s
    for name in ("LINES", "COLUMNS"):  # curses then asks the terminal for its own size
        os.environ.pop(name, None)
    twin = Twin()
    rec = new_recording(app_id="tasrobot-pendant")
    live = LiveRun(args, rec)
    previous = signal.getsignal(signal.SIGINT)
    try:
        live.attach(twin, prefix=None, trace_rate_hz=50.0)
        result, screen = curses.wrapper(_teach, args, live, twin)
    except TerminalTooSmall as exc:
        raise ValueError(str(exc)) from None
    finally:
        signal.signal(signal.SIGINT, previous)
        live.close(quiet=args.json)
    _report(result, screen, args)
    kept_old = not recording_written(result)
    if screen.interrupted:
        what = "the existing recording is kept" if kept_old else "the sets recorded so far are kept"
        print(f"tasrobot pendant: interrupted; {what}", file=sys.stderr)
        return 130
    return 0 if result.status in ("done", "full") else 1


def _report(result, screen, args) -> None:
    out = result.to_dict()
    out["interrupted"] = screen.interrupted
    out["transcript"] = screen.log.lines
    if args.json:
        print_json(out)
        return
    print_learn_summary(out, " (Ctrl-C)" if screen.interrupted else "")
