"""The Lab Master's timer served in the compiled stretch (twin.sweep_loop, Loop.sweep)
against the Python reference (``TASROBOT_SWEEP=python``): the same host programs from
the same twin give the same bits (MuJoCo state, drives, friction levels, channel states,
A/D buffer, DAC codes and volts, counters), on closed-loop and identification sweeps and
the edge cases (a sweep ending mid-stretch, INTROFF/INTRON, ADSWAB abort, both sweeps on
one clock, a channel with a Python source, the gripper pot and an unconnected channel, the
board switched off); which path serves is checked both ways."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from identification.prbs import prbs_codes
from twin import sweep_loop
from twin.labmaster import LabMaster
from twin.system import Twin

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def _bits(twin: Twin) -> tuple:
    """Everything the timer's and the board's events write, exactly."""
    arm, lab = twin.arm, twin.labmaster
    state = np.empty(mujoco.mj_stateSize(arm.model, _STATE))
    mujoco.mj_getState(arm.model, arm.data, state, _STATE)
    channels = [
        (c.lag_state_v, c.error_v, c.amplified_v, c.armature_v) for c in twin.analog.channels
    ]
    sweeps = [
        None if sw is None else {k: v for k, v in vars(sw).items() if k != "codes"}
        for sw in (lab.ad_sweep, lab.da_sweep)
    ]
    return (
        state.tobytes(),
        arm.data.ctrl.tobytes(),
        arm.model.actuator_biasprm.tobytes(),
        [float(v).hex() for row in channels for v in row],
        sweeps,
        list(lab.dac_codes),
        [float(v).hex() for v in lab.dac_volts],
        (twin._n, float(twin.time).hex(), twin._board.next_step, twin._timer.next_step),
        (arm.snapshot().static_steps_left, arm.damaged),
    )


class _Counted:
    """Counts the Lab Master's Python timer events (the reference path's)."""

    def __init__(self, monkeypatch):
        self.calls = 0
        fire = LabMaster.timer_event

        def counted(lab, t):
            self.calls += 1
            fire(lab, t)

        monkeypatch.setattr(LabMaster, "timer_event", counted)


def _both(monkeypatch, program) -> tuple[tuple, int, tuple, int]:
    """``program(twin)`` on two fresh twins, compiled then the reference: their bits and
    how many timer events Python served."""
    out = []
    for env in ("", "python"):
        monkeypatch.setenv(sweep_loop.REFERENCE_ENV, env)
        counted = _Counted(monkeypatch)
        twin = Twin()
        program(twin)
        out += [_bits(twin), counted.calls]
    return tuple(out)


def _closed_loop(channels, *, waits=(0.02, 0.0137, 0.005), n=240, interval=2):
    """A step test's sweep: the pots sampled while the joints step (POSITN)."""

    def program(twin):
        host = twin.host
        host.stport()
        host.positn([0, 0, 0])
        host.wait(0.1)
        host.sttimeb(1000)
        host.intron()
        host.adswst(channels, interval, n, wait=False)
        host.positn([600, -500, 700])
        for k in range(90):
            host.wait(waits[k % len(waits)])
            host.adswab(0)

    return program


@pytest.mark.parametrize(
    "channels",
    [[8], [6, 7, 8], [7, 5, 9]],  # the elbow; the three DC pots; shoulder, gripper, unconnected
)
def test_pot_sweeps_are_the_reference_bit_for_bit_and_compiled(monkeypatch, channels):
    compiled, c_calls, reference, r_calls = _both(monkeypatch, _closed_loop(channels))
    assert compiled == reference
    assert len(reference[4][0]["buffer"]) == 240  # the sweep ended inside an advance
    assert c_calls == 0 and r_calls == 240


def test_a_python_source_keeps_the_timer_in_python(monkeypatch):
    """The teach arm's pot (a Python source) and a source set by hand: Python serves."""

    def with_teach_pot(twin):
        _closed_loop([8, 0], n=60)(twin)

    compiled, c_calls, reference, r_calls = _both(monkeypatch, with_teach_pot)
    assert compiled == reference and c_calls == r_calls == 60

    def replaced(twin):
        twin.labmaster.set_source(8, twin.labmaster.source(8))  # the same source: C
        twin.labmaster.set_source(7, lambda: 1.25)
        _closed_loop([8, 7], n=60)(twin)

    compiled, c_calls, reference, r_calls = _both(monkeypatch, replaced)
    assert compiled == reference and c_calls == r_calls == 60
    assert reference[4][0]["buffer"][1::2] == [256] * 30


def _identification(*, ad_interval=1, da_interval=1, cyclic=False, edits=None):
    """SYSID2's sweeps: PRBS codes on DAC 0 into the elbow's identification path, its pot
    sampled, both on the 5 ms clock; ``edits(host, k)`` acts between polls."""

    def program(twin):
        host = twin.host
        host.stport()
        host.positn([0, 0, 0])
        host.wait(0.05)
        twin.analog.set_identification("elbow", True, dac_channel=0)
        host.introff()
        host.sttimeb(5000)
        codes = [int(c) for c in prbs_codes(2.0, 63, 0)[:40]]
        host.daswst(0, da_interval, codes, cyclic=cyclic)
        host.adswst([8, 999], ad_interval, 70, wait=False)
        host.intron()
        for k in range(70):
            host.wait(0.005 * ad_interval)
            host.adswab(0)
            if edits is not None:
                edits(host, k)

    return program


def _pause_and_abort(host, k):
    if k == 20:
        host.introff()
        host.wait(0.0123)
    elif k == 21:
        host.intron()
    elif k == 50:
        host.adswab(1)


@pytest.mark.parametrize(
    "options",
    [
        {},  # both sweeps on one clock; the D/A sweep ends first
        {"ad_interval": 2, "da_interval": 3, "cyclic": True},
        {"edits": _pause_and_abort},  # INTROFF/INTRON mid-run, then ADSWAB(1)
    ],
)
def test_identification_sweeps_are_the_reference_bit_for_bit(monkeypatch, options):
    compiled, c_calls, reference, r_calls = _both(monkeypatch, _identification(**options))
    assert compiled == reference
    assert c_calls == 0 and r_calls > 40
    assert compiled[5][0] != 0 or compiled[6][0] != "0x0.0p+0"  # the DAC was driven


def test_with_the_board_off_python_serves_the_same(monkeypatch):
    def program(twin):
        twin.host.stport()
        twin.power_off()
        _closed_loop([8, 6], n=50)(twin)
        twin.power_on()
        twin.host.wait(0.05)

    compiled, c_calls, reference, r_calls = _both(monkeypatch, program)
    assert compiled == reference and c_calls == r_calls == 50


def test_the_compiled_sweep_refuses_a_bad_plan():
    twin = Twin()
    loop = twin._sweeps._loop
    lab = twin.labmaster
    with pytest.raises(TypeError, match="ten"):
        loop.sweep(0, 10, 2, 2, None, None, lab.dac_codes, lab.dac_volts, (0.0,))
    plan = sweep_loop.SweepPlan(0.0, 0.001, 0.0, 0.001, 204.8, 0, 0.0, 1.0, b"\x07", None)
    with pytest.raises(ValueError, match="kinds"):
        loop.sweep(0, 10, 2, 2, None, None, lab.dac_codes, lab.dac_volts, plan)
    with pytest.raises(ValueError, match="board's next step"):
        loop.sweep(5, 10, 2, 2, None, None, lab.dac_codes, lab.dac_volts, plan)


def test_a_board_on_the_python_loop_keeps_the_timer_in_python(monkeypatch):
    program = _closed_loop([8, 6], n=50)
    compiled, c_calls, _, _ = _both(monkeypatch, program)
    monkeypatch.setenv("TASROBOT_SERVO", "python")
    on_python, p_calls, _, _ = _both(monkeypatch, program)
    assert on_python == compiled and c_calls == 0 and p_calls == 50


def test_a_source_set_mid_sweep_hands_the_timer_to_python(monkeypatch):
    """`LabMaster.set_source` makes the plan again: before it the C serves, after it
    Python does, the same bits as the reference throughout."""

    def program(twin):
        _closed_loop([7], n=2000)(twin)  # 90 polls, about 580 samples, in C
        twin.labmaster.set_source(7, lambda: -2.5)
        for _ in range(5):
            twin.host.wait(0.01)

    compiled, c_calls, reference, r_calls = _both(monkeypatch, program)
    buffer = reference[4][0]["buffer"]
    assert compiled == reference and r_calls == len(buffer) > 500
    assert 20 <= c_calls <= 30 and buffer[-c_calls:] == [-512] * c_calls != buffer[-c_calls - 1 :]


def test_a_long_wait_and_a_waiting_sweep_are_the_reference(monkeypatch):
    """One advance over more codes than a pass holds (the C writes them out and goes on),
    and ADSWST's own wait (MODE 1), one acting clock per advance."""

    def program(twin):
        host = twin.host
        host.stport()
        host.sttimeb(1000)
        host.intron()
        host.adswst([6, 8], 1, 1400, wait=False)
        host.positn([300, 0, -400])
        host.wait(1.5)
        assert host.adswab(0) == 1400
        host.adswst([7, 8, 9], 2, 30)

    compiled, c_calls, reference, r_calls = _both(monkeypatch, program)
    assert compiled == reference and c_calls == 0 and r_calls == 1430


def test_a_conversion_the_c_cannot_make_is_left_to_python():
    """A pot voltage that is not finite (Python's floor raises on it): the C stops before
    that event, takes no code and says so (`CompiledSweeps.serve` then leaves the timer
    to Python); with a finite pot the same call takes the code."""
    twin = Twin()
    host, lab = twin.host, twin.labmaster
    host.sttimeb(1000)
    host.intron()
    host.adswst([8], 1, 10, wait=False)
    n, nb, ts = twin._n, twin._board.next_step, twin._timer.next_step
    twin.arm.data.qpos[twin.arm.qpos_index("elbow")] = np.nan
    plan = twin._sweeps.plan()
    args = (lab.ad_sweep, lab.da_sweep, lab.dac_codes, lab.dac_volts, plan)
    reached, _, python = twin._sweeps._loop.sweep(ts, ts + 1, max(nb, ts), 2, *args)
    assert (reached, python, lab.ad_sweep.buffer) == (ts, True, [])
    assert ts == n + 1 and twin._sweeps.plan() is not None  # the same plan serves a finite pot
    twin.arm.data.qpos[twin.arm.qpos_index("elbow")] = 0.0
    reached, _, python = twin._sweeps._loop.sweep(ts, ts + 1, max(nb, ts), 2, *args)
    assert (reached, python, len(lab.ad_sweep.buffer)) == (ts, False, 1)
