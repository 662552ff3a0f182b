"""The teach pendant's terminal screen: LEARN on the twin, taught from the keyboard (§7.2b).

Terminal UI with the standard library's :mod:`curses` (ncurses): it is in every CPython
on Linux and macOS, needs nothing installed, and draws through terminfo, so it works
over SSH and inside tmux or screen. Nothing here needs more than a grid of characters
and non-blocking key reads, which is what curses is for.

The program is LEARN itself (:func:`controllers.trajectory.programs.learn`) with OPFILE's question
first (:func:`controllers.trajectory.programs.opfile`), run on a twin through its host door; the
keyboard is the teach arm (:class:`controllers.trajectory.pendant.KeyboardTeachArm`, a lab process
of the twin that reads the keys between LEARN's host calls), a :class:`viz.live.Pacer`
holds simulated time to wall time, and LEARN's messages and questions (the end-point
option, keeping a full memory) come to this screen through a :class:`PendantConsole`.
Ctrl-C is taken as ESC, so the sets recorded so far are kept as ESC keeps them.
"""

from __future__ import annotations

import curses
import time
from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field

from controllers.trajectory.pendant import JOINTS, PendantState
from controllers.trajectory.programs import Console

__all__ = ["MIN_COLS", "MIN_ROWS", "TerminalTooSmall", "PendantScreen", "PendantConsole"]

MIN_COLS, MIN_ROWS = 72, 22
_REDRAW_S = 0.05
_KEY_HELP = (
    "q/a body  w/s shoulder  e/d elbow  r/f pitch  t/g roll  (+/-)  c Cartesian",
    "1-4 jog speed 2/5/10/20 deg/s   m or space MEM   o GRIP   ESC ends",
)
_CARTESIAN_HELP = (
    "q/a x  w/s y  e/d z (gripper centre)  r/f pitch  t/g roll  (+/-)  c joint",
    "1-4 jog speed 5/10/20/40 mm/s   m or space MEM   o GRIP   ESC ends",
)
_END_POINT = {"i": "ignore", "r": "replace", "a": "append", "v": "reverse"}


class TerminalTooSmall(ValueError):
    """The terminal cannot hold the pendant."""

    def __init__(self, cols: int, rows: int):
        super().__init__(
            f"the terminal is {cols}x{rows}; the pendant needs at least {MIN_COLS}x{MIN_ROWS} "
            "(enlarge the window or the tmux pane)"
        )


@dataclass
class _Log:
    lines: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    def add(self, text: str) -> None:
        self.lines.append(text)
        if "WARNING" in text or "MEMORY FULL" in text:
            self.warnings.append(text)


class PendantScreen:
    """The curses screen of the pendant.

    Parameters
    ----------
    stdscr
        The curses window (from :func:`curses.wrapper`).
    operator
        The :class:`controllers.trajectory.pendant.KeyboardTeachArm` the keys go to.
    pace
        Returns the achieved simulated/wall ratio so far (shown), or ``None``.
    paused
        A context in which waiting for an answer does not count as running time.
    """

    def __init__(
        self,
        stdscr,
        operator,
        pace: Callable[[], float | None] | None = None,
        paused: Callable[[], AbstractContextManager] = nullcontext,
    ):
        self.win = stdscr
        self.paused = paused
        self.operator = operator
        self.pace = pace
        self.log = _Log()
        self.hint = ""
        self.interrupted = False
        self._last_draw = -1.0
        rows, cols = stdscr.getmaxyx()
        if rows < MIN_ROWS or cols < MIN_COLS:
            raise TerminalTooSmall(cols, rows)
        curses.curs_set(0)
        stdscr.nodelay(True)
        stdscr.keypad(True)

    # ----------------------------------------------------------------- keys
    def poll(self, t: float | None = None) -> None:
        """Take every waiting key, then redraw if it is time (the operator's poll hook)."""
        while True:
            try:
                key = self.win.get_wch()
            except curses.error:
                break
            self._key(key)
        now = time.monotonic()
        if now - self._last_draw >= _REDRAW_S:
            self.draw()

    def _key(self, key) -> None:
        if key == curses.KEY_RESIZE:
            self.draw()
            return
        if key == "\x1b":
            self.operator.esc()
            self.hint = "ESC: LEARN ends"
            return
        if key == "\x03":
            self.interrupted = True
            self.operator.esc()
            self.hint = "Ctrl-C: LEARN ends, the sets recorded so far are kept"
            return
        if isinstance(key, int):
            name = curses.keyname(key).decode(errors="replace")
            self.hint = f"{name} does nothing here; the keys are below"
            return
        self.hint = self.operator.press(key.lower() if key.isalpha() else key) or ""

    def ask(self, question: str, choices: dict[str, str], default: str) -> str:
        """Ask ``question`` and wait for one of ``choices`` (key -> answer)."""
        if self.interrupted:
            return default
        keys = "/".join(choices)
        self.hint = f"{question} [{keys}]"
        self.draw()
        self.win.nodelay(False)
        try:
            with self.paused():
                return self._wait_answer(question, choices, default)
        finally:
            self.win.nodelay(True)

    def _wait_answer(self, question: str, choices: dict[str, str], default: str) -> str:
        keys = "/".join(choices)
        while True:
            key = self.win.get_wch()
            if key == "\x03":
                self.interrupted = True
                return default
            if isinstance(key, str) and key.lower() in choices:
                answer = choices[key.lower()]
                self.hint = f"{question} -> {answer}"
                return answer
            if key != curses.KEY_RESIZE:
                self.hint = f"{question} [{keys}]  (press one of {keys})"
            self.draw()

    def ask_yes_no(self, question: str) -> bool:
        """A Y/N question."""
        return self.ask(question, {"y": "yes", "n": "no"}, "no") == "yes"

    # ----------------------------------------------------------------- drawing
    def draw(self) -> None:
        """Redraw the whole screen (or the too-small notice)."""
        self._last_draw = time.monotonic()
        win = self.win
        win.erase()
        rows, cols = win.getmaxyx()
        if rows < MIN_ROWS or cols < MIN_COLS:
            self._put(0, 0, f"TERMINAL TOO SMALL: {cols}x{rows}, THE PENDANT NEEDS")
            self._put(1, 0, f"{MIN_COLS}x{MIN_ROWS}. ENLARGE IT (KEYS STILL WORK).")
            win.refresh()
            return
        s = self.operator.state()
        self._header(s)
        self._joints(s, 3)
        self._switches(s, 10)
        self._gripper(s, 11)
        self._put(13, 0, "LEARN:", curses.A_BOLD)
        for i, line in enumerate(self.log.lines[-4:]):
            self._put(14 + i, 2, line[: cols - 3])
        if self.log.warnings:
            self._put(18, 0, self.log.warnings[-1][: cols - 1], curses.A_REVERSE)
        self._put(19, 0, self.hint[: cols - 1], curses.A_BOLD)
        for i, text in enumerate(_CARTESIAN_HELP if s.cartesian else _KEY_HELP):
            self._put(rows - 2 + i, 0, text[: cols - 1], curses.A_DIM)
        win.refresh()

    def _put(self, y: int, x: int, text: str, attr: int = 0) -> None:
        try:
            self.win.addstr(y, x, text, attr)
        except curses.error:
            pass  # the bottom-right cell cannot be written; nothing is lost

    def _header(self, s: PendantState) -> None:
        mode = "TEACHING" if s.teaching else "SELFADJ: arm moving to the teach arm"
        ratio = self.pace() if self.pace is not None else None
        pace = f"  x{ratio:.2f} real time" if ratio is not None else ""
        jog = (
            f"CARTESIAN jog {s.speed_mm_s:g} mm/s"
            if s.cartesian
            else f"JOINT jog {s.speed_deg_s:g} deg/s"
        )
        self._put(0, 0, "TASROBOT0 TEACH PENDANT (LEARN)", curses.A_BOLD)
        self._put(1, 0, f"{mode}   t = {s.time_s:7.2f} s{pace}   {jog}")

    def _joints(self, s: PendantState, y: int) -> None:
        self._put(y, 0, f"{'joint':10}{'teach arm deg':>15}{'code':>8}{'arm deg':>12}")
        for i, name in enumerate(JOINTS):
            row = f"{name:10}{s.angles_deg[i]:15.2f}{s.codes[i]:8d}{s.arm_deg[i]:12.2f}"
            self._put(y + 1 + i, 0, row)

    def _switches(self, s: PendantState, y: int) -> None:
        grip = "OPEN" if s.gripper_open else "closed"
        self._put(
            y,
            0,
            f"SETS {s.n_sets:2d}/50   gripper {grip} (pot code {s.gripper_code})   "
            f"MEM {'ON ' if s.mem else 'off'}  GRIP {'ON ' if s.grip else 'off'}",
            curses.A_BOLD,
        )

    def _gripper(self, s: PendantState, y: int) -> None:
        teach = " ".join(f"{a}{_mm(v)}" for a, v in zip("xyz", s.gripper_mm, strict=True))
        arm = " ".join(_mm(v) for v in s.arm_gripper_mm)
        self._put(y, 0, f"gripper mm  teach arm {teach}   arm {arm}")
        if s.notice:
            self._put(y + 1, 0, s.notice[: self.win.getmaxyx()[1] - 1], curses.A_REVERSE)


def _mm(v: float) -> str:
    """A position in mm to a tenth, never ``-0.0``."""
    return f"{round(v, 1) + 0.0:7.1f}"


class PendantConsole(Console):
    """LEARN's console on the pendant screen: messages to its log, questions to the keys."""

    def __init__(self, screen: PendantScreen, answers=None, on_pause=None):
        super().__init__(answers, on_pause=on_pause, on_message=screen.log.add)
        self.screen = screen

    def ask(self, key: str, question: str, default: str) -> str:
        if key in self.answers or self.screen.interrupted:
            return super().ask(key, question, default)
        if key == "end_point":
            answer = self.screen.ask(
                "END-POINT: i)gnore r)eplace a)ppend v)reverse?", _END_POINT, default
            )
        elif key == "keep_full":
            answer = "yes" if self.screen.ask_yes_no("MEMORY FULL. KEEP THE DATA?") else "no"
        else:
            answer = default
        self.say(f"{question} -> {answer}")
        return answer
