"""A progress bar on stderr for long work (identification runs, replays, the demo).

Writes nothing to stdout, so ``--json`` output stays clean. On a terminal it redraws one
line; elsewhere (CI, pipes) it prints a line at every tenth of the work so logs stay short.
A stage of the work that does not advance the count (the grey-box fit's evaluations) is
shown with :meth:`Progress.note`: beside the bar on a terminal, a line of its own
elsewhere. With ``json_lines`` every line is a JSON object instead
(docs/decisions.md#progress-json-lines).
"""

from __future__ import annotations

import json
import sys
import time
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """Count work done out of ``total`` and show it on ``stream`` (stderr by default).

    Parameters
    ----------
    total
        Units of work expected (> 0).
    label
        Text shown before the bar.
    enabled
        ``False`` silences the bar (for example with ``--quiet``).
    json_lines
        Write JSON objects, one a line (``label``, ``done``, ``total``, ``elapsed_s``, and
        a note's ``stage`` and fields), at the moments a non-terminal stream gets a line.
    """

    def __init__(
        self,
        total: float,
        label: str = "",
        *,
        enabled: bool = True,
        stream: TextIO | None = None,
        json_lines: bool = False,
    ):
        if not total > 0:
            raise ValueError(f"total must be > 0, got {total!r}")
        self.total = float(total)
        self.label = label
        self.done = 0.0
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.json_lines = json_lines
        self._tty = not json_lines and bool(getattr(self.stream, "isatty", lambda: False)())
        self._note = ""
        self._fields: dict = {}
        self._drawn = 0
        self._start = time.perf_counter()
        self._last_decile = -1
        self._last_draw = 0.0

    def __enter__(self) -> Progress:
        self._draw(force=True)
        return self

    def __exit__(self, exc_type, *exc: object) -> None:
        if exc_type is not None and self.enabled:  # an error or Ctrl-C: end the bar's line
            if self._tty:  # only, so the message that follows stands on a line of its own
                self.stream.write("\n")
                self.stream.flush()
            self.enabled = False
            return
        self.close()

    def update(self, n: float = 1.0) -> None:
        """Add ``n`` units of finished work."""
        self.done = min(self.total, self.done + n)
        self._draw()

    def set(self, done: float) -> None:
        """Set the finished work to ``done`` units."""
        self.done = min(self.total, max(0.0, float(done)))
        self._draw()

    def __call__(self, done: float, total: float | None = None) -> None:
        """Use the bar as a ``progress(done, total)`` callback."""
        if total is not None and total > 0:
            self.total = float(total)
        self.set(done)

    def note(self, stage: str, text: str, **fields: float | int | str) -> None:
        """Show what the work is doing where the count does not move.

        Parameters
        ----------
        stage : str
            The stage's name (``greybox``); the JSON line's ``stage``.
        text : str
            Shown after the bar on a terminal (a line of its own elsewhere).
        **fields
            The figures behind ``text`` (JSON lines carry them).
        """
        self._note = text
        self._fields = {"stage": stage, **fields}
        self._draw(force=not self._tty)
        self._note, self._fields = "", {}

    def close(self) -> None:
        """Draw the final state and end the line."""
        if not self.enabled:
            return
        self._draw(force=True)
        if self._tty:
            self.stream.write("\n")
            self.stream.flush()
        self.enabled = False

    def _line(self) -> str:
        frac = self.done / self.total
        width = 30
        filled = int(round(frac * width))
        elapsed = time.perf_counter() - self._start
        bar = "#" * filled + "-" * (width - filled)
        if self.json_lines:
            line = {"label": self.label, "done": self.done, "total": self.total}
            return json.dumps({**line, "elapsed_s": round(elapsed, 3), **self._fields})
        note = f"  {self._note}" if self._note else ""
        return f"{self.label} [{bar}] {100 * frac:5.1f}% {elapsed:6.1f} s{note}"

    def _draw(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if self._tty:
            if force or now - self._last_draw > 0.1:
                line = self._line()
                self.stream.write("\r" + line.ljust(self._drawn))  # over a longer note
                self._drawn = len(line)
                self.stream.flush()
                self._last_draw = now
            return
        decile = int(10 * self.done / self.total)
        if force or decile > self._last_decile:
            self._last_decile = decile
            self.stream.write(self._line() + "\n")
            self.stream.flush()
