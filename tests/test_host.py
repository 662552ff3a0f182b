"""Host I/O routines (thesis §7.1, App. B, Lab-pac calls of App. D): words, costs, errors."""

import pytest

from twin.host import HostCosts
from twin.system import Twin


@pytest.fixture(scope="module")
def twin():
    t = Twin()
    t.host.stport()
    return t


def test_stport_programs_the_8255(twin):
    assert twin.labmaster.ppi.mode_word == 0x90
    assert twin.labmaster.ppi.port_a_input and not twin.labmaster.ppi.port_b_input


@pytest.mark.parametrize(("latch", "register"), [(0, 0), (1, 1), (2, 2), (3, 3), (4, 4), (5, 5)])
def test_digout_loads_the_named_register(twin, latch, register):
    before = list(twin.interface.registers)
    code = 0x005 if latch == 5 else 0x2A0 + latch
    twin.host.digout(code if latch != 5 else 0, latch)
    regs = twin.interface.registers
    assert regs[register] == (code if latch != 5 else 0)
    assert [r for i, r in enumerate(regs) if i != register] == [
        r for i, r in enumerate(before) if i != register
    ]
    if latch in (1, 3):  # put the wrist back where it was
        twin.host.digout(before[register], latch)


@pytest.mark.parametrize("latch", [6, 7])
def test_unused_latches_load_nothing(twin, latch):
    before = list(twin.interface.registers)
    loads = twin.interface.loads
    twin.host.digout(0x7FF, latch)
    assert twin.interface.registers == before and twin.interface.loads == loads


def test_negative_codes_are_masked_to_12_bits(twin):
    twin.host.digout(-1024, 0)
    assert twin.interface.registers[0] == 0xC00
    assert twin.interface.dac_voltage(0) == pytest.approx(-5.0, abs=1e-12)
    twin.host.digout(0, 0)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda h: h.digout(4096, 0), "cmd must be a 12-bit code in -2048..4095"),
        (lambda h: h.digout(-2049, 0), "cmd"),
        (lambda h: h.digout(1.5, 0), "cmd"),
        (lambda h: h.digout(0, 8), "latch must be in 0..7"),
        (lambda h: h.digout(0, -1), "latch"),
        (lambda h: h.adin(16), "channel must be an ADC channel 0..15"),
        (lambda h: h.adin(-1), "channel"),
        (lambda h: h.positn([0, 0]), "cmdp must hold 3 codes"),
        (lambda h: h.positn([0, 5000, 0]), r"cmdp\[1\]"),
        (lambda h: h.wrist([0, 0, 0]), "cmdp must hold 2"),
        (lambda h: h.armout([0] * 4), "cmdp must hold 5"),
        (lambda h: h.daout(2, 0), "DAC channel 0 or 1"),
        (lambda h: h.sttimeb(999), "clock_us must be in 1000..32767"),
        (lambda h: h.beep(0), "delay must be in 1..32767"),
        (lambda h: h.distat(8), "bit must be in 0..7"),
        (lambda h: h.distat(0, port=1), "port must be 0"),
        (lambda h: h.timrd(9), "timer must be 0..4"),
    ],
)
def test_bad_input_names_argument_and_range(twin, call, match):
    with pytest.raises(ValueError, match=match):
        call(twin.host)


def test_bad_positn_loads_nothing(twin):
    before = list(twin.interface.registers)
    with pytest.raises(ValueError):
        twin.host.positn([100, 100, 99999])
    assert twin.interface.registers == before


def test_costs_advance_simulated_time():
    t = Twin()
    h = t.host
    t0 = h.now
    h.positn([10, 20, 30])
    assert h.now - t0 == pytest.approx(549e-6, abs=1e-12)  # §6.5
    t0 = h.now
    h.wrist([121, 225])
    assert h.now - t0 == pytest.approx(2 * 549e-6 / 3, abs=1e-12)
    t0 = h.now
    h.armout([0, 0, 0, 121, 225])
    assert h.now - t0 == pytest.approx(5 * 549e-6 / 3, abs=1e-12)
    t0 = h.now
    h.adin(6)
    assert h.now - t0 == pytest.approx(50e-6, abs=1e-12)
    t0 = h.now
    h.beep(3)
    assert h.now - t0 == pytest.approx(0.3, abs=1e-12) and t.beeps[-1][1] == pytest.approx(0.3)
    t.host.costs = HostCosts(latch_write_s=1e-3)
    t0 = h.now
    h.positn([0, 0, 0])
    assert h.now - t0 == pytest.approx(3e-3, abs=1e-12)
    with pytest.raises(ValueError, match="latch_write_s"):
        HostCosts(latch_write_s=-1.0)


def test_positn_writes_latches_0_2_4_and_wrist_3_1():
    t = Twin()
    h = t.host
    h.stport()
    h.positn([11, 22, 33])
    h.wrist([130, 200])
    regs = t.interface.registers
    assert (regs[0], regs[2], regs[4]) == (11, 22, 33)
    assert (regs[3], regs[1]) == (130, 200)
    assert t.digital.commands == [130, 200]  # latch 3 pitch, latch 1 roll: #wrist-latches


def test_before_stport_no_register_loads():
    # after Lab-pac INIT, ports A and B are inputs: DIGOUT's low byte floats and nothing
    # sensible reaches the board until STPORT reprograms the 8255 (§7.1a)
    t = Twin()
    h = t.host
    h.init()
    loads = t.interface.loads
    h.digout(0x123, 0)
    assert t.interface.registers[0] != 0x123
    h.stport()
    h.digout(0x123, 0)
    assert t.interface.registers[0] == 0x123 and t.interface.loads > loads


def test_adin_channel_map_and_distat():
    t = Twin()
    h = t.host
    h.stport()
    for ch in (6, 7, 8):
        assert h.adin(ch) == round(t.arm.pot_voltage(ch - 6) * 204.8)
    t.teach_arm.set_pose([0.3, 0.2, -0.1, 1.0, 1.5])
    for ch in range(5):
        assert h.adin(ch) == round(t.teach_arm.pot_voltage(ch) * 204.8)
    assert h.adin(5) == round(t.arm.gripper_pot_voltage() * 204.8)
    assert h.adin(12) == 0
    assert h.distat(7) == 1  # +5 V rail present
    t.teach_arm.set_switches(grip=True)
    assert h.distat(0) == 1 and h.distat(1) == 0 and h.distat() == 0x81
    t.teach_arm.set_switches(grip=False, mem=True)
    assert h.distat(1) == 1 and h.distat(0) == 0
    t.power_off()
    assert h.distat(7) == 0


def test_esc_key_is_read_once():
    t = Twin()
    assert t.host.esc() is False
    t.press_esc()
    assert t.host.esc() is True
    assert t.host.esc() is False


def test_timer_and_sweeps_through_the_host():
    t = Twin()
    h = t.host
    h.stport()
    h.timst(0)
    h.wait(1.2345)
    assert h.timrd(0) == 1234
    h.sttimeb(2000)
    with pytest.raises(ValueError, match="intron"):
        h.adswst([6, 7, 8, 999], 1, 6, wait=True)
    h.intron()
    data = h.adswst([6, 7, 8, 999], 1, 6, wait=True)
    assert len(data) == 6
    assert data[0] == round(t.arm.pot_voltage(0) * 204.8)
    h.adswst([6], 2, 50, wait=False)
    h.wait(0.0405)
    assert h.adswab(0) == 10  # one sample every 2 clocks of 2 ms
    h.adswab(1)
    h.wait(0.1)
    assert len(h.ad_buffer()) == 10
    h.daswst(0, 1, [100, 200, 300])
    h.wait(0.0065)
    assert t.labmaster.dac_codes[0] == 300
    h.introff()


def test_positn_past_2047_wraps_and_is_reported_as_a_hazard():
    from twin.host import HazardWarning

    twin = Twin()
    with pytest.warns(HazardWarning, match="body code 2048 .* -2048"):
        twin.host.positn([2048, 0, 0])
    # the board does what the 12-bit register holds: 0x800 is -2048, -10 V
    assert twin.interface.registers[0] == 0x800
    assert twin.interface.dac_voltage(0) == pytest.approx(-10.0, abs=1e-9)
    twin.host.positn([2049, 0, 0])
    (h,) = twin.host.hazards
    assert (h.kind, h.joint, h.first_code, h.count) == ("positn_wrap", "body", 2048, 2)
    twin.host.positn([2047, -2048, 0])
    assert twin.host.hazards[0].count == 2  # in range: nothing new


def test_wrist_target_past_the_stop_is_reported_as_a_stall():
    from twin.host import HazardWarning

    twin = Twin()
    twin.host.stport()
    twin.host.wrist([242, 450])  # the stops themselves are fine
    assert twin.host.hazards == []
    with pytest.warns(HazardWarning, match="pitch target 300 is past the stop"):
        twin.host.wrist([300, 150])
    with pytest.warns(HazardWarning, match="roll target -5"):
        twin.host.armout([0, 0, 0, 100, -5])
    assert [h.kind for h in twin.host.hazards] == ["wrist_stall", "wrist_stall"]


@pytest.mark.parametrize("bad", ["1", True, -0.1, float("nan"), float("inf"), None])
def test_wait_takes_only_seconds(bad):
    twin = Twin()
    t0 = twin.time
    with pytest.raises(ValueError, match="seconds"):
        twin.host.wait(bad)
    assert twin.time == t0


def test_positn_fast_path_is_the_general_path():
    """POSITN's straight path for in-range ints (PPI8255.load_joint_dacs) against the general
    array path WRIST and ARMOUT take: the same registers, DAC volts, pins, loads, hazards
    and time, for in-range, numpy, wrapping (2048..4095) and negative codes, before and
    after STPORT."""
    import warnings

    import numpy as np

    from twin.host import _POSITN_SHIFTS

    rng = np.random.default_rng(5)
    a, b = Twin(), Twin()
    for i in range(400):
        if i == 200:
            a.host.stport()
            b.host.stport()
        codes = [int(c) for c in rng.integers(-2048, 2048, 3)]
        if i % 9 == 4:
            codes[i % 3] = int(rng.integers(2048, 4096))  # a hazard: general path
        if i % 11 == 5:
            codes = list(np.asarray(codes, dtype=np.int64))  # numpy ints
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            a.host.positn(codes)
            b.host._out_array("cmdp", codes, _POSITN_SHIFTS)
        ia, ib = a.interface, b.interface
        seen_a = (ia.registers, ia.dac_volts, ia.word, ia.loads)
        assert seen_a == (ib.registers, ib.dac_volts, ib.word, ib.loads)
        assert a.labmaster.ppi.output_word() == b.labmaster.ppi.output_word()
        assert a.time == b.time
    assert [(h.kind, h.joint, h.count) for h in a.host.hazards] == [
        (h.kind, h.joint, h.count) for h in b.host.hazards
    ]
    assert a.host.hazards and np.array_equal(a.arm.data.qpos, b.arm.data.qpos)
    with pytest.raises(ValueError, match="cmdp"):
        a.host.positn([0, 0])


@pytest.mark.parametrize("cost_s", [0.0, 20e-6, 0.3e-3, 1.7e-3])
def test_timrr_adin_and_positn_pass_time_as_an_advance_does(cost_s):
    """TIMRR, ADIN and POSITN move only the clock where their cost crosses no physics
    step and advance the twin where it does: the same values, times, steps and arm state
    as the Lab Master's own reading (or the general POSITN path) followed by
    ``Twin.advance`` of the routine's cost; costs that cross a step at no call, at some
    and at every one."""
    import warnings

    import numpy as np

    from twin.host import _POSITN_SHIFTS

    costs = HostCosts(call_s=cost_s, adc_s=1.5 * cost_s, latch_write_s=cost_s / 3)
    a, b = Twin(host_costs=costs), Twin(host_costs=costs)
    for t in (a, b):
        t.host.stport()
        t.host.timst(0)
    for i in range(300):
        if i % 3 == 0:
            codes = [(i * 37) % 1500 - 700, 400 - i, 2 * i - 300]
            a.host.positn(codes)
            b.host._out_array("cmdp", codes, _POSITN_SHIFTS)  # general path: one advance
            va = vb = None
        elif i % 3 == 1:
            va = a.host.timrr(0)
            vb = b.labmaster.timrr(0, b.time)
            b.advance(costs.call_s)
        else:
            channel = (5, 6, 7, 8)[i % 4]
            va = a.host.adin(channel)
            vb = b.labmaster.adc(channel)
            b.advance(costs.adc_s)
        assert (va, a.time, a._n) == (vb, b.time, b._n)
    assert a._n > 0 if cost_s else a._n == 0
    np.testing.assert_array_equal(a.arm.data.qpos, b.arm.data.qpos)
    for codes in ([-2048, 2047, 0], [2047, -2048, -1], [0, 0, 2048], [-2048, 4095, 7]):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # 2048..4095: the wrap hazard
            a.host.positn(codes)
            b.host._out_array("cmdp", codes, _POSITN_SHIFTS)
        assert (a.interface.registers, a.interface.dac_volts, a.time) == (
            b.interface.registers,
            b.interface.dac_volts,
            b.time,
        )
    assert len(a.host.hazards) == len(b.host.hazards) == 2  # elbow, shoulder
    for bad in ([-2049, 0, 0], [0, 4096, 0]):
        with pytest.raises(ValueError, match="cmdp"):
            a.host.positn(bad)


def test_a_negative_cost_set_later_is_refused_by_every_routine():
    """The clock-only shortcut takes no negative or non-finite cost: it is refused as
    ``Twin.advance`` refuses it, and no time passes."""
    twin = Twin()
    twin.host.timst(0)
    t = twin.time
    twin.host.costs.call_s = -1e-6
    twin.host.costs.adc_s = float("nan")
    twin.host.costs.latch_write_s = -1e-6
    with pytest.raises(ValueError, match="seconds"):
        twin.host.timrr(0)
    with pytest.raises(ValueError, match="seconds"):
        twin.host.adin(5)
    with pytest.raises(ValueError, match="seconds"):
        twin.host.positn([1, 2, 3])
    assert twin.time == t
