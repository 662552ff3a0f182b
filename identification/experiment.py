"""SYSID2 on the twin: a PRBS excitation experiment on one joint (thesis §4.5, §4.7, App. D).

Lab set-up (physical, on the :class:`twin.Twin` object, as the experimenter did it):

1. the three joints brought to mid-range by their own servos (``POSITN`` with codes 0,
   through the host) so the excited joint has room either way;
2. the joint mounted in the §4.5 fixture (its axis vertical: no gravity torque);
3. the joint's analog channel put in identification mode (§4.2: feedback path opened,
   lag network bypassed, drive from a Lab Master DAC through the identification gain).

Host program (through :attr:`Twin.host` only), as SYSID2: ``INTROFF``; ``DAOUT(DACHAN,
0)``; ``STTIMEB(CLOCK)``; ``DASWST`` of the PRBS codes and ``ADSWST`` of the joint pot
channel, both every ``INTVAL`` clocks; ``INTRON``; poll ``ADSWAB(0)`` until ``N`` samples,
or stop as soon as a sample's magnitude exceeds the output limit; ``DAOUT(DACHAN, 0)``;
``INTROFF``; ``ADSWAB(1)`` after a limit stop. The Lab Master converts before it outputs
when both sweeps act on one clock, so ``y_k`` sees ``x_{k−1}`` and earlier (eq. 4.3-8).

Decisions:

* ``clock_s`` is the PRBS clock period, which is also the sampling interval T: SYSID2's
  D/A and A/D sweeps run on the same ``INTVAL``. The AM9513 clock cannot exceed 32,767 µs,
  so the 0.05 s of §4.7 is realised as CLOCK × INTVAL with the smallest INTVAL that makes
  CLOCK an integer within 1,000..32,767 µs (0.05 s → 25,000 µs × 2; 0.02 s → 20,000 × 1).
* Thesis settings (§4.7): 0.5 V for every joint; 0.05 s for body and shoulder; 0.02 s for
  the elbow, as the text states (docs/thesis-errata.md#elbow-clock: the printed 4.7-5c follows
  from 4.7-3 only with T = 0.05 s; on the twin the record's own interval is always used for
  conversion). Sample counts: those of the records the thesis kept
  (``thesis.SECTION_4_7_SETTINGS``).
* The default output limit is 1843 codes (9 V of the ±10 V pot span) so the joint stops
  short of its end stops (§4.5: the run ends "whenever the joint limits are likely to be
  exceeded"). A limit the pot cannot read before the stop (a plant whose pots span less
  than 20 V) would never stop the run: the limit that acts is at most
  ``OUTPUT_LIMIT_SHARE`` of the pot's reading at the nearer end stop
  (:func:`end_stop_limit_code`, docs/decisions.md#identification-output-limit), and the
  record keeps the limit that acted. SYSID2 polled continuously; here the host waits one sample
  interval between polls and checks every new sample, so a stop is at most one sample
  late, as SYSID2's.
* SYSID2 added 7 to every sample (``Y(J)=Y(J)+7``), the real ADC's offset; the twin's ADC
  has none, so the codes are stored as converted.
* Analog board rate during the experiment: 1 kHz (``analog_rate_hz``), the finest the
  twin's scheduler offers (one physics step), instead of the twin's default 500 Hz. The
  thesis's analog board is continuous; the twin evaluates it at discrete instants and
  holds the armature voltage in between, so a DAC step reaches the motor up to one board
  period late, and where in the period the clock falls is fixed for a run. That delay is
  a fraction of T that the model class has no room for and the fit puts into the fast
  time constant, most on the elbow (T = 0.02 s, where one 500 Hz period is 10 % of T).
  The previous rate is restored afterwards with the fixture. ``None`` keeps the twin's rate.
* INIT (Lab-pac board initialisation) is not called: it would turn the 8255's ports B
  and C into inputs and cut the PC from the controller unit's registers; the twin's Lab
  Master needs no initialisation.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

import thesis
from identification.prbs import PERIOD, prbs_codes
from identification.record_file import ExperimentRecord
from records import Record
from thesis import DC_JOINTS
from twin.analog_board import DEFAULT_IDENTIFICATION_GAIN
from twin.labmaster import ARM_POT_CHANNELS, CODES_PER_VOLT
from twin.trace import ArmMotion

__all__ = [
    "DC_JOINTS",
    "THESIS_SETTINGS",
    "DEFAULT_OUTPUT_LIMIT_CODE",
    "OUTPUT_LIMIT_SHARE",
    "end_stop_limit_code",
    "ExperimentSettings",
    "clock_timing",
    "thesis_settings",
    "twin_parameters",
    "run_experiment",
    "run_experiment_with_motion",
    "restart",
]

#: §4.7 settings per joint: (level V, clock period s, samples).
THESIS_SETTINGS = {
    j: (s.level_v, s.clock_s, s.samples) for j, s in thesis.SECTION_4_7_SETTINGS.items()
}
DEFAULT_OUTPUT_LIMIT_CODE = 1843
#: The output limit's share of the pot's reading at the nearer end stop (the default
#: limit's 9 V of the committed pots' 10 V).
OUTPUT_LIMIT_SHARE = 0.9
CLOCK_MIN_US = 1000
CLOCK_MAX_US = 32767


def clock_timing(clock_s: float) -> tuple[int, int]:
    """SYSID2's ``(CLOCK µs, INTVAL)`` for a PRBS/sampling period ``clock_s``.

    Raises ValueError when no integer CLOCK in 1,000..32,767 µs and INTVAL ≤ 32,767 give
    the period to the microsecond.
    """
    clock_s = float(clock_s)
    if not (np.isfinite(clock_s) and 1e-3 <= clock_s <= 60.0):
        raise ValueError(f"clock_s must be in 0.001..60 s, got {clock_s!r}")
    total_us = round(clock_s * 1e6)
    if abs(total_us - clock_s * 1e6) > 1e-3:
        raise ValueError(f"clock_s must be a whole number of microseconds, got {clock_s!r}")
    for interval in range(1, 32768):
        if total_us % interval == 0 and CLOCK_MIN_US <= total_us // interval <= CLOCK_MAX_US:
            return total_us // interval, interval
        if total_us // interval < CLOCK_MIN_US:
            break
    raise ValueError(
        f"clock_s = {clock_s} s cannot be made of CLOCK in {CLOCK_MIN_US}..{CLOCK_MAX_US} µs "
        "times a whole INTVAL"
    )


@dataclass(frozen=True)
class ExperimentSettings(Record):
    """What the experimenter chooses for one run (SYSID1/SYSID2's questions).

    Attributes
    ----------
    joint
        ``body``, ``shoulder`` or ``elbow``.
    level_v
        PRBS level V1, 0 < V1 ≤ 10 V.
    clock_s
        PRBS clock period = sampling interval T (s).
    samples
        Samples requested (1..4095; SYSID2's N).
    rotation
        PRBS start delay (0..4094).
    output_limit_code
        Stop when |output code| exceeds this (1..2047), or None for no limit.
    dac_channel
        Lab Master DAC carrying the PRBS (0 or 1).
    identification_gain
        Gain of the analog board's identification path (V/V).
    settle_s
        Time allowed for the servos to bring the joints to mid-range first, and again at
        zero drive in the identification mode (so the armature current has decayed and
        the joint is at rest when the PRBS starts: the record's first sample is a state
        of rest, as the models assume).
    analog_rate_hz
        Analog board evaluation rate during the run (10..1000 Hz at the twin's 1 ms
        step), or None to keep the twin's (see the module docstring).
    """

    joint: str
    level_v: float = 0.5
    clock_s: float = 0.05
    samples: int = PERIOD
    rotation: int = 0
    output_limit_code: int | None = DEFAULT_OUTPUT_LIMIT_CODE
    dac_channel: int = 0
    identification_gain: float = DEFAULT_IDENTIFICATION_GAIN
    settle_s: float = 2.0
    analog_rate_hz: float | None = 1000.0

    def __post_init__(self) -> None:
        if self.joint not in DC_JOINTS:
            raise ValueError(f"joint must be one of {DC_JOINTS}, got {self.joint!r}")
        level = float(self.level_v)
        if not (np.isfinite(level) and 0.0 < level <= 10.0):
            raise ValueError(f"level_v must satisfy 0 < level_v <= 10 V, got {self.level_v!r}")
        clock_timing(self.clock_s)
        s = self.samples
        if isinstance(s, bool) or int(s) != s or not 1 <= s <= PERIOD:
            raise ValueError(f"samples must be an integer in 1..{PERIOD}, got {s!r}")
        r = self.rotation
        if isinstance(r, bool) or int(r) != r or not 0 <= r < PERIOD:
            raise ValueError(f"rotation must be an integer in 0..{PERIOD - 1}, got {r!r}")
        lim = self.output_limit_code
        if lim is not None and (isinstance(lim, bool) or int(lim) != lim or not 0 < lim <= 2047):
            raise ValueError(f"output_limit_code must be in 1..2047 or None, got {lim!r}")
        if self.dac_channel not in (0, 1):
            raise ValueError(f"dac_channel must be 0 or 1, got {self.dac_channel!r}")
        gain = float(self.identification_gain)
        if not (np.isfinite(gain) and gain > 0):
            raise ValueError(f"identification_gain must be > 0, got {gain!r}")
        if not 0.0 <= float(self.settle_s) <= 60.0:
            raise ValueError(f"settle_s must be in 0..60 s, got {self.settle_s!r}")
        rate = self.analog_rate_hz
        if rate is not None and not (np.isfinite(float(rate)) and 10.0 <= float(rate) <= 1e5):
            raise ValueError(f"analog_rate_hz must be in 10..100000 Hz or None, got {rate!r}")

    @property
    def simulated_s(self) -> float:
        """Simulated duration of the excitation (s)."""
        return self.samples * self.clock_s


def thesis_settings(joint: str, **overrides) -> ExperimentSettings:
    """§4.7's settings for ``joint``, with any field overridden (None keeps the thesis's)."""
    if joint not in THESIS_SETTINGS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    level, clock, samples = THESIS_SETTINGS[joint]
    base = {"level_v": level, "clock_s": clock, "samples": samples}
    base.update({k: v for k, v in overrides.items() if v is not None})
    return ExperimentSettings(joint=joint, **base)


def twin_parameters(twin, joint: str) -> dict:
    """The twin's parameters that bear on the joint's model, read from the compiled MJCF.

    :func:`twin.modelling.joint_parameters.joint_parameters` (motor electrics, gear, total
    inertia at the
    present pose, viscous damping, LuGre levels, pot gain, the identification path's gain
    and saturation) as the JSON-ready dict the record keeps.
    """
    from twin.modelling.joint_parameters import joint_parameters

    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    return joint_parameters(twin, joint).to_dict()


def _prepare(twin, settings: ExperimentSettings) -> None:
    """Lab set-up (§4.5): fixture, joints to mid-range by their servos, then the joint at
    rest at zero drive in the identification mode.

    The fixture goes on first, as on the bench (the axis is turned before the run): a
    servo that had been holding the link against gravity leaves an armature current that,
    once gravity is gone, would set the joint moving just as the record starts.
    """
    host = twin.host
    twin.analog.set_identification(settings.joint, False)
    twin.set_fixture(settings.joint)
    host.stport()
    host.positn([0, 0, 0])
    host.wait(settings.settle_s)
    host.daout(settings.dac_channel, 0)
    twin.analog.set_identification(
        settings.joint,
        True,
        dac_channel=settings.dac_channel,
        gain=settings.identification_gain,
    )
    host.wait(settings.settle_s)


def run_experiment(
    twin,
    settings: ExperimentSettings,
    *,
    progress: Callable[[float, float], None] | None = None,
    restore: bool = True,
    on_start: Callable[[float], None] | None = None,
    excitation: np.ndarray | None = None,
) -> ExperimentRecord:
    """Run SYSID2 on ``twin`` with ``settings``; returns the record (possibly cut short).

    Parameters
    ----------
    twin
        A :class:`twin.Twin` (powered).
    settings
        The run's settings.
    progress
        ``progress(samples_done, samples_requested)`` after every sample.
    restore
        Afterwards put the channel back in servo mode, remove the fixture and restore
        the analog board's rate.
    on_start
        ``on_start(t0)`` as the sweeps start: ``t0`` is the twin's time (s) of the record's
        first sample, the zero of :attr:`ExperimentRecord.times_s`.
    excitation
        DAC codes to play instead of the PRBS (one per sample, ``settings.samples`` of
        them, 12-bit codes; :mod:`identification.input_design`), as SYSID2 plays the
        PRBS; ``settings.level_v`` and ``rotation`` then only label the record.
    """
    if not twin.unit.powered:
        raise ValueError("the controller unit is switched off: call twin.power_on() first")
    joint = settings.joint
    clock_us, interval = clock_timing(settings.clock_s)
    codes = _codes(settings, excitation)
    adc_channel = ARM_POT_CHANNELS[joint]
    dac = settings.dac_channel
    limit = _acting_limit(settings.output_limit_code, twin.arm)
    n = settings.samples

    rate_before = float(twin.analog.rate_hz)
    if settings.analog_rate_hz is not None:
        twin.set_analog_rate(settings.analog_rate_hz)
    _prepare(twin, settings)
    params = twin_parameters(twin, joint)
    date = _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()
    host = twin.host
    period = clock_us * interval * 1e-6
    host.introff()
    host.sttimeb(clock_us)  # the DAC is at 0 since _prepare
    host.daswst(dac, interval, [int(c) for c in codes])
    host.adswst([adc_channel, 999], interval, n, wait=False)
    host.intron()
    if on_start is not None:
        on_start(twin.labmaster.next_event_time())  # both sweeps act first at this clock
    count, stopped = _poll_sweep(host, n, period, limit, progress)
    host.daout(dac, 0)
    host.introff()
    if stopped:
        host.adswab(1)
    outputs = np.asarray(host.ad_buffer()[:count], dtype=np.int32)
    if progress is not None:
        progress(n, n)
    if restore:
        _restore(twin, settings, rate_before)
    return ExperimentRecord(
        joint=joint,
        input_codes=codes[:count],
        output_codes=outputs,
        clock_us=clock_us,
        interval_clocks=interval,
        level_v=float(settings.level_v),
        rotation=int(settings.rotation),
        requested_samples=n,
        output_limit_code=limit,
        stopped_by_limit=stopped,
        dac_channel=dac,
        adc_channel=adc_channel,
        date_utc=date,
        twin_parameters=params,
    )


def end_stop_limit_code(arm) -> int:
    """The largest output limit that still stops a run short of the end stops:
    ``OUTPUT_LIMIT_SHARE`` of what a DC joint's pot reads at its nearer stop (the pots
    read 0 V mid-range and ``pot_span_v`` over the range, ``twin/arm.py``).

    Parameters
    ----------
    arm : twin.arm.Arm
        The plant.

    Returns
    -------
    int
        ADC codes (1843 on the committed MJCF's 20 V pots).
    """
    return int(OUTPUT_LIMIT_SHARE * arm.pot_span_v / 2 * CODES_PER_VOLT)


def _acting_limit(limit: int | None, arm) -> int | None:
    """The output limit that acts: ``limit`` within :func:`end_stop_limit_code` (None:
    no limit, as asked)."""
    return None if limit is None else min(limit, end_stop_limit_code(arm))


def _codes(settings: ExperimentSettings, excitation: np.ndarray | None) -> np.ndarray:
    """The codes the DAC plays: SYSID1's PRBS, or ``excitation`` checked."""
    if excitation is None:
        return prbs_codes(settings.level_v, PERIOD, settings.rotation)[: settings.samples]
    codes = np.asarray(excitation)
    if codes.shape != (settings.samples,) or not np.issubdtype(codes.dtype, np.integer):
        raise ValueError(
            f"the excitation must be {settings.samples} integer DAC codes "
            f"(settings.samples), got shape {codes.shape} of {codes.dtype}"
        )
    return codes.astype(np.int64)  # the host's DASWST checks each code's range


def _poll_sweep(host, n: int, period: float, limit, progress) -> tuple[int, bool]:
    """SYSID2's wait for the sweep: every sample period, the samples so far; stop at the
    first output past ``limit`` (the joint-limit guard of §4.5). Returns the samples kept
    and whether the guard stopped the run."""
    seen = 0
    count = 0
    while count < n:
        host.wait(period)
        count = host.adswab(0)
        if count <= seen:
            continue
        if limit is not None:  # the new samples only (a sample is one code or two)
            for i, code in enumerate(host.ad_buffer(seen, count)):
                if abs(code) > limit:
                    return seen + i + 1, True
        seen = count
        if progress is not None:
            progress(count, n)
    return count, False


def _restore(twin, settings: ExperimentSettings, rate_before: float) -> None:
    """The channel back in servo mode, the fixture off, the board's rate as it was."""
    twin.analog.set_identification(settings.joint, False)
    twin.set_fixture(None)
    if settings.analog_rate_hz is not None:
        twin.set_analog_rate(rate_before)


def restart(
    twin,
    settings: ExperimentSettings,
    delay: int,
    *,
    progress: Callable[[float, float], None] | None = None,
) -> tuple[ExperimentSettings, ExperimentRecord]:
    """SYSID2's "try again" with the PRBS delayed by ``delay`` (1..4094) samples.

    The new rotation is ``(settings.rotation + delay) mod 4095``; the joints are brought
    back to mid-range before the run. Returns the new settings and record.
    """
    if isinstance(delay, bool) or int(delay) != delay or not 1 <= delay <= PERIOD - 1:
        raise ValueError(f"delay must be an integer in 1..{PERIOD - 1}, got {delay!r}")
    new = replace(settings, rotation=(settings.rotation + int(delay)) % PERIOD)
    return new, run_experiment(twin, new, progress=progress)


def run_experiment_with_motion(
    twin,
    settings: ExperimentSettings,
    progress: Callable[[float, float], None] | None,
    rate_hz: float | None,
    *,
    excitation: np.ndarray | None = None,
) -> tuple[ExperimentRecord, ArmMotion | None]:
    """The experiment, with the arm's qpos traced at ``rate_hz`` from its first sample.

    Parameters
    ----------
    twin
        A powered :class:`twin.Twin` (its trace, if any, is replaced).
    settings : ExperimentSettings
        As :func:`run_experiment`.
    progress : callable or None
        As :func:`run_experiment`.
    rate_hz : float or None
        Trace rate (Hz); None for the experiment alone.
    excitation : numpy.ndarray, optional
        As :func:`run_experiment`.

    Returns
    -------
    tuple of ExperimentRecord and ArmMotion or None
        The record and the arm's motion on the record's clock (None without a rate).
    """
    if rate_hz is None:
        return run_experiment(twin, settings, progress=progress, excitation=excitation), None
    starts: list[float] = []

    def on_start(t_first: float) -> None:
        starts.append(t_first)
        twin.start_trace(rate_hz)

    record = run_experiment(
        twin, settings, progress=progress, on_start=on_start, excitation=excitation
    )
    trace = twin.stop_trace()
    last_s = (record.samples - 1) * record.sample_interval_s
    return record, ArmMotion.from_trace(trace, starts[0], starts[0] + last_s)
