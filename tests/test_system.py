"""The whole twin through Twin.host (thesis ch. 2-3, §2.2b, §7.2a ALIGN, GOPEN/GCLOSE)."""

import math

import numpy as np
import pytest

from twin.system import Twin

STEP = math.radians(0.6)


def _actuator(t, name):
    import mujoco

    act = mujoco.mj_name2id(t.arm.model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
    return int(t.arm.model.actuator_ctrladr[act])


def _shaft_codes(t):
    """Pitch/roll in steps from the stepper shafts' positions (Table 3.2d(iii)-1)."""
    a = t.arm.data.ctrl[_actuator(t, "stepper_a")]
    b = t.arm.data.ctrl[_actuator(t, "stepper_b")]
    pitch, roll = (a + b) / 2, (a - b) / 2
    return (
        (pitch - t.wrist_code0_rad[0]) / STEP,
        (roll - t.wrist_code0_rad[1]) / STEP,
    )


@pytest.mark.parametrize(("n_pitch", "m_roll"), [(12, 8), (-6, 15), (9, -9)])
def test_wrist_command_takes_n_plus_m_clock_periods_pitch_first(n_pitch, m_roll):
    t = Twin()
    h = t.host
    h.stport()
    p0, r0 = t.digital.counters
    f = t.digital.frequency_hz
    pitch_log, roll_log = [], []
    t0 = h.now
    h.wrist([p0 + n_pitch, r0 + m_roll])
    while not t.digital.idle:
        h.wait(0.005)
        pitch_log.append(t.digital.counters[0])
        roll_log.append(t.digital.counters[1])
        sp, sr = _shaft_codes(t)
        assert (sp, sr) == pytest.approx(tuple(t.digital.counters), abs=1e-9)
    elapsed = h.now - t0
    total = abs(n_pitch) + abs(m_roll)
    assert elapsed * f == pytest.approx(total, abs=1.0 + 0.005 * f)
    # pitch first: roll does not move until pitch has arrived
    first_roll_move = next(i for i, r in enumerate(roll_log) if r != r0)
    assert pitch_log[first_roll_move] == p0 + n_pitch
    assert t.digital.counters == [p0 + n_pitch, r0 + m_roll]
    h.wait(0.4)
    angles = t.arm.joint_angles()
    expected = t.wrist_angles_of(*t.digital.counters)
    assert angles[3] == pytest.approx(expected[0], abs=math.radians(0.1))
    assert angles[4] == pytest.approx(expected[1], abs=math.radians(0.1))


def test_align_procedure_makes_codes_100_150_the_reference_pose():
    t = Twin()
    h = t.host
    t.power_off()
    t.arm.reset("wrist_reference")  # the operator brings the wrist to its reference
    t.set_align_switch(True)
    t.power_on()
    h.stport()
    assert h.distat(7) == 1
    h.digout(100, 3)
    h.digout(150, 1)
    t.set_align_switch(False)
    assert t.digital.counters == [100, 150]
    ref = t.arm.keyframe_angles("wrist_reference")
    assert t.wrist_angles_of(100, 150) == pytest.approx((ref[3], ref[4]), abs=1e-12)
    assert _shaft_codes(t) == pytest.approx((100, 150), abs=1e-9)
    h.wrist([110, 140])
    h.wait(1.5)
    angles = t.arm.joint_angles()
    assert angles[3] == pytest.approx(ref[3] + 10 * STEP, abs=math.radians(0.1))
    assert angles[4] == pytest.approx(ref[4] - 10 * STEP, abs=math.radians(0.1))


def test_power_cycle_without_align_leaves_wrist_not_absolute():
    t = Twin(seed=11)
    t.power_off()
    t.power_on()
    counters = list(t.digital.counters)
    assert counters != [121, 225] and all(0 <= c < 4096 for c in counters)
    assert t.interface.registers == [0] * 6  # registers cleared at power-up
    t.power_off()
    t.host.positn([1000, 1000, 1000])
    assert t.interface.registers == [0] * 6  # nothing latches without power


def _gopen(h, igpot):
    while True:  # GOPEN listing
        h.digout(1, 5)
        if igpot <= h.adin(5):
            break
    h.digout(0, 5)


def _gclose(h):
    while True:  # GCLOSE listing
        h.digout(2, 5)
        if h.adin(5) <= 0:
            break
    h.digout(0, 5)


def test_gripper_opens_to_pot_target_and_closes_to_zero():
    t = Twin()
    h = t.host
    h.stport()
    h.wait(0.2)
    closed_opening = t.arm.jaw_opening
    # teaching (LEARN): the operator holds GRIP until the jaws are well open; the pot is read
    h.digout(1, 5)
    while t.arm.jaw_opening < closed_opening + math.radians(15):
        h.wait(0.002)
    h.digout(0, 5)
    h.wait(0.3)
    igpot = h.adin(5)
    taught_opening = t.arm.jaw_opening
    _gclose(h)
    h.wait(0.3)
    assert h.adin(5) <= 0
    assert t.arm.jaw_opening == pytest.approx(closed_opening, abs=math.radians(0.5))
    # replay (GO): GOPEN to the taught pot value reproduces the opening
    _gopen(h, igpot)
    h.wait(0.3)
    assert h.adin(5) == pytest.approx(igpot, abs=8)
    assert t.arm.jaw_opening == pytest.approx(taught_opening, abs=math.radians(1.5))
    assert t.interface.registers[5] == 0 and t.arm.data.ctrl[_actuator(t, "gripper")] == 0.0
    _gclose(h)
    h.wait(0.3)
    assert h.adin(5) <= 0
    assert t.arm.jaw_opening == pytest.approx(closed_opening, abs=math.radians(0.5))
    assert not t.arm.damaged


def test_power_off_removes_all_drive():
    t = Twin()
    h = t.host
    h.stport()
    h.positn([1000, 0, 0])
    h.wait(0.2)
    assert abs(t.analog.channels[0].armature_v) > 1.0
    t.power_off()
    h.wait(0.05)
    names = ("body", "shoulder", "elbow", "gripper")
    assert [t.arm.data.ctrl[_actuator(t, n)] for n in names] == [0.0] * 4


def test_loop_unaffected_by_the_board_rate():
    # the analog board runs every k physics steps; k = 1 (1 kHz) and k = 2 (500 Hz) agree
    results = []
    for rate in (1000.0, 500.0):
        t = Twin(analog_rate_hz=rate)
        h = t.host
        h.stport()
        t.start_trace(200.0)
        h.positn([0, 0, 1024])
        h.wait(2.0)  # the rise and the first overshoot (later stick-slip is chaotic)
        pot = t.trace.column("elbow/pot_v")
        results.append(pot)
    assert t.board_steps == 2
    assert np.max(np.abs(results[0] - results[1])) < 0.05  # volts, of a 5 V step


def test_trace_records_the_named_signals():
    t = Twin()
    h = t.host
    h.stport()
    tr = t.start_trace(100.0)
    h.positn([500, 0, 0])
    h.wrist([125, 225])
    h.wait(1.0)
    t.stop_trace()
    n = len(tr)
    assert n == pytest.approx(100, abs=2)
    assert tr.column("register[0]")[-1] == 500
    assert tr.column("body/reference_v")[-1] == pytest.approx(500 / 204.8, abs=1e-9)
    assert tr.column("wrist/pitch_counter")[-1] == 125
    assert tr.column("qpos[0]")[-1] == pytest.approx(t.arm.data.qpos[0], abs=0.05)
    assert np.all(np.diff(tr.times) == pytest.approx(0.01, abs=1e-9))
    h.wait(0.5)
    assert len(tr) == n  # stopped


def test_advance_rejects_bad_input_and_time_is_exact():
    t = Twin()
    with pytest.raises(ValueError, match="seconds"):
        t.advance(-1.0)
    t0 = t.time
    for _ in range(1000):
        t.advance(123e-6)
    assert t.time - t0 == pytest.approx(0.123, abs=1e-12)
    assert t.time - t.physics_time < t.dt + 1e-12
    with pytest.raises(ValueError, match="rate_hz"):
        t.set_analog_rate(5.0)


def test_lab_processes_are_served_on_their_timetable():
    import math

    from twin.system import Twin

    tw = Twin()

    class Clock:
        def __init__(self):
            self.acts = []

        def next_time(self, t):
            return math.inf if len(self.acts) >= 5 else t + 0.0105

        def act(self, t):
            self.acts.append(t)

    clock = Clock()
    t0 = tw.time
    tw.add_lab_process(clock)
    tw.advance(1.0)
    assert len(clock.acts) == 5
    gaps = [b - a for a, b in zip([t0, *clock.acts], clock.acts, strict=False)]
    # each act comes at the first physics step at or after its instant
    for gap in gaps:
        assert 0.0105 - 1e-9 <= gap <= 0.0105 + tw.dt + 1e-9
    tw.remove_lab_process(clock)
    clock.acts.clear()
    tw.advance(0.5)
    assert clock.acts == []
    with pytest.raises(ValueError, match="next_time"):
        tw.add_lab_process(object())


@pytest.mark.parametrize("rate_hz", [250.0, 500.0, 1000.0])
def test_advancing_in_pieces_is_advancing_at_once(rate_hz):
    """The scheduler's board stretches reach up to an advance's own target step: a twin
    advanced in pieces (some ending exactly on a board event, some inside a step, during a
    wrist move and a servo step) ends bit for bit where one advance of the same total
    takes it, with the board events served on the same steps."""
    rng = np.random.default_rng(int(rate_hz))
    a, b = Twin(analog_rate_hz=rate_hz), Twin(analog_rate_hz=rate_hz)
    for tw in (a, b):
        tw.host.stport()
        tw.host.positn([400, -300, 500])
        tw.host.wrist([130, 190])
    dt = a.dt
    for _ in range(600):
        a.advance(float(rng.choice([dt, 2 * dt, 0.3 * dt, 0.57e-3, 3.5 * dt])))
    b.advance(a.time - b.time)  # to the same host time in one call
    assert a.time == pytest.approx(b.time, abs=1e-12) and a.physics_time == b.physics_time
    assert np.array_equal(a.arm.snapshot().state, b.arm.snapshot().state)
    assert a.arm.armature_voltages() == b.arm.armature_voltages()
    assert a.digital.counters == b.digital.counters and a.digital.steps_taken > 0


class _GeneralTwin(Twin):
    """A twin scheduled by the hand-coded scheduler the event-source loop replaced, with
    only its general pass (no board stretch): at each pass step to the first due event,
    then serve lab processes, the wrist clock, the Lab Master timer, the board and the
    trace, each if it was due when the pass began; stop at the target once nothing served
    can have made an event due. Every source's firing is logged as (step, kind)."""

    def __init__(self, *args, **kwargs):
        self.fired = []
        super().__init__(*args, **kwargs)
        for source in self.event_sources:
            fire, kind = source.fire, type(source).__name__

            def logged(n, fire=fire, kind=kind):
                self.fired.append((n, kind))
                fire(n)

            source.fire = logged

    def advance(self, seconds):
        self._t = t = self._t + float(seconds)
        n_target = int((t - self._t0) / self.dt + 1e-6)
        lab, wrist, timer, board, tracer = self.event_sources
        while n_target > self._n:
            n = self._n
            nh, nd, nl, nb, nt = (s.next_step for s in self.event_sources)
            n_next = min(nh, nd, nl, nb, nt, n_target)
            if n_next > n:
                self.arm.step(n_next - n)
                self._n = n = n_next
            served = False
            passes = ((nh, lab), (nd, wrist), (nl, timer), (nb, board), (nt, tracer))
            for due, source in passes:
                if due <= n:
                    source.fire(n)
                    served = served or source in (lab, wrist, timer)
            if n >= n_target and (not served or min(s.next_step for s in self.event_sources) > n):
                break


class _Operator:
    """A lab process: toggles the teach arm's GRIP switch every 7.3 ms."""

    def __init__(self, twin):
        self.twin, self.grip = twin, False

    def next_time(self, t):
        return t + 0.0073

    def act(self, t):
        self.grip = not self.grip
        self.twin.teach_arm.set_switches(grip=self.grip)


def _busy_run(twin, rate_hz, trace_hz):
    """Every source busy: operator, wrist move, A/D sweep, servo steps, trace."""
    host = twin.host
    twin.start_trace(trace_hz)
    twin.add_lab_process(_Operator(twin))
    host.stport()
    host.sttimeb(1000)
    host.intron()
    host.adswst([6, 7, 8], 3, 300, wait=False)
    for k, codes in enumerate(([400, -300, 500], [-200, 250, -100], [0, 0, 0])):
        host.positn(codes)
        host.wrist([100 + 7 * (k + 1), 150 - 5 * (k + 1)])
        for _ in range(40):
            host.adin(5)
            twin.advance(0.0037)
        twin.advance(0.3)
    twin.stop_trace()
    return twin.trace


@pytest.mark.parametrize("rate_hz,trace_hz", [(500.0, 1000.0), (250.0, 333.0), (1000.0, 90.0)])
def test_the_event_source_loop_is_the_hand_coded_scheduler_bit_for_bit(rate_hz, trace_hz):
    """Differential: the scheduler (event-source loop with its board stretches) against
    the hand-coded general pass it replaced, on a run where every source is busy: the same
    trace, physics state, registers and A/D buffer, bit for bit, and the general pass's
    events in the hand-coded order (at one step: lab, wrist, timer, board, trace)."""
    a = Twin(analog_rate_hz=rate_hz)
    b = _GeneralTwin(analog_rate_hz=rate_hz)
    ta, tb = _busy_run(a, rate_hz, trace_hz), _busy_run(b, rate_hz, trace_hz)
    assert np.array_equal(ta.times, tb.times) and len(ta) > 100
    for name in ta.names:
        assert np.array_equal(ta.column(name), tb.column(name)), name
    assert np.array_equal(a.arm.snapshot().state, b.arm.snapshot().state)
    assert a.labmaster.ad_sweep.buffer == b.labmaster.ad_sweep.buffer
    assert len(b.labmaster.ad_sweep.buffer) == 300
    assert a.digital.counters == b.digital.counters and a.digital.steps_taken > 0
    order = ["LabProcesses", "WristClock", "LabMasterTimer", "ServoBoard", "TraceSampler"]
    kinds = {kind for _, kind in b.fired}
    assert kinds == set(order)  # every source fired
    keys = [(n, order.index(kind)) for n, kind in b.fired]
    assert keys == sorted(keys)
