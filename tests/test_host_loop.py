"""The compiled host loops (twin.host_loop, twin/_host_loop.c) against the Python loops they
replace: GO's stream_segment and the ADIN waits of GCLOSE/GOPEN, bit for bit (==)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from controllers.trajectory.compiler import smooth_sets, trim_sets
from controllers.trajectory.programs import (
    Console,
    go,
    gripper_close,
    gripper_open_to,
    stream_segment,
)
from tasrobot.bench.trajectory import BENCH_SETS
from twin import host_loop
from twin.compiled import environment_selects
from twin.host import HazardWarning, Host
from twin.system import Twin


def _state(twin: Twin) -> dict:
    """Everything a host loop can leave behind, as bytes and numbers to compare with ==."""
    arm, board, ppi = twin.arm, twin.interface, twin.labmaster.ppi
    out = {
        "t": twin.time,
        "wake": twin.wake_time,
        "physics_t": twin.physics_time,
        "registers": list(board.registers),
        "dac_volts": list(board.dac_volts),
        "loads": board.loads,
        "word": (board.word, ppi.output_word(), ppi._b, ppi._c, ppi._last_word),
        "hazards": [h.to_dict() for h in twin.host.hazards],
        "damaged": arm.damaged,
    }
    for name in ("qpos", "qvel", "act", "ctrl", "sensordata"):
        out[name] = getattr(arm.data, name).tobytes()
    if twin.trace is not None:
        out["trace"] = {k: v.tobytes() for k, v in twin.trace.as_dict().items()}
    return out


def _both(monkeypatch, run) -> tuple:
    """``run()`` with the compiled loops, then with TASROBOT_GO=python: both results."""
    compiled = run()
    monkeypatch.setenv(host_loop.REFERENCE_ENV, "python")
    reference = run()
    monkeypatch.delenv(host_loop.REFERENCE_ENV)
    return compiled, reference


def _bench_job():
    sets, rep = trim_sets(BENCH_SETS)
    return smooth_sets(sets, cyclic=rep.cyclic, source="BENCH")[0]


def test_a_traced_replay_is_the_python_loops_bit_for_bit(monkeypatch):
    """GO's whole replay of the bench job (gripper opened and closed, a trace at 100 Hz):
    the same log, command count, trace, physics state, registers and clock."""
    job = _bench_job()

    def run():
        twin = Twin()
        door = twin.host.compiled_loops()
        assert (door is None) == environment_selects(host_loop.REFERENCE_ENV, "python")
        twin.start_trace(100.0)
        result = go(twin.host, job, Console(), cycles=1, dwell_s=0.0)
        return result.log, result.n_commands, result.sim_s, _state(twin)

    compiled, reference = _both(monkeypatch, run)
    assert compiled == reference
    assert compiled[1] > 5000 and len(compiled[0].gripper) >= 2


def _segment_twin() -> Twin:
    twin = Twin()
    twin.host.stport()
    twin.host.timst(0)
    return twin


def test_codes_out_of_range_take_the_python_routine_with_its_hazard(monkeypatch):
    """A segment running into 2048.. (POSITN's wrap hazard) and below -2048 (refused):
    the same warning and hazard record, the same error at the same command set."""
    polys = [[0.0, 1.0, 2040.0], [0.0, 0.0, -100.0], [0.0, -0.5, 0.0]]  # t in ms

    def run():
        twin = _segment_twin()
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            n, stopped = stream_segment(twin.host, polys, 20.0)
        return n, stopped, [str(w.message) for w in seen], _state(twin)

    compiled, reference = _both(monkeypatch, run)
    assert compiled == reference and compiled[1] is False
    assert compiled[3]["hazards"][0]["kind"] == "positn_wrap"

    def refused():
        twin = _segment_twin()
        with pytest.raises(ValueError) as error:
            stream_segment(twin.host, [[0.0, -300.0, 0.0], [0.0], [0.0]], 50.0)
        return str(error.value), _state(twin)

    compiled, reference = _both(monkeypatch, refused)
    assert compiled == reference and "cmdp[0]" in compiled[0]


@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_a_value_nint_cannot_round_is_the_python_loops_error(monkeypatch, value):
    def run():
        twin = _segment_twin()
        with pytest.raises((ValueError, OverflowError)) as error:
            stream_segment(twin.host, [[1.0], [value], [0.0]], 30.0)
        return type(error.value), str(error.value), _state(twin)

    compiled, reference = _both(monkeypatch, run)
    assert compiled == reference


def test_esc_a_timer_never_started_and_a_negative_cost_as_the_python_loops(monkeypatch):
    """ESC pressed by a lab process mid-segment stops both at the same command set; TIMRR
    of a timer never started and a cost made negative by a lab process are refused."""

    class Press:
        def __init__(self, twin, at_s, act):
            self.at_s, self.act_on = at_s, act
            self.twin = twin

        def next_time(self, t):
            return self.at_s if t < self.at_s else math.inf

        def act(self, t):
            self.act_on(self.twin)

    def segment(act, at_s=0.12):
        twin = _segment_twin()
        twin.add_lab_process(Press(twin, twin.time + at_s, act))
        try:
            result = stream_segment(twin.host, [[1e-3, 2.0, 0.0], [-1.0, 0.0], [5.0]], 400.0)
        except ValueError as error:
            result = str(error)
        return result, _state(twin)

    def negative(twin):
        twin.host.costs.call_s = -1e-6

    for act in (Twin.press_esc, negative, Twin.power_off):
        compiled, reference = _both(monkeypatch, lambda act=act: segment(act))
        assert compiled == reference, act
    assert segment(Twin.press_esc)[0][1] is True
    assert "call_s" in segment(negative)[0] or "seconds" in segment(negative)[0]

    def not_started():
        twin = Twin()
        with pytest.raises(ValueError) as error:
            stream_segment(twin.host, [[1.0], [1.0], [1.0]], 10.0)
        return str(error.value), _state(twin)

    compiled, reference = _both(monkeypatch, not_started)
    assert compiled == reference and "never started" in compiled[0]


def test_the_gripper_waits_are_the_python_loops_and_time_out_as_they_do(monkeypatch):
    """GOPEN to a pot code, then GCLOSE; a GOPEN that cannot reach its code in time."""

    def run():
        twin = Twin()
        opened = gripper_open_to(twin.host, 400)
        closed = gripper_close(twin.host)
        with pytest.raises(RuntimeError, match="did not open") as error:
            gripper_open_to(twin.host, 2000, timeout_s=0.05, stall_s=10.0)
        return opened, closed, str(error.value), _state(twin)

    compiled, reference = _both(monkeypatch, run)
    assert compiled == reference and compiled[0][1] >= 400


def test_a_host_that_replaces_a_routine_runs_the_python_loops(monkeypatch):
    twin = Twin()
    door_type = host_loop.compiled_module().Door
    assert isinstance(twin.host.compiled_loops(), door_type)
    sent = []
    twin.host.positn = lambda cmd: sent.append(list(cmd)) or Host.positn(twin.host, cmd)
    assert twin.host.compiled_loops() is None
    twin.host.timst(0)
    stream_segment(twin.host, [[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]], 5.0)
    assert sent[-1] == [5, 10, 15] and len(sent) > 5
    del twin.host.positn
    monkeypatch.setenv(host_loop.REFERENCE_ENV, "python")
    assert twin.host.compiled_loops() is None


def test_advance_from_refuses_a_clock_outside_the_stretch_without_a_step():
    twin = Twin()
    t, wake = twin.time, twin.wake_time
    for bad in (t - 1e-6, wake, float(np.float32(t)) if t != float(np.float32(t)) else -1.0):
        with pytest.raises(ValueError, match="t_host must be"):
            twin.advance_from(bad, 0.0)
    assert twin.advance_from(t + 1e-6, 0.0)[:3] == (t + 1e-6, wake, 0)
    with pytest.raises(ValueError, match="n must be"):
        twin.advance_from(t + 2e-6, 0.0, -1)
    assert twin.lease()[:3] == (t + 1e-6, wake, 0)


def test_positn_wrap_warns_once_per_joint_on_both_paths(monkeypatch):
    def run():
        twin = _segment_twin()
        with pytest.warns(HazardWarning):
            stream_segment(twin.host, [[0.0, 10.0, 2000.0], [0.0], [0.0]], 30.0)
        return _state(twin)["hazards"]

    compiled, reference = _both(monkeypatch, run)
    assert compiled == reference and compiled[0]["count"] > 1


def test_an_error_in_a_lent_step_leaves_the_twin_as_the_python_loop_does(monkeypatch):
    """A step that raises in the middle of a segment (a lent ``Arm.step``): the same error,
    and the same clock, physics step, registers and physics state afterwards; the twin
    then advances on as the Python loop's does."""

    def run():
        twin = _segment_twin()
        real, calls = twin.arm.step, []

        def failing(n=1):
            calls.append(n)
            if len(calls) == 40:
                raise RuntimeError("a step failed")
            real(n)

        twin.arm.step = failing
        with pytest.raises(RuntimeError, match="a step failed"):
            stream_segment(twin.host, [[1e-3, 2.0, 0.0], [-1.0, 0.0], [5.0]], 400.0)
        after = (_state(twin), twin._n)
        twin.advance(0.0123)
        return after, _state(twin), twin._n

    compiled, reference = _both(monkeypatch, run)
    assert compiled == reference
