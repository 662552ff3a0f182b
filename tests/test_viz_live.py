"""viz.live: the pacer against a fake and a real clock, URLs, and a live run over gRPC."""

from __future__ import annotations

import collections
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from tasrobot.cli import main
from twin.system import Twin
from viz.live import Pacer, bench_realtime, display_available, grpc_url


class FakeClock:
    def __init__(self):
        self.now = 100.0
        self.slept: list[float] = []

    def __call__(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        self.slept.append(s)
        self.now += s


def test_pacer_sleeps_exactly_what_simulated_time_runs_ahead():
    clock = FakeClock()
    twin = Twin()
    pacer = Pacer(2.0, clock=clock, sleep=clock.sleep).attach(twin)
    twin.advance(1.0)  # the twin costs no wall time on the fake clock
    rep = pacer.detach()
    assert rep.sim_s == pytest.approx(1.0, abs=1e-9)
    # the last act is at or before t = 1 s: wall time 0.5 s at x2, less at most one period
    assert 0.5 - 0.01 / 2 - 1e-9 <= rep.wall_s <= 0.5 + 1e-9
    assert len(clock.slept) >= 99


def test_pacer_reports_the_ratio_while_the_run_goes():
    clock = FakeClock()
    twin = Twin()
    seen = []
    Pacer(1.0, clock=clock, sleep=clock.sleep, on_report=seen.append).attach(twin)
    twin.advance(3.0)
    assert 5 <= len(seen) <= 8  # about twice a second of (fake) wall time
    assert all(r.ratio == pytest.approx(1.0, abs=1e-6) for r in seen[1:])


def test_pacer_never_speeds_up_a_slow_twin():
    clock = FakeClock()
    twin = Twin()
    pacer = Pacer(1.0, clock=clock, sleep=clock.sleep).attach(twin)
    real_advance = twin.advance
    for _ in range(10):
        real_advance(0.1)
        clock.now += 0.2  # the twin took twice its simulated time
    rep = pacer.detach()
    # it held the first 0.1 s to real time, then never slept: the twin was always late
    assert rep.wall_s == pytest.approx(0.1 + 10 * 0.2, abs=0.011)
    assert rep.ratio < 0.5 and rep.error_pct > 100.0


@pytest.mark.parametrize("bad", [0.0, -1.0, float("inf"), float("nan")])
def test_pacer_refuses_bad_factors(bad):
    with pytest.raises(ValueError, match="factor"):
        Pacer(bad)


def test_bench_realtime_reports_the_pacers_figures_on_a_real_twin():
    """--realtime's figure on a real twin and a real clock, 1 s simulated at x8: the
    report is the pacer's, its error the deviation from sim_s / factor (how close the
    wall time comes is `tasrobot bench --only realtime`'s ``realtime_abs_error_pct``)."""
    rep = bench_realtime(sim_s=1.0, factor=8.0)
    assert rep["sim_s"] == pytest.approx(1.0, abs=1e-6) and rep["factor"] == 8.0
    want = rep["sim_s"] / rep["factor"]
    assert rep["error_pct"] == pytest.approx(100.0 * (rep["wall_s"] - want) / want)
    assert rep["abs_error_pct"] == abs(rep["error_pct"])


@pytest.mark.parametrize(
    "text, url",
    [
        ("9876", "rerun+http://127.0.0.1:9876/proxy"),
        ("localhost:9000", "rerun+http://localhost:9000/proxy"),
        ("rerun+http://10.0.0.2:9876/proxy", "rerun+http://10.0.0.2:9876/proxy"),
    ],
)
def test_grpc_url_accepts_ports_hosts_and_urls(text, url):
    assert grpc_url(text) == url


@pytest.mark.parametrize(
    "text", ["http://x:9876/proxy", "rerun+http://x:9876/", "rerun+http://x/proxy", "x:99999"]
)
def test_grpc_url_rejects_what_the_sdk_cannot_connect_to(text):
    with pytest.raises(ValueError, match="--connect"):
        grpc_url(text)


def test_display_detection():
    if sys.platform.startswith("linux"):
        assert not display_available({})
        assert display_available({"DISPLAY": ":0"})
        assert display_available({"WAYLAND_DISPLAY": "wayland-0"})


def test_live_without_a_display_is_a_one_line_error(monkeypatch, capsys):
    if not sys.platform.startswith("linux"):
        pytest.skip("display detection is Linux-specific")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["step", "--joint", "body", "--duration", "0.5", "--live"]) == 2
    err = capsys.readouterr().err
    assert "no display" in err and "--connect" in err and "Traceback" not in err


def test_connecting_to_a_port_nobody_listens_on_is_a_one_line_error(capsys, monkeypatch):
    """Said before the run, not after it (how long it takes is ``live_refused_connect_s``
    of `tasrobot bench`): the step test never starts."""
    import lab.steptest

    started = []
    monkeypatch.setattr(lab.steptest, "run_step_test", lambda *a, **k: started.append(a))
    port = _free_port()
    assert main(["step", "--joint", "body", "--duration", "0.5", "--connect", str(port)]) == 2
    err = capsys.readouterr().err
    assert "no viewer is listening" in err and "Traceback" not in err
    assert started == []


def test_bad_connect_url_and_factor_exit_2(capsys):
    assert main(["step", "--joint", "body", "--connect", "http://x/proxy"]) == 2
    assert main(["step", "--joint", "body", "--realtime", "0"]) == 2
    assert "Traceback" not in capsys.readouterr().err


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _entities(path: Path) -> dict[str, tuple[float, float]]:
    """Entity -> (first, last) sim_time (s) of its temporal data."""
    spans: dict = collections.defaultdict(lambda: [np.inf, -np.inf])
    for chunk in RrdReader(str(path)).stream():
        ent = chunk.entity_path
        if ent.startswith("/__"):
            continue
        if "sim_time" not in chunk.timeline_names:
            spans[ent]  # static: present, no range
            continue
        rb = chunk.to_record_batch()
        ns = rb.column(rb.schema.names.index("sim_time")).cast("int64").to_numpy()
        lo, hi = spans[ent]
        spans[ent] = [min(lo, ns.min() * 1e-9), max(hi, ns.max() * 1e-9)]
    return {k: tuple(v) for k, v in spans.items()}


@pytest.fixture
def grpc_endpoint(tmp_path):
    """A Rerun gRPC proxy on a loopback port that saves what it receives to a file."""
    port = _free_port()
    out = tmp_path / "received.rrd"
    exe = Path(sys.executable).with_name("rerun")
    proc = subprocess.Popen(
        [str(exe), "--serve-grpc", "--port", str(port), "--bind", "127.0.0.1", "--save", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        env={**os.environ, "RERUN_ANALYTICS": "0"},
    )
    deadline = time.monotonic() + 30
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), 0.2).close()
            break
        except OSError:
            if time.monotonic() > deadline or proc.poll() is not None:
                os.killpg(proc.pid, signal.SIGTERM)
                pytest.fail("the rerun gRPC server did not start")
            time.sleep(0.1)

    def stop() -> Path:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=20)
        return out

    yield f"rerun+http://127.0.0.1:{port}/proxy", stop
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=20)


@pytest.mark.filterwarnings("ignore:RRD file has no footer")  # a streamed save has none
def test_a_live_step_test_streams_the_file_recordings_entities_over_grpc(
    tmp_path, grpc_endpoint, capsys
):
    url, stop = grpc_endpoint
    rrd = tmp_path / "step.rrd"
    args = ["step", "--joint", "elbow", "--duration", "1.5", "--rrd", str(rrd)]
    assert main([*args, "--connect", url, "--json"]) == 0
    capsys.readouterr()
    time.sleep(0.5)
    live = _entities(stop())
    saved = _entities(rrd)
    assert {"/arm/forearm", "/twin/elbow/pot_v", "/step/elbow/pot_v"} <= set(live)
    assert set(live) == set(saved)
    for ent in ("/arm/forearm", "/twin/elbow/pot_v", "/step/elbow/pot_v"):
        assert live[ent] == pytest.approx(saved[ent], abs=1e-6), ent
    lo, hi = live["/twin/elbow/pot_v"]
    assert lo == pytest.approx(0.0, abs=0.02) and hi > 1.5


@pytest.mark.filterwarnings("ignore:RRD file has no footer")
def test_stream_to_sends_each_logged_sample_once(tmp_path):
    """Recording.stream_to: what was logged since the last call, never twice, and the
    whole recording by the end (the same rows as save writes)."""
    from viz.recording import Recording

    rec = Recording(recording_id="live-test")
    stream = rr.RecordingStream("tasrobot", recording_id="live-test")
    memory = stream.memory_recording()
    rec.series("a/x", [0.0, 0.1], [1.0, 2.0])
    rec.stream_to(stream)
    rec.series("a/x", [0.2, 0.3], [3.0, 4.0])
    rec.series("b/y", [0.2], [5.0])
    rec.stream_to(stream)
    rec.stream_to(stream, final=True)  # nothing new: only the final blueprint
    stream.flush()
    live = tmp_path / "live.rrd"
    live.write_bytes(memory.drain_as_bytes())
    saved = rec.save(tmp_path / "saved.rrd")

    def rows(path, entity):
        values = []
        for chunk in RrdReader(str(path)).stream():
            if chunk.entity_path == entity and "sim_time" in chunk.timeline_names:
                rb = chunk.to_record_batch()
                values += rb.column(rb.schema.names.index("Scalars:scalars")).to_pylist()
        return sorted(v[0] for v in values)

    assert rows(live, "/a/x") == rows(saved, "/a/x") == [1.0, 2.0, 3.0, 4.0]
    assert rows(live, "/b/y") == rows(saved, "/b/y") == [5.0]
