"""A live twin: stream a run to a Rerun viewer as it goes, and hold simulated time to wall time.

The twin's only clock is simulated time (the Lab Master's real-time clock that GO
reads, §7.2d, and every board event of the scheduler in :mod:`twin.system`); the people
who watch the arm replay, or teach it from the keyboard as the operator of §2.4/§7.2b
did with the teach arm, need it to move at the pace of a wall clock and to see it move
while it does. Both are lab-side processes of the twin
(``Twin.add_lab_process``), outside the scheduler's loop:

- :class:`Pacer` sleeps whenever simulated time runs ahead of ``factor`` × wall time and
  reports the ratio it achieved (:class:`PaceReport`);
- :class:`TraceFeeder` takes the twin's new trace rows at most every ``min_wall_s`` of
  wall time and logs them into a :class:`viz.recording.Recording` (the 3D arm and, under a
  prefix, every scalar column), which :class:`LiveView` streams to the viewer with
  ``Recording.stream_to``: the same entities and blueprint as the saved file.

:class:`LiveView` either spawns a viewer (where a display exists) or connects to a
running one over gRPC (``rerun+http://HOST:PORT/proxy``, what ``rerun``, ``rerun
--web-viewer`` and, headless, ``rerun --serve-web`` listen on).
"""

from __future__ import annotations

import math
import os
import shutil
import socket
import sys
import time
import uuid
from collections.abc import Callable, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlparse

import rerun as rr

from records import Record
from twin.trace import qpos_of
from viz.recording import Recording

__all__ = [
    "PaceReport",
    "Pacer",
    "TraceFeeder",
    "LiveView",
    "grpc_url",
    "display_available",
    "bench_realtime",
]

_SCHEMES = ("rerun", "rerun+http", "rerun+https")


# --------------------------------------------------------------------------- pacing ---


@dataclass(frozen=True)
class PaceReport(Record):
    """What a :class:`Pacer` achieved: simulated and wall seconds since it started."""

    factor: float
    sim_s: float
    wall_s: float

    @property
    def ratio(self) -> float:
        """Achieved simulated seconds per wall second (the target is ``factor``)."""
        return self.sim_s / self.wall_s if self.wall_s > 0 else math.nan

    @property
    def error_pct(self) -> float:
        """Wall time's deviation from ``sim_s / factor``, percent (+ = slower than asked)."""
        want = self.sim_s / self.factor
        return 100.0 * (self.wall_s - want) / want if want > 0 else math.nan

    def line(self) -> str:
        """One line for the terminal."""
        return (
            f"real time: {self.sim_s:.2f} s simulated in {self.wall_s:.2f} s wall, "
            f"ratio {self.ratio:.3f} (asked {self.factor:g})"
        )

    derived = ("ratio", "error_pct")


class Pacer:
    """Hold a twin's simulated time to ``factor`` × wall time (a lab process).

    Every ``period_s`` of simulated time it sleeps until the wall clock has caught up
    with ``t / factor`` since :meth:`attach`. It can only slow a run down: a twin slower
    than the factor asked for runs as fast as it can, and the report says so.

    Parameters
    ----------
    factor
        Simulated seconds per wall second (> 0; 1 = real time).
    period_s
        Simulated time between checks (s).
    clock, sleep
        Wall clock and sleep (replaceable in tests).
    on_report
        Called with the :class:`PaceReport` so far about twice a second of wall time
        (to show the achieved ratio while the run goes).
    """

    def __init__(
        self,
        factor: float = 1.0,
        period_s: float = 0.01,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
        on_report: Callable[[PaceReport], None] | None = None,
    ):
        factor = float(factor)
        if not (factor > 0 and math.isfinite(factor)):
            raise ValueError(f"real-time factor must be a finite number > 0, got {factor:g}")
        if not period_s > 0:
            raise ValueError(f"period_s must be > 0 s, got {period_s}")
        self.factor = factor
        self.period_s = float(period_s)
        self._clock = clock
        self._sleep = sleep
        self._twin = None
        self._t0 = 0.0
        self._w0 = 0.0
        self.on_report = on_report
        self._last_report = -math.inf

    def attach(self, twin) -> Pacer:
        """Start pacing ``twin`` from now (its present time is wall time 0)."""
        self._twin = twin
        self._t0 = twin.time
        self._w0 = self._clock()
        twin.add_lab_process(self)
        return self

    def detach(self) -> PaceReport:
        """Stop pacing; the report up to now."""
        report = self.report()
        if self._twin is not None:
            self._twin.remove_lab_process(self)
        return report

    @contextmanager
    def paused(self):
        """Wall time spent inside this block (a question on screen) is not paced or counted."""
        w = self._clock()
        try:
            yield
        finally:
            self._w0 += self._clock() - w

    def report(self) -> PaceReport:
        """Simulated and wall time since :meth:`attach`."""
        sim = (self._twin.time - self._t0) if self._twin is not None else 0.0
        return PaceReport(self.factor, sim, self._clock() - self._w0)

    # the lab-process protocol of twin.system.Twin
    def next_time(self, t: float) -> float:
        return t + self.period_s

    def act(self, t: float) -> None:
        now = self._clock()
        ahead = self._w0 + (t - self._t0) / self.factor - now
        if ahead > 0:
            self._sleep(ahead)
            now = self._clock()
        if self.on_report is not None and now - self._last_report >= 0.5:
            self._last_report = now
            self.on_report(PaceReport(self.factor, t - self._t0, now - self._w0))


def bench_realtime(sim_s: float = 30.0, factor: float = 1.0, chunk_s: float = 0.05) -> dict:
    """``--realtime``'s figure: a powered twin held to ``factor`` x wall time for ``sim_s``.

    The twin is advanced in ``chunk_s`` pieces, as a host program's calls advance it.
    Returns the :class:`PaceReport` as a dict with ``abs_error_pct``, the deviation of the
    wall time from ``sim_s / factor`` (the target is within 2 %).
    """
    from twin.system import Twin

    twin = Twin()
    pacer = Pacer(factor).attach(twin)
    for _ in range(int(round(sim_s / chunk_s))):
        twin.advance(chunk_s)
    rep = pacer.detach().to_dict()
    rep["abs_error_pct"] = abs(rep["error_pct"])
    return rep


# --------------------------------------------------------------------------- streaming ---


def grpc_url(text: str) -> str:
    """The viewer's gRPC URL from ``--connect``'s text: a URL, ``HOST:PORT`` or a port.

    ``rerun://``, ``rerun+http://`` or ``rerun+https://`` with path ``/proxy``; a bare
    port means ``rerun+http://127.0.0.1:PORT/proxy``.
    """
    text = text.strip()
    if text.isdigit():
        text = f"127.0.0.1:{text}"
    if "://" not in text:
        text = f"rerun+http://{text}/proxy"
    url = urlparse(text)
    if url.scheme not in _SCHEMES:
        raise ValueError(f"--connect URL must start with rerun+http:// (or rerun://), got {text!r}")
    try:
        port = url.port
    except ValueError:
        port = None
    if not url.hostname or port is None or not 0 < port < 65536:
        raise ValueError(f"--connect URL needs a host and a port, got {text!r}")
    if url.path != "/proxy":
        raise ValueError(f"--connect URL's path must be /proxy, got {text!r}")
    return text


def display_available(env: Mapping[str, str] | None = None) -> bool:
    """Whether a viewer window can be opened here (X11/Wayland display, or macOS/Windows)."""
    env = os.environ if env is None else env
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def _check_listening(url: str, timeout_s: float = 3.0) -> None:
    """A one-line error now, rather than a flush that times out after the run."""
    u = urlparse(url)
    try:
        socket.create_connection((u.hostname, u.port), timeout_s).close()
    except OSError as exc:
        raise ValueError(
            f"no viewer is listening at {url} ({exc.strerror or exc}); start one with "
            "`rerun` or `rerun --serve-web` first"
        ) from None


def _viewer_executable() -> str | None:
    here = Path(sys.executable).with_name("rerun")
    return str(here) if here.exists() else shutil.which("rerun")


class LiveView:
    """A live Rerun stream of a :class:`viz.recording.Recording`.

    Parameters
    ----------
    recording
        The recording whose entities are streamed (its ``recording_id`` is fixed here if
        it had none, so a file saved from it later is the same recording).
    connect
        gRPC URL of a running viewer (see :func:`grpc_url`); ``None`` spawns one, which
        needs a display.
    """

    def __init__(self, recording: Recording, connect: str | None = None):
        self.recording = recording
        if recording.recording_id is None:
            recording.recording_id = str(uuid.uuid4())
        self.url = grpc_url(connect) if connect is not None else None
        if self.url is None and not display_available():
            raise ValueError(
                "--live found no display to open a viewer on; start one (`rerun --serve-web` "
                "here, or `rerun` on a desktop) and pass --connect rerun+http://HOST:9876/proxy"
            )
        self.stream = rr.RecordingStream(recording.app_id, recording_id=recording.recording_id)
        if self.url is not None:
            _check_listening(self.url)
            self.stream.connect_grpc(self.url)
        else:
            rr.spawn(executable_path=_viewer_executable(), recording=self.stream)
        self.closed = False

    def flush(self, final: bool = False) -> None:
        """Send what the recording logged since the last flush."""
        if not self.closed:
            self.recording.stream_to(self.stream, final=final)

    def close(self, timeout_s: float = 10.0) -> None:
        """Send the rest with the final blueprint and hang up (waits for the data to leave)."""
        if self.closed:
            return
        self.closed = True
        try:
            self.recording.stream_to(self.stream, final=True)
            self.stream.flush(timeout_sec=timeout_s)
        except RuntimeError as exc:  # the viewer went away during the run
            print(f"live view: not all data reached the viewer ({exc})", file=sys.stderr)
        finally:
            self.stream.disconnect()


class TraceFeeder:
    """Log a twin's trace into a recording while it grows, and stream it (a lab process).

    Every ``period_s`` of simulated time it looks at the clock; when ``min_wall_s`` of
    wall time have passed since the last send, the trace rows recorded since then go into
    ``view.recording`` — the 3D arm (``Recording.log_arm``) and, when ``prefix`` is given,
    every scalar column (``Recording.trace``) — and out to the viewer. A trace restarted
    by the program (``Twin.start_trace``) is followed from its first row.

    Parameters
    ----------
    twin
        The twin whose ``trace`` is streamed.
    view
        The live view (or any object with ``recording`` and ``flush()``).
    prefix
        Entity prefix of the scalar columns (``None``: the arm only).
    trace_rate_hz
        Start a trace at this rate if the twin has none running (``None``: wait for one).
    """

    def __init__(
        self,
        twin,
        view,
        *,
        prefix: str | None = "twin",
        trace_rate_hz: float | None = None,
        period_s: float = 0.02,
        min_wall_s: float = 0.1,
        clock: Callable[[], float] = time.perf_counter,
    ):
        self.twin = twin
        self.view = view
        self.prefix = prefix
        self.period_s = float(period_s)
        self.min_wall_s = float(min_wall_s)
        self._clock = clock
        self._trace = None
        self._sent = 0
        self._last_wall = -math.inf
        if trace_rate_hz is not None and twin.trace is None:
            twin.start_trace(trace_rate_hz)
        #: Rows logged so far (all traces followed).
        self.rows = 0

    def attach(self) -> TraceFeeder:
        """Start serving (``Twin.add_lab_process``)."""
        self.twin.add_lab_process(self)
        return self

    def feed(self) -> int:
        """Log and send the rows recorded since the last call; returns how many."""
        trace = self.twin.trace
        if trace is None:
            return 0
        if trace is not self._trace:
            self._trace, self._sent = trace, 0
        n = len(trace)
        if n <= self._sent:
            return 0
        part = trace.rows(self._sent, n)
        self._sent = n
        rec = self.view.recording
        model = self.twin.arm.model
        rec.log_arm(model, part.times, qpos_of(part, model.nq))
        if self.prefix is not None:
            rec.trace(self.prefix, part)
        self.view.flush()
        self._last_wall = self._clock()
        self.rows += len(part)
        return len(part)

    def finish(self) -> None:
        """Send the last rows and stop serving."""
        self.twin.remove_lab_process(self)
        self.feed()

    # the lab-process protocol of twin.system.Twin
    def next_time(self, t: float) -> float:
        return t + self.period_s

    def act(self, t: float) -> None:
        if self._clock() - self._last_wall >= self.min_wall_s:
            self.feed()
