"""The compiled servo loop (twin.servo_loop, twin/_servo_loop.c) against the Python
reference loop of twin.arm.Arm.servo_stepper: the same stretches from the same state give
the same bits (MuJoCo state, drives, channel states, friction levels and grid position,
damage latch), in closed loop, identification mode on PRBS DAC codes, saturation and
both clips, across the static-friction grid; its build checks; its selection."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from identification.prbs import prbs_codes
from twin import servo_loop
from twin.analog_board import AnalogBoard, ServoChannel
from twin.arm import Arm
from twin.labmaster import dac_code_to_volts_lab

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


class _Bench:
    """An arm, a powered board and the live DAC buffers the board reads."""

    def __init__(self, rate_hz: float):
        self.arm = Arm()
        self.board = AnalogBoard(rate_hz)
        self.board.power_on()
        self.refs = [0.0, 0.0, 0.0]
        self.dacs = [0.0, 0.0]

    def stepper(self, compiled: bool):
        return self.arm.servo_stepper(
            self.board.servo_function(self.refs, self.dacs), compiled=compiled
        )

    def bits(self) -> tuple:
        """Everything a stretch writes, as exact bytes and float hex."""
        arm = self.arm
        state = np.empty(mujoco.mj_stateSize(arm.model, _STATE))
        mujoco.mj_getState(arm.model, arm.data, state, _STATE)
        channels = [
            (c.lag_state_v, c.error_v, c.amplified_v, c.armature_v) for c in self.board.channels
        ]
        return (
            state.tobytes(),
            arm.data.ctrl.tobytes(),
            arm.model.actuator_biasprm.tobytes(),
            [float(v).hex() for row in channels for v in row],
            arm.snapshot().static_steps_left,
            arm.damaged,
        )


def _closed_loop_plan(stretches: int):
    """Random references up to the pots' ±10 V, stretches of 1-29 board events at 500 Hz
    starting 0-3 steps off the board's grid."""
    rng = np.random.default_rng(3)
    for _ in range(stretches):
        refs = rng.uniform(-9.5, 9.5, 3).tolist()
        yield refs, None, (int(rng.integers(0, 4)), 2, int(rng.integers(1, 30)))


def _identification_plan(stretches: int):
    """PRBS DAC codes (±1.5 V at the DACs: saturating after G_id), one code per 50 ms
    sample at 1 kHz, the first stretch off the sample grid."""
    codes = prbs_codes(1.0, length=63) * 3 // 2
    for k in range(stretches):
        code = int(codes[k % len(codes)])
        dacs = [dac_code_to_volts_lab(code), dac_code_to_volts_lab(-code // 2)]
        yield None, dacs, ((50 if k else 7), 1, 1)


def _lead_and_wide(b: _Bench) -> None:
    """The body's lag made a lead (the final clip acts), the shoulder's network flat and
    its saturation above the drive's ctrlrange (the drive clamp acts)."""
    b.board.set_lag(0, 0.2, 0.05)
    b.board.set_lag(1, 0.05, 0.05)
    b.board.channel(1).set_saturation(20.0, 20.0)


def _identify(b: _Bench) -> None:
    b.board.set_identification("body", True, dac_channel=0)
    b.board.set_identification("elbow", True, dac_channel=1)


#: name -> (board rate Hz, set-up of a bench, stretch plan, stretches)
SETUPS = {
    "closed loop": (500.0, _lead_and_wide, _closed_loop_plan, 120),
    "identification": (1000.0, _identify, _identification_plan, 80),
}


@pytest.mark.parametrize("name", list(SETUPS))
def test_the_compiled_stretch_is_the_python_reference_bit_for_bit(name):
    rate, setup, plan, stretches = SETUPS[name]
    python, compiled = _Bench(rate), _Bench(rate)
    for b in (python, compiled):
        setup(b)
    runs = (python.stepper(compiled=False), compiled.stepper(compiled=True))
    seen = {"clip": False, "amp": False, "clamp": False, "grid": set(), "levels": set()}
    for k, (refs, dacs, args) in enumerate(plan(stretches)):
        for b, run in zip((python, compiled), runs, strict=True):
            b.refs[:] = refs or b.refs
            b.dacs[:] = dacs or b.dacs
            run(*args)
        assert compiled.bits() == python.bits(), f"stretch {k} {args}"
        chans, arm = python.board.channels, python.arm
        seen["amp"] |= any(abs(c.amplified_v) in (c.sat_pos_v, c.sat_neg_v) for c in chans)
        seen["clip"] |= abs(chans[0].armature_v) in (chans[0].sat_pos_v, chans[0].sat_neg_v)
        seen["clamp"] |= abs(chans[1].armature_v) > abs(arm.armature_voltages()[1])
        seen["grid"].add(arm.snapshot().static_steps_left)
        seen["levels"].update(arm.snapshot().static_levels)
    assert seen["amp"] and len(seen["levels"]) > 3  # a tight spot's flank crossed
    if name == "closed loop":
        assert seen["clip"] and seen["clamp"] and seen["grid"] == set(range(5))
    else:
        assert [c.identification for c in python.board.channels] == [True, False, True]


def test_the_damage_latch_fires_after_steps_and_not_without_them():
    """Tension above a (lowered) threshold latches after a stretch's steps in both loops;
    an evaluation with no step before it checks nothing, and the default never fires."""
    benches = [_Bench(500.0), _Bench(500.0)]
    runs = [benches[0].stepper(compiled=False), benches[1].stepper(compiled=True)]
    for run, b in zip(runs, benches, strict=True):
        run(3, 2, 20)
        assert not b.arm.damaged
        b.arm.damage_threshold_n = -1.0  # a slack string's 0 N is above it
        run(0, 2, 1)
        assert not b.arm.damaged
        run(1, 2, 1)
        assert b.arm.damaged
    assert benches[0].bits() == benches[1].bits()


def test_a_python_exception_in_a_mujoco_callback_is_raised_from_both_loops():
    def control(_m, _d):
        raise ZeroDivisionError("from the control callback")

    for compiled in (False, True):
        run = _Bench(500.0).stepper(compiled=compiled)
        mujoco.set_mjcb_control(control)
        try:
            with pytest.raises(ZeroDivisionError, match="control callback"):
                run(2, 2, 3)
        finally:
            mujoco.set_mjcb_control(None)


def test_the_twin_takes_the_compiled_loop_unless_the_reference_is_asked_for(monkeypatch):
    bench = _Bench(500.0)
    servo = bench.board.servo_function(bench.refs, bench.dacs)
    loop_type = servo_loop.compiled_module().Loop
    assert isinstance(bench.arm.servo_stepper(servo).__self__, loop_type)
    assert not hasattr(bench.arm.servo_stepper(servo, compiled=False), "__self__")
    monkeypatch.setenv(servo_loop.REFERENCE_ENV, "python")
    assert not hasattr(bench.arm.servo_stepper(servo), "__self__")
    monkeypatch.delenv(servo_loop.REFERENCE_ENV)
    with pytest.raises(ValueError, match="servo_function only"):
        bench.arm.servo_stepper(lambda *p: p, compiled=True)
    assert not hasattr(bench.arm.servo_stepper(lambda *p: p), "__self__")


def test_a_channel_the_loop_does_not_model_runs_on_python():
    class Tuned(ServoChannel):
        __slots__ = ()

    board = AnalogBoard()
    assert board.servo_function([0.0] * 3, [0.0] * 2).compiled_inputs is not None
    c = board.channels[2]
    board.channels[2] = Tuned(c.gain, c.sat_pos_v, c.sat_neg_v, c.lag_zero_s, c.lag_pole_s)
    assert board.servo_function([0.0] * 3, [0.0] * 2).compiled_inputs is None


def test_a_twin_runs_the_same_bits_on_either_loop(monkeypatch):
    """The bench's full-twin scenario (servo steps through the host, a wrist move, 1 s),
    once on the Python reference (``TASROBOT_SERVO=python``) and once compiled."""
    from twin.labmaster import CODES_PER_VOLT
    from twin.system import Twin

    def run() -> tuple:
        twin = Twin()
        twin.host.stport()
        code = round(2.0 * CODES_PER_VOLT)
        p, r = twin.unit.digital.counters
        twin.host.positn([code, -code, code])
        twin.host.wrist([p + 40, r + 40])
        twin.advance(1.0)
        snap = twin.arm.snapshot()
        chans = [(c.lag_state_v, c.armature_v) for c in twin.analog.channels]
        return snap.state.tobytes(), snap.static_levels, [float(v).hex() for c in chans for v in c]

    monkeypatch.setenv(servo_loop.REFERENCE_ENV, "python")
    reference = run()
    monkeypatch.delenv(servo_loop.REFERENCE_ENV)
    assert run() == reference
