"""The commands' live options: ``--live``, ``--connect URL``, ``--realtime [FACTOR]``.

Wiring only (the work is in :mod:`viz.live`): :func:`add_live_arguments` adds the
options to a command's parser; :class:`LiveRun` attaches a :class:`viz.live.TraceFeeder`
and a :class:`viz.live.Pacer` to each twin the command runs, streams the command's
recording while it goes, and says what pace it achieved.
"""

from __future__ import annotations

import argparse
import sys
from contextlib import ExitStack, contextmanager

__all__ = ["add_live_arguments", "LiveRun"]


def add_live_arguments(parser: argparse.ArgumentParser, *, realtime: bool = True) -> None:
    """Add ``--live``, ``--connect URL`` and (with ``realtime``) ``--realtime [FACTOR]``."""
    g = parser.add_argument_group("live view")
    g.add_argument(
        "--live",
        action="store_true",
        help="stream to a Rerun viewer while the run goes (spawns one where a display exists)",
    )
    g.add_argument(
        "--connect",
        default=None,
        metavar="URL",
        help="stream to a running viewer instead: rerun+http://HOST:9876/proxy or a port "
        "(implies --live)",
    )
    if not realtime:
        return
    g.add_argument(
        "--realtime",
        nargs="?",
        type=float,
        const=1.0,
        default=None,
        metavar="FACTOR",
        help="hold simulated time to wall time x FACTOR (default 1); without it the run "
        "goes as fast as it can",
    )


#: The slowest ``--realtime`` factor: a session's hour of simulated time at it lasts days.
MIN_REALTIME = 0.01


class _Streamed:
    """A recording whose 3D arm (and the feeder's scalar prefixes) were already streamed.

    Passes every call on to the recording except those that would log the same samples
    a second time.
    """

    def __init__(self, recording, prefixes: set[str]):
        self._recording = recording
        self._prefixes = prefixes

    def log_arm(self, *args, **kwargs) -> None:
        return None

    def trace(self, prefix: str, *args, **kwargs) -> None:
        if prefix.strip("/") not in self._prefixes:
            self._recording.trace(prefix, *args, **kwargs)

    def __getattr__(self, name: str):
        return getattr(self._recording, name)


class LiveRun:
    """A command run with the live options of ``args``.

    Parameters
    ----------
    args
        Parsed arguments carrying ``live``, ``connect`` and ``realtime``.
    recording
        The command's :class:`viz.recording.Recording` (what ``--rrd`` saves).
    """

    def __init__(self, args, recording):
        factor = getattr(args, "realtime", None)
        if factor is not None and not factor >= MIN_REALTIME:
            raise ValueError(
                f"--realtime FACTOR must be at least {MIN_REALTIME:g} (a run held to a slower "
                f"wall time would not end in a working day), got {factor:g}"
            )
        self.factor = factor
        self.recording = recording
        self.streaming = bool(getattr(args, "live", False) or getattr(args, "connect", None))
        self.view = None
        if self.streaming:  # rerun is imported only when asked for
            from viz.live import LiveView

            self.view = LiveView(recording, args.connect)
        self._feeders: list = []
        self._pacers: list = []
        self._reports: list = []
        self._prefixes: set[str] = set()
        self._bar = None
        self._bar_label = ""

    def attach(self, twin, *, prefix: str | None = "twin", trace_rate_hz: float | None = None):
        """Stream ``twin``'s trace (arm + ``prefix`` columns) and pace it, as asked."""
        from viz.live import Pacer, TraceFeeder

        if self.view is not None:
            self._feeders.append(
                TraceFeeder(twin, self.view, prefix=prefix, trace_rate_hz=trace_rate_hz).attach()
            )
            if prefix is not None:
                self._prefixes.add(prefix.strip("/"))
        if self.factor is not None:
            self._pacers.append(Pacer(self.factor, on_report=self._show).attach(twin))
        return twin

    def show_on(self, bar) -> None:
        """Show the achieved real-time ratio in progress bar ``bar``'s label as it goes."""
        self._bar, self._bar_label = bar, bar.label

    def _show(self, report) -> None:
        if self._bar is not None and report.wall_s > 0:
            self._bar.label = f"{self._bar_label} x{report.ratio:.2f} real time"

    def detach(self) -> None:
        """Send the attached twins' last rows and stop pacing them."""
        for feeder in self._feeders:
            feeder.finish()
        for pacer in self._pacers:
            self._reports.append(pacer.detach())
        self._feeders, self._pacers = [], []

    def final(self, recording=None):
        """Where to log the run's summary series: skips what the feeders already sent."""
        recording = self.recording if recording is None else recording
        if self.view is None:
            return recording
        return _Streamed(recording, set(self._prefixes))

    def flush(self) -> None:
        """Stream what was logged since the last flush (a stage's results)."""
        if self.view is not None:
            self.view.flush()

    @property
    def pace(self):
        """The :class:`viz.live.PaceReport` over every twin paced so far (or ``None``)."""
        if not self._reports:
            return None
        from viz.live import PaceReport

        sim = sum(r.sim_s for r in self._reports)
        wall = sum(r.wall_s for r in self._reports)
        return PaceReport(self.factor, sim, wall)

    @contextmanager
    def paused(self):
        """Wall time inside this block is not paced (see :meth:`viz.live.Pacer.paused`)."""
        with ExitStack() as stack:
            for pacer in self._pacers:
                stack.enter_context(pacer.paused())
            yield

    def ratio_now(self) -> float | None:
        """The simulated/wall ratio achieved so far on the twins being paced (or ``None``)."""
        if not self._pacers:
            return None
        return self._pacers[0].report().ratio

    def close(self, *, quiet: bool = False) -> None:
        """Finish: the final blueprint to the viewer, the achieved pace on stderr."""
        self.detach()
        if self.view is not None:
            self.view.close()
        pace = self.pace
        if pace is not None and pace.sim_s > 0 and not quiet:
            print(pace.line(), file=sys.stderr)
