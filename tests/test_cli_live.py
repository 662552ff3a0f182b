"""tasrobot.live_options: the commands' --live/--connect/--realtime options and what they add."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from tasrobot.cli import build_parser, main
from tasrobot.live_options import LiveRun, add_live_arguments
from viz.recording import Recording


class _Sink:
    """Stands in for viz.live.LiveView: the recording and how often it was flushed."""

    def __init__(self, recording):
        self.recording = recording
        self.flushes = 0
        self.closed = False

    def flush(self, final: bool = False) -> None:
        self.flushes += 1

    def close(self) -> None:
        self.closed = True


def _args(*argv: str) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_live_arguments(p)
    return p.parse_args(list(argv))


def test_realtime_takes_an_optional_factor():
    assert _args().realtime is None
    assert _args("--realtime").realtime == 1.0
    assert _args("--realtime", "4").realtime == 4.0
    assert not _args().live and _args("--connect", "9876").connect == "9876"


@pytest.mark.parametrize("command", ["step", "identify", "replay", "teach", "demo", "pendant"])
def test_every_live_command_has_the_options(command):
    help_text = build_parser()._subparsers._group_actions[0].choices[command].format_help()
    assert "--live" in help_text and "--connect" in help_text
    assert ("--realtime" in help_text) == (command != "demo")


def test_without_options_a_live_run_changes_nothing():
    from twin.events import LabProcesses
    from twin.system import Twin

    rec = Recording()
    live = LiveRun(_args(), rec)
    twin = Twin()
    live.attach(twin)
    (lab,) = [s for s in twin.event_sources if isinstance(s, LabProcesses)]
    assert lab.next_event_time() == math.inf  # nothing attached: the run goes as fast as it can
    assert live.final() is rec and live.pace is None
    live.close()


def test_what_the_feeder_streamed_is_not_logged_twice():
    from twin.system import Twin
    from twin.trace import qpos_of

    rec = Recording()
    live = LiveRun(_args(), rec)
    sink = _Sink(rec)
    live.view, live.streaming = sink, True
    twin = Twin()
    live.attach(twin, prefix="twin", trace_rate_hz=100.0)
    twin.advance(0.5)
    live.detach()
    n_ops = len(rec._ops)
    assert sink.flushes >= 1 and len(twin.trace) == 51  # 0 .. 0.5 s at 100 Hz
    out = live.final()
    out.log_arm(twin.arm.model, twin.trace.times, qpos_of(twin.trace, twin.arm.model.nq))
    out.trace("twin", twin.trace)
    assert len(rec._ops) == n_ops  # both already streamed
    out.series("step/x", [0.0, 1.0], [1.0, 2.0])
    out.trace("other", twin.trace)
    assert len(rec._ops) > n_ops + 1
    live.close()
    assert sink.closed


def test_step_with_realtime_reports_the_achieved_ratio(capsys):
    assert main(["step", "--joint", "body", "--duration", "1", "--realtime", "8", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    pace = doc["realtime"]
    assert pace["factor"] == 8.0 and pace["sim_s"] > 1.0  # the step test and its rest
    assert pace["sim_s"] == pytest.approx(pace["wall_s"] * pace["ratio"])
    assert np.isfinite(pace["error_pct"])


def test_step_with_realtime_prints_the_ratio_on_stderr(capsys):
    assert main(["step", "--joint", "shoulder", "--duration", "0.5", "--realtime", "10"]) == 0
    err = capsys.readouterr().err
    assert "real time:" in err and "(asked 10)" in err


def test_the_pendant_without_a_terminal_is_a_one_line_error(tmp_path, capsys):
    assert main(["pendant", "--out", str(tmp_path / "X.DAT")]) == 2
    err = capsys.readouterr().err
    assert "needs a terminal" in err and "Traceback" not in err
    assert not (tmp_path / "X.DAT").exists()
