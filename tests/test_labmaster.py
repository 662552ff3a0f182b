"""Lab Master: ADC, DACs, AM9513 sweeps, real-time clock, 8255 port A (§2.2a, §3.3, App. D)."""

import math
from functools import partial

import pytest

from twin.interface_board import PPI_COMMAND, PPI_PORT_A, STPORT_MODE_WORD
from twin.labmaster import LabMaster, dac_code_to_volts_lab, volts_to_adc_code


class Clock:
    def __init__(self):
        self.t = 0.0
        self.v = 0.0


def _lab(clock=None):
    clock = clock or Clock()
    sources = {ch: (lambda ch=ch: clock.v + ch) for ch in range(9)}
    return LabMaster(sources, port_a_pins=lambda: 0x81), clock


@pytest.mark.parametrize(
    ("volts", "code"),
    [
        (0.0, 0),
        (5.0, 1024),
        (-5.0, -1024),
        (9.99512, 2047),
        (10.5, 2047),
        (-10.0, -2048),
        (-12.0, -2048),
        (0.00244, 0),
        (0.00245, 1),
        (-0.0025, -1),
    ],
)
def test_adc_conversion(volts, code):
    assert volts_to_adc_code(volts) == code


def test_dac_codes_share_the_adc_scale():
    for code in (-2048, -1024, -1, 0, 1, 1024, 2047):
        assert volts_to_adc_code(dac_code_to_volts_lab(code)) == code
    assert dac_code_to_volts_lab(4095) == dac_code_to_volts_lab(-1)


def _refuses(match: str, *calls) -> None:
    """Each of ``calls`` (no arguments) raises ValueError saying ``match``."""
    for call in calls:
        with pytest.raises(ValueError, match=match):
            call()


def test_channel_map_and_bad_channels():
    lab, clock = _lab()
    clock.v = 0.5
    assert [lab.adc(ch) for ch in range(9)] == [volts_to_adc_code(0.5 + ch) for ch in range(9)]
    assert lab.adc(12) == 0  # installed but unconnected
    _refuses("channel", *(partial(lab.adc, bad) for bad in (-1, 16, 256)), partial(lab.daout, 2, 0))
    _refuses("code", partial(lab.daout, 0, 4096))


def test_clock_period_range():
    lab, _ = _lab()
    lab.set_clock(1000, 0.0)
    lab.set_clock(32767, 0.0)
    _refuses("clock_us", *(partial(lab.set_clock, bad, 0.0) for bad in (999, 32768)))


def _serve(lab, t_end):
    times = []
    while True:
        te = lab.next_event_time()
        if te > t_end:
            return times
        lab.timer_event(te)
        times.append(te)


def test_ad_sweep_cycles_channels_every_interval():
    lab, clock = _lab()
    lab.set_clock(2000, 0.0)
    lab.start_ad_sweep([6, 7, 999], 3, 5, 0.0)
    assert lab.next_event_time() == math.inf  # interrupts disabled
    lab.intron(0.0)
    times = _serve(lab, 1.0)
    assert times == pytest.approx([0.006 * k for k in range(1, 6)], abs=1e-12)
    assert lab.ad_sweep.buffer == [volts_to_adc_code(v) for v in (6, 7, 6, 7, 6)]
    assert lab.ad_sweep_count() == 5 and lab.ad_sweep_done()


def test_introff_pauses_a_sweep():
    lab, _ = _lab()
    lab.set_clock(1000, 0.0)
    lab.start_ad_sweep([0], 1, 10, 0.0)
    lab.intron(0.0)
    _serve(lab, 0.0035)
    assert lab.ad_sweep_count() == 3
    lab.introff(0.0035)
    assert lab.next_event_time() == math.inf
    lab.intron(0.5)
    times = _serve(lab, 1.0)
    assert len(times) == 7 and times[0] == pytest.approx(0.501, abs=1e-9)


def test_da_sweep_updates_after_ad_sample_on_the_same_clock():
    lab, clock = _lab()
    lab.set_clock(5000, 0.0)
    codes = [100, -100, 200]
    seen = []
    lab._sources[9] = lambda: lab.dac_volts[0]
    lab.start_da_sweep(0, 2, codes, 0.0)
    lab.start_ad_sweep([9], 2, 3, 0.0)
    lab.intron(0.0)
    _serve(lab, 1.0)
    seen = lab.ad_sweep.buffer
    assert seen == [0, 100, -100]  # each sample sees the previous interval's output
    assert lab.dac_codes[0] == 200


def test_abort_keeps_samples():
    lab, _ = _lab()
    lab.start_ad_sweep([0], 1, 100, 0.0)
    lab.intron(0.0)
    _serve(lab, 0.0105)
    lab.abort_ad_sweep()
    assert lab.ad_sweep_count() == 10 and lab.next_event_time() == math.inf


def test_real_time_clock_ms_and_16_bit_wrap():
    lab, _ = _lab()
    lab.timst(0, 1.0)
    assert lab.timrd(0, 1.2345) == 234
    assert lab.timrr(0, 1.2345) == 234.0
    assert lab.timrd(0, 1.0 + 32.767) == 32767
    assert lab.timrd(0, 1.0 + 32.768) == -32768  # 16-bit integer, why GO uses TIMRR
    assert lab.timrr(0, 1.0 + 40.0) == 40000.0
    _refuses("timer", partial(lab.timrd, 3, 0.0), partial(lab.timst, 7, 0.0))


def test_port_a_reads_pins_after_stport():
    lab, _ = _lab()
    lab.ppi.write(PPI_COMMAND, STPORT_MODE_WORD)
    assert lab.ppi.read(PPI_PORT_A) == 0x81


def test_sweep_argument_checks():
    lab, _ = _lab()
    with pytest.raises(ValueError, match="interval"):
        lab.start_ad_sweep([0], 0, 5, 0.0)
    with pytest.raises(ValueError, match="channel"):
        lab.start_ad_sweep([0, 40], 1, 5, 0.0)
    with pytest.raises(ValueError, match="codes"):
        lab.start_da_sweep(0, 1, [], 0.0)


def test_every_timetable_change_is_announced_with_the_new_next_event():
    """STTIMEB, INTRON, INTROFF, ADSWST, DASWST and ADSWAB(1) each tell the listener, which
    then finds the next event the call made; reading or converting does not."""
    seen = []
    lab = LabMaster({0: lambda: 1.0}, lambda: 0xFF)
    lab.on_timetable_change = lambda: seen.append(lab.next_event_time())
    lab.set_clock(2000, 0.0)
    lab.start_ad_sweep([0], 3, 4, 0.0)
    assert seen == [math.inf, math.inf]  # interrupts off: nothing is due
    lab.intron(0.0)
    assert seen[-1] == pytest.approx(0.006)  # the third clock of 2 ms
    lab.start_da_sweep(0, 1, [10, 20], 0.0)
    assert seen[-1] == pytest.approx(0.002)
    lab.introff(0.001)
    assert seen[-1] == math.inf
    lab.intron(0.001)
    lab.abort_ad_sweep()
    assert len(seen) == 7
    lab.adc(0), lab.daout(1, 5), lab.ad_sweep_count()
    assert len(seen) == 7
