"""Tests of tasrobot.bench.interactive: the figures are the wall times of the real calls
(how fast they are is ``make bench``'s to judge, against the targets)."""

from types import SimpleNamespace

import pytest

import tasrobot.bench.interactive as bench


def _clock(monkeypatch, step_s: float) -> SimpleNamespace:
    """A perf_counter that moves ``step_s`` per reading."""
    clock = SimpleNamespace(now=0.0, readings=0)

    def perf_counter():
        clock.readings += 1
        clock.now += step_s
        return clock.now

    monkeypatch.setattr(bench, "time", SimpleNamespace(perf_counter=perf_counter))
    return clock


def test_slider_step_ms_is_the_best_of_the_timed_loop_model_steps(monkeypatch):
    from controllers.compensation import loop_sim

    calls = []
    real = loop_sim.simulate_step

    def counted(joint, volts, **kw):
        calls.append((joint.name, volts, kw["duration_s"]))
        return real(joint, volts, duration_s=0.5)  # the same call, shorter

    monkeypatch.setattr(loop_sim, "simulate_step", counted)
    clock = _clock(monkeypatch, 0.002)
    assert bench.slider_step_ms(repeats=3) == pytest.approx(2.0, abs=1e-9)
    assert calls == [("elbow", 5.0, 8.0)] * 4  # a warm-up, then three timed
    assert clock.readings == 6
    with pytest.raises(ValueError, match="repeats"):
        bench.slider_step_ms(repeats=0)


def test_refused_connect_s_times_the_real_refusal():
    seconds = bench.refused_connect_s()
    assert seconds > 0.0


def test_refused_connect_s_is_an_error_when_the_run_is_not_refused(monkeypatch):
    import tasrobot.cli

    monkeypatch.setattr(tasrobot.cli, "main", lambda argv: 0)
    with pytest.raises(RuntimeError, match="exited 0"):
        bench.refused_connect_s()


def test_bench_interactive_reports_both_figures(monkeypatch):
    monkeypatch.setattr(bench, "slider_step_ms", lambda: 12.0)
    monkeypatch.setattr(bench, "refused_connect_s", lambda: 0.5)
    assert bench.bench_interactive() == {"slider_step_ms": 12.0, "live_refused_connect_s": 0.5}
