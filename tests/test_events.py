"""The scheduler's event sources (twin/events.py): one protocol, each source's timetable."""

import math

import pytest

from twin.events import (
    NEVER,
    EventSource,
    LabMasterTimer,
    LabProcesses,
    ServoBoard,
    StepClock,
    TraceSampler,
    WristClock,
)
from twin.system import Twin


def test_every_source_of_a_twin_satisfies_the_protocol():
    """The five sources, in serving order, each an EventSource whose next_step is the
    first physics step at or after its next_event_time."""
    tw = Twin()
    tw.host.stport()
    tw.host.wrist([130, 190])  # the wrist clock has an edge to serve
    tw.start_trace(100.0)
    kinds = [type(s) for s in tw.event_sources]
    assert kinds == [LabProcesses, WristClock, LabMasterTimer, ServoBoard, TraceSampler]
    for source in tw.event_sources:
        assert isinstance(source, EventSource)
        assert isinstance(source.next_step, int) and isinstance(source.reschedules_others, bool)
        t = source.next_event_time()
        expected = NEVER if t == math.inf else math.ceil((t - 0.0) / tw.dt - 1e-6)
        assert source.next_step == expected, type(source).__name__
    assert [s.reschedules_others for s in tw.event_sources] == [True, True, True, False, False]
    assert not isinstance(object(), EventSource)


def test_step_clock_rounds_up_to_the_next_step():
    clock = StepClock(0.25, 0.001)
    assert clock.step_of(math.inf) == NEVER
    assert clock.step_of(0.25) == 0 and clock.time_of(0) == 0.25
    assert clock.step_of(0.2505) == 1  # between steps: served at the next one
    assert clock.step_of(0.252) == 2
    assert clock.step_of(0.252 - 1e-10) == 2  # a rounding error does not skip a step
    assert clock.time_of(3) == 0.25 + 3 * 0.001


def test_lab_processes_act_once_a_step_on_their_timetable():
    clock = StepClock(0.0, 0.001)
    procs = LabProcesses(clock)
    assert procs.next_step == NEVER and procs.next_event_time() == math.inf

    class Every:
        def __init__(self, period):
            self.period, self.acts = period, []

        def next_time(self, t):
            return t + self.period

        def act(self, t):
            self.acts.append(t)

    fast, slow = Every(0.0001), Every(0.0035)  # fast wants to act more than once a step
    procs.add(fast, 0.0)
    procs.add(slow, 0.0)
    assert procs.next_step == 1 and procs.next_event_time() == 0.001
    for n in range(1, 9):
        if procs.next_step <= n:
            procs.fire(n)
    assert fast.acts == [clock.time_of(n) for n in range(1, 9)]
    assert slow.acts == [clock.time_of(4), clock.time_of(8)]  # 3.5 ms, then 4 + 3.5 = 7.5 ms
    procs.remove(fast)
    procs.remove(fast)  # a no-op
    assert procs.next_step == 12
    with pytest.raises(ValueError, match="next_time"):
        procs.add(object(), 0.0)


def test_trace_sampler_rows_every_period_and_stops():
    from twin.trace import Trace

    clock = StepClock(0.0, 0.002)
    values = iter(range(100))
    sampler = TraceSampler(clock, lambda: [float(next(values))])
    trace = Trace(["x"], 4)
    sampler.start(trace, 3, 5)
    assert sampler.next_event_time() == clock.time_of(5)
    for n in range(5, 15):
        if sampler.next_step <= n:
            sampler.fire(n)
    assert list(trace.times) == [clock.time_of(n) for n in (5, 8, 11, 14)]
    assert list(trace.column("x")) == [0.0, 1.0, 2.0, 3.0]
    sampler.stop()
    assert sampler.next_step == NEVER and sampler.next_event_time() == math.inf


def test_the_board_stretch_is_the_board_fired_event_by_event():
    """ServoBoard.serve_stretch against stepping to each event and firing it, bit for bit."""
    import numpy as np

    a, b = Twin(), Twin()
    for tw in (a, b):
        tw.host.stport()
        tw.host.positn([600, -400, 300])
    n = a._n  # both at the same step (read only)
    board_a, board_b = a.event_sources[3], b.event_sources[3]
    last = board_a.serve_stretch(n, n + 400)
    m = n
    while board_b.next_step < n + 400:
        nb = board_b.next_step
        if nb > m:
            b.arm.step(nb - m)
            m = nb
        board_b.fire(m)
    assert last == m and board_a.next_step == board_b.next_step
    assert np.array_equal(a.arm.snapshot().state, b.arm.snapshot().state)
    assert a.arm.armature_voltages() == b.arm.armature_voltages()
