"""The Lab Master in the host PC: ADC, two DACs, AM9513 timer, 8255 (thesis §2.2a, §3.3, App. D).

Blocks and ports
----------------
* ADC (§3.3): 12 bits behind the analog multiplexer. Inputs: one voltage source per wired
  channel. Output: signed codes ``round(V·2048/10)`` clipped to -2048..2047 (±10 V
  bipolar, two's complement, the same scale as the joint DACs, which LEARN relies on
  when it sends teach-arm codes straight to ARMOUT). Channel map (listings LEARN,
  SELFADJ, GCLOSE): 0-4 teach-arm pots (body, shoulder, elbow, pitch, roll), 5 gripper-
  motor pot, 6-8 manipulator pots (body, shoulder, elbow). The multiplexer decodes 256
  channels, but the board as installed offers 16 (SYSID2: "ONLY NO. FROM 0 TO 15 IS
  AVAILABLE"); channels 9-15 are unconnected and read 0 V; any other number does not
  exist (``ValueError``).
* Two DAC channels (0, 1): codes in the same two's complement scale, -10..+9.995 V
  (SYSID1 writes round(2047·V1/10) and round(-2048·V1/10)).
* AM9513 timer (Lab-pac STTIMEB, INTRON/INTROFF, ADSWST, DASWST, ADSWAB): an interrupt
  clock of 1,000..32,767 µs; a sweep acts on every ``interval``-th clock (1..32,767) while
  interrupts are enabled. An A/D sweep takes one conversion per acting clock, cycling
  through its channel list, until its buffer of ``n`` samples is full; a D/A sweep writes
  the next code of its array at each acting clock. When both act on the same clock the
  A/D conversion comes first, then the D/A update (the sample sees the output of the
  previous interval, as an ARX model with one step of delay assumes). Decision: sweeps
  progress only while interrupts are enabled; they remember where they were across
  INTROFF. The real-time clock of TIMST/TIMRD/TIMRR counts milliseconds; TIMRD returns a
  16-bit signed integer (it wraps after 32.767 s, which is why SELFADJ and GO switch to
  TIMRR beyond 30 s) and TIMRR the full count.
* 8255 PPI (:class:`twin.interface_board.PPI8255`): port A inputs GRIP (bit 0), MEM (bit 1),
  the controller's +5 V rail (bit 7); other port A bits are unconnected and read 0.

Events: :meth:`LabMaster.next_event_time` gives the next acting clock (inf when no
sweep runs), :meth:`LabMaster.timer_event` services it; the scheduler steps the physics
to that instant first.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import thesis
from twin.interface_board import PPI8255

__all__ = [
    "ADC_CHANNELS",
    "N_ADC_CHANNELS",
    "CLOCK_MIN_US",
    "CLOCK_MAX_US",
    "volts_to_adc_code",
    "dac_code_to_volts_lab",
    "LabMaster",
    "ARM_POT_CHANNELS",
]

#: The listings' channel map (App. B), from ``thesis/``.
ADC_CHANNELS = thesis.ADC_CHANNELS
#: The manipulator's pot channels of the DC joints, from ``thesis/``.
ARM_POT_CHANNELS = thesis.ARM_POT_CHANNELS
N_ADC_CHANNELS = 16
CLOCK_MIN_US = 1000
CLOCK_MAX_US = 32767
CODES_PER_VOLT = 204.8
_floor = math.floor


def volts_to_adc_code(volts: float) -> int:
    """12-bit bipolar conversion, ±10 V full scale, nearest code.

    Parameters
    ----------
    volts
        Input (V).

    Returns
    -------
    int
        Code -2048..2047 (204.8 codes per volt, clipped).
    """
    code = math.floor(volts * CODES_PER_VOLT + 0.5)
    return -2048 if code < -2048 else (2047 if code > 2047 else code)


def dac_code_to_volts_lab(code: int) -> float:
    """Lab Master DAC output for a 12-bit two's complement code.

    Parameters
    ----------
    code
        12-bit code (bits above 11 are ignored).

    Returns
    -------
    float
        Output (V), -10..+9.995 V.
    """
    code &= 0xFFF
    if code & 0x800:
        code -= 4096
    return code / CODES_PER_VOLT


def check_code(name: str, code: int) -> int:
    """Validate a 12-bit code (-2048..4095: signed or raw) and return it masked to 12 bits.

    Parameters
    ----------
    name
        The argument's name, for the error message.
    code
        An integer code.

    Returns
    -------
    int
        0..0xFFF.
    """
    if type(code) is int and -2048 <= code <= 4095:
        return code & 0xFFF
    if isinstance(code, bool) or not hasattr(code, "__index__"):
        raise ValueError(f"{name} must be an integer code in -2048..4095, got {code!r}")
    code = int(code)
    if not -2048 <= code <= 4095:
        raise ValueError(f"{name} must be a 12-bit code in -2048..4095, got {code}")
    return code & 0xFFF


class _AdSweep:
    def __init__(self, channels: list[int], interval: int, n: int):
        self.channels = channels
        self.interval = interval
        self.n = n
        self.buffer: list[int] = []
        self.next_k: int | None = None
        self.remaining_clocks = interval


class _DaSweep:
    def __init__(self, channel: int, interval: int, codes: list[int], cyclic: bool):
        self.channel = channel
        self.interval = interval
        self.codes = codes
        self.cyclic = cyclic
        self.index = 0
        self.next_k: int | None = None
        self.remaining_clocks = interval


class LabMaster:
    """ADC, DACs, timer and PPI of the Lab Master.

    Parameters
    ----------
    sources
        Mapping channel → callable returning that input's voltage (V).
    port_a_pins
        Callable returning the byte on port A's pins.
    on_ppi_output
        Listener for the 16-bit word on ports B/C (the interface board).
    on_timetable_change
        Called after every call that can move the next timer event (STTIMEB, INTRON,
        INTROFF, a sweep started or aborted) or change an input (`set_source`): the
        scheduler asks :meth:`next_event_time` then, so no caller has to tell it.
    """

    def __init__(
        self,
        sources: dict[int, Callable[[], float]],
        port_a_pins: Callable[[], int],
        on_ppi_output: Callable[[int], None] | None = None,
        on_timetable_change: Callable[[], None] | None = None,
    ):
        for ch in sources:
            if not 0 <= ch < N_ADC_CHANNELS:
                raise ValueError(f"ADC source channel must be 0..{N_ADC_CHANNELS - 1}, got {ch}")
        # one slot per channel (None: unconnected), indexed by the channel number
        self._sources: list[Callable[[], float] | None] = [None] * N_ADC_CHANNELS
        for ch, src in sources.items():
            self._sources[ch] = src
        self.ppi = PPI8255(port_a_pins, on_ppi_output)
        self.dac_codes = [0, 0]
        self.dac_volts = [0.0, 0.0]
        self.clock_period_us = CLOCK_MIN_US
        self.clock_origin_s = 0.0
        self.interrupts = False
        self.ad_sweep: _AdSweep | None = None
        self.da_sweep: _DaSweep | None = None
        self._timers: dict[int, float] = {}
        self.on_timetable_change = on_timetable_change

    def _timetable_changed(self) -> None:
        if self.on_timetable_change is not None:
            self.on_timetable_change()

    # --- ADC / DAC ---------------------------------------------------------------
    @staticmethod
    def check_channel(channel: int) -> int:
        """Validate an ADC channel number.

        Parameters
        ----------
        channel
            An integer 0..15.

        Returns
        -------
        int
            The channel.
        """
        if type(channel) is int and 0 <= channel < N_ADC_CHANNELS:
            return channel
        if isinstance(channel, bool) or not hasattr(channel, "__index__"):
            raise ValueError(f"channel must be an integer 0..{N_ADC_CHANNELS - 1}, got {channel!r}")
        channel = int(channel)
        if not 0 <= channel < N_ADC_CHANNELS:
            raise ValueError(
                f"channel must be an ADC channel 0..{N_ADC_CHANNELS - 1} "
                f"(0-4 teach arm, 5 gripper pot, 6-8 arm pots), got {channel}"
            )
        return channel

    def set_source(self, channel: int, source: Callable[[], float]) -> None:
        """Connect a voltage source to a multiplexer input.

        Parameters
        ----------
        channel
            ADC channel 0..15.
        source
            Returns the input's voltage (V).
        """
        self._sources[self.check_channel(channel)] = source
        self._timetable_changed()  # the scheduler's compiled sweeps read the inputs anew

    def source(self, channel: int) -> Callable[[], float] | None:
        """The callable connected to an input.

        Parameters
        ----------
        channel
            As `set_source`.

        Returns
        -------
        callable or None
            The source (returning V), None when unconnected.
        """
        return self._sources[self.check_channel(channel)]

    def input_voltage(self, channel: int) -> float:
        """Voltage at a multiplexer input.

        Parameters
        ----------
        channel
            ADC channel 0..15.

        Returns
        -------
        float
            Volts (0 V when unconnected).
        """
        src = self._sources[self.check_channel(channel)]
        return src() if src is not None else 0.0

    def adc(self, channel: int) -> int:
        """One conversion of ``channel`` (as ``volts_to_adc_code(input_voltage(channel))``).

        Parameters
        ----------
        channel
            As `input_voltage`.

        Returns
        -------
        int
            Code -2048..2047.
        """
        if type(channel) is not int or not 0 <= channel < N_ADC_CHANNELS:
            channel = self.check_channel(channel)
        src = self._sources[channel]
        if src is None:
            return 0  # 0 V
        code = _floor(src() * CODES_PER_VOLT + 0.5)
        return -2048 if code < -2048 else (2047 if code > 2047 else code)

    def daout(self, channel: int, code: int) -> float:
        """Write a DAC channel.

        Parameters
        ----------
        channel
            DAC 0 or 1.
        code
            12-bit code (-2048..4095).

        Returns
        -------
        float
            The DAC's new output (V).
        """
        if channel not in (0, 1):
            raise ValueError(f"channel must be a Lab Master DAC channel 0 or 1, got {channel}")
        code = check_code("code", code)
        self.dac_codes[channel] = code
        self.dac_volts[channel] = dac_code_to_volts_lab(code)
        return self.dac_volts[channel]

    # --- timer ---------------------------------------------------------------------
    def set_clock(self, period_us: int, t: float) -> None:
        """STTIMEB: the interrupt clock's period, restarted at ``t``.

        Parameters
        ----------
        period_us
            Period (µs), 1,000..32,767.
        t
            Time (s) of the call.
        """
        if isinstance(period_us, bool) or not hasattr(period_us, "__index__"):
            raise ValueError(f"clock_us must be an integer, got {period_us!r}")
        period_us = int(period_us)
        if not CLOCK_MIN_US <= period_us <= CLOCK_MAX_US:
            raise ValueError(
                f"clock_us must be in {CLOCK_MIN_US}..{CLOCK_MAX_US} µs, got {period_us}"
            )
        self.clock_period_us = period_us
        self.clock_origin_s = t
        for sw in (self.ad_sweep, self.da_sweep):
            if sw is not None and sw.next_k is not None:
                sw.next_k = sw.interval
                sw.remaining_clocks = sw.interval
        self._timetable_changed()

    @property
    def clock_period_s(self) -> float:
        return self.clock_period_us * 1e-6

    def _clock_index(self, t: float) -> int:
        return math.floor((t - self.clock_origin_s) / self.clock_period_s + 1e-9)

    def _arm(self, sw: _AdSweep | _DaSweep, t: float) -> None:
        sw.next_k = self._clock_index(t) + sw.remaining_clocks

    def _disarm(self, sw: _AdSweep | _DaSweep, t: float) -> None:
        if sw.next_k is not None:
            sw.remaining_clocks = max(1, sw.next_k - self._clock_index(t))
        sw.next_k = None

    def intron(self, t: float) -> None:
        """Enable the timer interrupts (sweeps progress).

        Parameters
        ----------
        t
            Time (s) of the call.
        """
        if not self.interrupts:
            self.interrupts = True
            for sw in (self.ad_sweep, self.da_sweep):
                if sw is not None:
                    self._arm(sw, t)
        self._timetable_changed()

    def introff(self, t: float) -> None:
        """Disable the timer interrupts (sweeps pause).

        Parameters
        ----------
        t
            Time (s) of the call.
        """
        if self.interrupts:
            self.interrupts = False
            for sw in (self.ad_sweep, self.da_sweep):
                if sw is not None:
                    self._disarm(sw, t)
        self._timetable_changed()

    @staticmethod
    def _check_interval(interval: int) -> int:
        if isinstance(interval, bool) or not hasattr(interval, "__index__"):
            raise ValueError(f"interval must be an integer 1..32767, got {interval!r}")
        interval = int(interval)
        if not 1 <= interval <= 32767:
            raise ValueError(f"interval must be 1..32767 clocks, got {interval}")
        return interval

    def start_ad_sweep(self, channels: Sequence[int], interval: int, n: int, t: float) -> None:
        """ADSWST: sample ``channels`` in turn every ``interval`` clocks into ``n`` samples.

        Parameters
        ----------
        channels
            ADC channels 0..15 (a trailing 999, the listings' end marker, is dropped).
        interval
            Clocks between conversions, 1..32,767.
        n
            Samples to take.
        t
            Time (s) of the call.
        """
        chans = [int(c) for c in channels]
        if chans and chans[-1] == 999:
            chans = chans[:-1]  # the listings' end-of-list marker
        if not chans:
            raise ValueError("channels must list at least one ADC channel")
        for c in chans:
            self.check_channel(c)
        interval = self._check_interval(interval)
        if isinstance(n, bool) or not 1 <= int(n) <= 1_000_000:
            raise ValueError(f"n must be 1..1000000 samples, got {n}")
        self.ad_sweep = _AdSweep(chans, interval, int(n))
        if self.interrupts:
            self._arm(self.ad_sweep, t)
        self._timetable_changed()

    def start_da_sweep(
        self, channel: int, interval: int, codes: Sequence[int], t: float, cyclic: bool = False
    ) -> None:
        """DASWST: write ``codes`` to DAC ``channel``, one every ``interval`` clocks.

        Parameters
        ----------
        channel
            DAC 0 or 1.
        interval
            Clocks between codes, 1..32,767.
        codes
            12-bit codes written in turn.
        t
            Time (s) of the call.
        cyclic
            Start again from the first code after the last.
        """
        if channel not in (0, 1):
            raise ValueError(f"channel must be a Lab Master DAC channel 0 or 1, got {channel}")
        interval = self._check_interval(interval)
        checked = [check_code("codes[i]", c) for c in codes]
        if not checked:
            raise ValueError("codes must hold at least one DAC code")
        self.da_sweep = _DaSweep(channel, interval, checked, cyclic)
        if self.interrupts:
            self._arm(self.da_sweep, t)
        self._timetable_changed()

    def ad_sweep_count(self) -> int:
        """ADSWAB(0): samples taken so far by the A/D sweep.

        Returns
        -------
        int
        """
        return 0 if self.ad_sweep is None else len(self.ad_sweep.buffer)

    def ad_sweep_done(self) -> bool:
        """Whether an A/D sweep has filled its buffer.

        Returns
        -------
        bool
        """
        return self.ad_sweep is not None and len(self.ad_sweep.buffer) >= self.ad_sweep.n

    def abort_ad_sweep(self) -> None:
        """ADSWAB(1): stop the A/D sweep (the buffer keeps what it has)."""
        if self.ad_sweep is not None:
            self.ad_sweep.next_k = None
            self.ad_sweep.n = len(self.ad_sweep.buffer)
        self._timetable_changed()

    def next_event_time(self) -> float:
        """Time of the next clock at which a sweep acts.

        Returns
        -------
        float
            Time (s), ``math.inf`` when no sweep acts.
        """
        if not self.interrupts:
            return math.inf
        k = None
        for sw in (self.ad_sweep, self.da_sweep):
            if sw is not None and sw.next_k is not None:
                k = sw.next_k if k is None else min(k, sw.next_k)
        if k is None:
            return math.inf
        return self.clock_origin_s + k * self.clock_period_s

    def timer_event(self, t: float) -> None:
        """Service the acting clock.

        Parameters
        ----------
        t
            Its time (s), from :meth:`next_event_time`.
        """
        k = self._clock_index(t + 0.5 * self.clock_period_s)
        ad, da = self.ad_sweep, self.da_sweep
        if ad is not None and ad.next_k is not None and ad.next_k <= k:
            ch = ad.channels[len(ad.buffer) % len(ad.channels)]
            ad.buffer.append(self.adc(ch))
            if len(ad.buffer) >= ad.n:
                ad.next_k = None
            else:
                ad.next_k += ad.interval
        if da is not None and da.next_k is not None and da.next_k <= k:
            code = da.codes[da.index]
            self.dac_codes[da.channel] = code
            self.dac_volts[da.channel] = dac_code_to_volts_lab(code)
            da.index += 1
            if da.index >= len(da.codes):
                if da.cyclic:
                    da.index = 0
                    da.next_k += da.interval
                else:
                    da.next_k = None
            else:
                da.next_k += da.interval

    # --- real-time clock -------------------------------------------------------------
    def timst(self, timer: int, t: float) -> None:
        """TIMST: reset and start a real-time clock.

        Parameters
        ----------
        timer
            Timer 0..4.
        t
            Time (s) of the call.
        """
        self._check_timer(timer)
        self._timers[timer] = t

    @property
    def timer_starts(self) -> dict[int, float]:
        """The real-time clocks started (TIMST): timer -> start time (s). The dict is
        never replaced, so a reader (a compiled host loop's TIMRR) may hold it."""
        return self._timers

    def timrr(self, timer: int, t: float) -> float:
        """TIMRR: milliseconds since TIMST, as a real.

        Parameters
        ----------
        timer
            Timer 0..4, started.
        t
            Time (s) of the call.

        Returns
        -------
        float
            Whole milliseconds.
        """
        if type(timer) is int and timer in self._timers:  # started, so a valid timer
            return math.floor((t - self._timers[timer]) * 1000.0 + 1e-9) * 1.0
        self._check_timer(timer)
        if timer not in self._timers:
            raise ValueError(f"timer {timer} was never started with timst({timer})")
        return math.floor((t - self._timers[timer]) * 1000.0 + 1e-9) * 1.0

    def timrd(self, timer: int, t: float) -> int:
        """TIMRD: milliseconds since TIMST as a 16-bit signed integer (wraps at 32,767).

        Parameters
        ----------
        timer, t
            As `timrr`.

        Returns
        -------
        int
            -32768..32767.
        """
        ms = int(self.timrr(timer, t))
        return ((ms + 32768) % 65536) - 32768

    @staticmethod
    def _check_timer(timer: int) -> None:
        if timer not in (0, 1, 2, 3, 4):
            raise ValueError(f"timer must be 0..4 (AM9513 counters), got {timer}")
