"""The thesis's joint step test, run on the twin through its host door (thesis §5.2, §5.3, §5.5).

Closed loop (Tables 5.2-1, 5.5-5, 5.5-6): the joint rests at a 0 V reference, the host
samples the arm pot with an A/D sweep (Lab-pac STTIMEB/ADSWST/INTRON), steps the
reference to ``volts`` with POSITN and records the response. Open loop (the saturated
ramp of §5.2, eq. 5.2-8): the joint's channel is put in identification mode (feedback
opened, lag bypassed, drive from Lab Master DAC 0 through the identification gain) and
the DAC is set so that the power stage saturates; the host polls the sweep as SYSID2
does and stops the drive before the pot passes ``limit_v`` (the joint-limit guard of
§4.5).

Measured figures (host data only, plus the two lab constants the experimenter knows:
the pot's V/rad and a meter on the power stage). Closed loop, the step's characteristics
are :func:`step_metrics` of the host's samples, the one definition the model's
simulated steps (``controllers.compensation.loop_sim``) and the twin's design steps
(``controllers.compensation.steps_on_twin``) use too
(docs/thesis-errata.md#two-step-metrics): the step
``S`` is the reference minus the pot reading just before the step (a joint held against
gravity or dead-space does not start exactly at 0 V); overshoot against the reference
(negative when the response never reaches it, as Table 5.5-6's body); rise time at the
interpolated first crossing of the reference; steady-state error and ``settled`` over the
last ``final_window_s``; the transient oscillation time. With dead-space and the lag
network's memory a joint can stick, break free and stick again (stick-slip hunting) for a
few seconds, so give the run enough ``duration_s`` (10 s) for a final value; a run too
short to settle (the body is the slowest to rise) reports ``settled=False``: its
overshoot and steady-state error describe a joint still moving, not the step response.

* ``ramp_slope_v_per_s``: closed loop, Table 5.2-1's "linear portion slope"
  (:func:`step_metrics`). Open loop: the least-squares slope of the pot from 0.15 s after
  the drive starts to the end of the run (:func:`lab.open_loop.fit_ramp`, the open-loop
  step test's one analysis, shared with :func:`lab.characterise.step_test`).
* ``saturation_v``: the saturating amplifier's output as a meter on the board reads it
  (the largest magnitude seen, sampled every 20 ms), the Q of eq. 5.2-8; with the open-
  loop slope it gives the velocity constant ``k = slope/Q`` (Table 5.2-2).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import ClassVar, NamedTuple

import numpy as np

# imported with the module, not inside a (paced) run: scipy.signal is slow to load
from scipy.signal import savgol_filter

from lab.open_loop import fit_ramp, velocity_constant
from records import Record
from thesis import DC_JOINTS
from twin.labmaster import ARM_POT_CHANNELS, CODES_PER_VOLT

__all__ = [
    "StepCharacteristics",
    "StepTestResult",
    "log_step_test",
    "run_step_test",
    "step_metrics",
]

#: A closed-loop run has settled when the pot moves by at most this share of the step
#: (peak to peak, %) over the final window; otherwise the overshoot and steady-state
#: error are not results yet (the run was too short) and ``settled`` is False.
SETTLED_CHANGE_PCT = 2.0
#: The final value is the mean over this last stretch of a run (s).
FINAL_WINDOW_S = 0.5
#: Half-width of the band about the final value that ends the transient oscillation time
#: (% of the step; docs/thesis-errata.md#oscillation-time).
BAND_PCT = 0.2
#: Smoothing (s) of the sampled velocity on which the ramp's "linear portion" is found.
RAMP_SMOOTH_S = 0.1
#: Open loop: the ramp is fitted from this long after the drive starts to the end of the
#: run (s; this driver's setting, as `tasrobot step --open-loop` has always reported it;
#: the arm-side driver, lab.characterise, fits from 0.5 s).
OPEN_LOOP_RAMP_FROM_S = 0.15


@dataclass
class StepTestResult(Record):
    """Outcome of one step test (units in the names; time series for plots)."""

    joint: str
    volts: float
    open_loop: bool
    fixture: bool
    gain: float
    lag_s: tuple[float, float]
    overshoot_pct: float
    rise_time_s: float | None
    steady_state_error_deg: float
    ramp_slope_v_per_s: float
    saturation_v: float
    velocity_constant: float
    sample_period_s: float
    times_s: list[float] = field(repr=False)
    pot_v: list[float] = field(repr=False)
    reference_v: float = 0.0
    settled: bool = True
    final_change_pct: float = 0.0

    #: The twin's time at the step (s): ``times_s`` count from it.
    step_time_s: float = 0.0
    #: The pot just before the step (V; closed loop), the reading the step is measured from.
    start_v: float = math.nan
    #: Transient oscillation time (s; closed loop, :func:`step_metrics`).
    oscillation_time_s: float = math.nan
    #: The pot reached the reference (closed loop; else ``rise_time_s`` is its peak's time).
    reached: bool = True

    json_lists = ("lag_s",)
    #: The time series, left out of a summary (``to_dict(omit=StepTestResult.SERIES)``).
    SERIES: ClassVar[tuple[str, ...]] = ("times_s", "pot_v")


class _Run(NamedTuple):
    """What one run measures: the joint, the step or drive, the loop, the fixture."""

    joint: str
    volts: float
    open_loop: bool
    fixture: bool
    final_window_s: float


class _Timing(NamedTuple):
    """The sweep's length and clock, the rest before the step and the host's polling."""

    duration_s: float
    sample_clock_us: int
    rest_s: float
    poll_s: float


def run_step_test(
    twin=None,
    *,
    joint: str = "body",
    volts: float = 5.0,
    gain: float | None = None,
    lag_s: tuple[float, float] | None = None,
    fixture: bool = False,
    open_loop: bool = False,
    duration_s: float = 6.0,
    sample_clock_us: int = 5000,
    final_window_s: float = FINAL_WINDOW_S,
    limit_v: float = 8.0,
    trace_rate_hz: float | None = None,
    progress: Callable[[float], None] | None = None,
    hold_codes: dict[str, int] | None = None,
    rest_s: float = 0.5,
    from_rest: bool = False,
    poll_s: float = 0.02,
    start_v: float = 0.0,
) -> StepTestResult:
    """Run the step test of §5.2/§5.5 on ``twin`` (a fresh default :class:`Twin` if None).

    Parameters
    ----------
    joint
        ``body``, ``shoulder`` or ``elbow``.
    volts
        Reference step (closed loop, |volts| <= 9.99) or DAC drive voltage (open loop).
    gain, lag_s
        Board components to fit before the test (amplifier gain A; lag ``(T1, T2)`` s).
    fixture
        Mount the joint in the §4.5 fixture (no gravity about its axis).
    open_loop
        Saturated ramp instead of the closed-loop step.
    duration_s
        Recording length after the step (s), 0.5..60.
    sample_clock_us
        A/D sweep clock (µs, 1,000..32,767), one sample per clock.
    trace_rate_hz
        Record the twin's trace at this rate (for Rerun), or None.
    progress
        Called with the fraction done (0..1) while the run proceeds.
    hold_codes, rest_s
        POSITN codes of the other DC joints, held throughout (default 0), and the rest
        before the step (s): §5.6 steps the body with the arm at a chosen inertia.
    from_rest, poll_s
        Closed loop: the reference is the pot at rest plus ``volts`` (not ``volts``
        itself); the host polls the sweep every ``poll_s`` s.
    start_v
        The joint's reference during the rest (V, default 0: mid-range). Closed loop: the
        step goes from it to ``start_v + volts`` (steps from points along the range); open
        loop: the drive starts from the pot there (within ``limit_v``).
    """
    _check_arguments(joint, volts, duration_s, limit_v)
    _check_start(start_v, volts, open_loop, limit_v)
    volts = float(volts)
    if twin is None:
        from twin.system import Twin

        twin = Twin()
    j = DC_JOINTS.index(joint)
    ch = _fit_components(twin, joint, gain, lag_s, fixture)
    if trace_rate_hz is not None:
        twin.start_trace(trace_rate_hz)
    rest = _rest_codes(joint, hold_codes)
    rest[j] = round(float(start_v) * CODES_PER_VOLT)
    timing = _Timing(duration_s, sample_clock_us, rest_s, poll_s)
    sweep = _Sweep(twin, ch, ARM_POT_CHANNELS[joint], timing, progress, rest)
    if open_loop:
        start_code, t_step = 0, _drive_open_loop(twin, sweep, j, volts, limit_v)
        cmd_code = 0
    else:
        start_code, t_step, cmd_code = _step_closed_loop(twin.host, sweep, j, volts, from_rest)
    twin.host.introff()
    if trace_rate_hz is not None:
        twin.stop_trace()

    run = _Run(joint, volts, open_loop, fixture, final_window_s)
    return _analyse(twin, sweep, ch, run, start_code, t_step, cmd_code)


def _check_start(start_v: float, volts: float, open_loop: bool, limit_v: float) -> None:
    if not open_loop and not abs(float(start_v) + float(volts)) <= 9.99:
        raise ValueError(f"start_v + volts must be within ±9.99 V, got {start_v} + {volts}")
    if open_loop and not abs(float(start_v)) < limit_v:
        raise ValueError(f"start_v must be within ±limit_v ({limit_v} V), got {start_v}")


def _rest_codes(joint: str, hold_codes: dict[str, int] | None) -> list[int]:
    rest = [0, 0, 0]
    for name, code in (hold_codes or {}).items():
        if name == joint or name not in DC_JOINTS:
            raise ValueError(f"hold_codes names the other DC joints, got {name!r}")
        rest[DC_JOINTS.index(name)] = int(code)
    return rest


def _analyse(twin, sweep, ch, run: _Run, start_code, t_step, cmd_code) -> StepTestResult:
    """The host's samples on the step's time axis, their metrics, the result."""
    open_loop = run.open_loop
    j = DC_JOINTS.index(run.joint)
    codes = np.array(twin.host.ad_buffer(), dtype=float)
    pot = codes / CODES_PER_VOLT
    origin = twin.labmaster.clock_origin_s
    times = origin + sweep.period_s * np.arange(1, codes.size + 1) - t_step
    reference = cmd_code / CODES_PER_VOLT if not open_loop else 0.0
    m = None
    if not open_loop:
        kb_v_per_deg = twin.arm.pot_v_per_rad(j) * math.pi / 180.0
        m = step_metrics(
            times,
            pot,
            reference_v=reference,
            start_v=start_code / CODES_PER_VOLT,
            kb_v_per_deg=kb_v_per_deg,
            final_window_s=run.final_window_s,
        )
    res = _result(run, ch, sweep, m, times, pot, reference, t_step)
    if not open_loop:
        res.start_v = start_code / CODES_PER_VOLT
    return res


def _result(run: _Run, ch, sweep, m, times, pot, reference, t_step) -> StepTestResult:
    """The result record; ``m`` the closed loop's characteristics (None: the open-loop
    ramp, the one analysis of :mod:`lab.open_loop` from :data:`OPEN_LOOP_RAMP_FROM_S`,
    eq. 5.2-8)."""
    q = sweep.armature_peak
    open_loop = run.open_loop
    if m is not None:
        slope = m.ramp_slope_v_per_s
    else:
        slope = fit_ramp(times, pot, OPEN_LOOP_RAMP_FROM_S).slope_v_per_s
    return StepTestResult(
        joint=run.joint,
        volts=run.volts,
        open_loop=open_loop,
        fixture=run.fixture,
        gain=ch.gain if not open_loop else ch.identification_gain,
        lag_s=(ch.lag_zero_s, ch.lag_pole_s),
        overshoot_pct=m.overshoot_pct if m is not None else math.nan,
        rise_time_s=m.rise_time_s if m is not None else None,
        steady_state_error_deg=m.steady_state_error_deg if m is not None else math.nan,
        ramp_slope_v_per_s=slope,
        saturation_v=q,
        velocity_constant=velocity_constant(slope, q),
        sample_period_s=sweep.period_s,
        times_s=times.tolist(),
        pot_v=pot.tolist(),
        reference_v=reference,
        settled=m.settled if m is not None else True,
        final_change_pct=m.final_change_pct if m is not None else 0.0,
        step_time_s=float(t_step),
        oscillation_time_s=m.oscillation_time_s if m is not None else math.nan,
        reached=m.reached if m is not None else True,
    )


def _check_arguments(joint: str, volts: float, duration_s: float, limit_v: float) -> None:
    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    volts = float(volts)
    if not (0.0 < abs(volts) <= 9.99) or round(abs(volts) * CODES_PER_VOLT) < 1:
        raise ValueError(
            f"volts must be at least one DAC code ({1 / CODES_PER_VOLT * 1e3:.2f} mV) and "
            f"within ±9.99 V, got {volts}"
        )
    if not 0.5 <= duration_s <= 60.0:
        raise ValueError(f"duration_s must be in 0.5..60 s, got {duration_s}")
    if not 0.0 < limit_v < 10.0:
        raise ValueError(f"limit_v must be in (0, 10) V, got {limit_v}")


def _fit_components(twin, joint: str, gain, lag_s, fixture: bool):
    """The experimenter's preparation: gain and lag fitted on the joint's channel, the
    fixture mounted or not. Returns the channel."""
    ch = twin.analog.channel(DC_JOINTS.index(joint))
    if gain is not None:
        ch.set_gain(gain)
    if lag_s is not None:
        if len(lag_s) != 2:
            raise ValueError(f"lag_s must be (T1, T2) in s, got {lag_s!r}")
        ch.set_lag(*lag_s)
    twin.set_fixture(joint if fixture else None)
    return ch


class _Sweep:
    """The host's A/D sweep of one pot channel (STTIMEB, INTRON, ADSWST, polled with
    ADSWAB every 20 ms), after the arm has rested 0.5 s at a 0 V reference; it keeps the
    power stage's largest output as a meter on the board would."""

    def __init__(self, twin, ch, channel: int, timing: _Timing, progress, rest):
        self.host, self.ch, self.channel, self.progress = twin.host, ch, channel, progress
        self.rest, self.poll_s = rest, timing.poll_s
        self.host.stport()
        self.host.positn(list(rest))
        self.host.wait(timing.rest_s)
        self.period_s = timing.sample_clock_us * 1e-6
        self.n = max(2, int(round(timing.duration_s / self.period_s)))
        self.host.sttimeb(timing.sample_clock_us)
        self.host.intron()
        self.armature_peak = 0.0

    def start(self) -> float:
        """ADSWST without waiting; the host's time at the start (the step's time)."""
        self.host.adswst([self.channel], 1, self.n, wait=False)
        return self.host.now

    def poll_until(self, done: Callable[[], bool]) -> None:
        host = self.host
        while not done():
            host.wait(self.poll_s)
            self.armature_peak = max(self.armature_peak, abs(self.ch.amplified_v))
            if self.progress is not None:
                self.progress(min(1.0, len(host.ad_buffer()) / self.n))


def _drive_open_loop(twin, sweep: _Sweep, j: int, volts: float, limit_v: float) -> float:
    """The saturated ramp: DAC 0 drives the channel's identification path until the sweep
    is full or the pot passes ``limit_v``. Returns the step's time."""
    host = twin.host
    ch_dac = 0
    twin.analog.set_identification(j, True, dac_channel=ch_dac)
    t_step = sweep.start()
    code = round(volts * CODES_PER_VOLT)
    host.daout(ch_dac, max(-2048, min(2047, code)))

    def finished() -> bool:
        count = host.adswab(0)
        buf = host.ad_buffer()
        if buf and abs(buf[-1]) / CODES_PER_VOLT > limit_v:
            return True
        return count >= sweep.n

    sweep.poll_until(finished)
    host.daout(ch_dac, 0)
    host.adswab(1)
    twin.analog.set_identification(j, False)
    return t_step


def _step_closed_loop(host, sweep: _Sweep, j: int, volts: float, from_rest: bool):
    """The reference step with POSITN (the other joints held at their rest codes). Returns
    the pot code just before it, the step's time and the joint's new code."""
    start_code = host.adin(sweep.channel)
    t_step = sweep.start()
    cmd = list(sweep.rest)
    if from_rest:
        cmd[j] = round(start_code / CODES_PER_VOLT * CODES_PER_VOLT + volts * CODES_PER_VOLT)
    else:
        cmd[j] = sweep.rest[j] + round(volts * CODES_PER_VOLT)
    host.positn(cmd)
    sweep.poll_until(lambda: host.adswab(0) >= sweep.n)
    return start_code, t_step, cmd[j]


@dataclass(frozen=True)
class StepCharacteristics(Record):
    """A step response's characteristics (Tables 5.2-1, 5.5-3, 5.5-5, 5.5-6; definitions in
    :func:`step_metrics`), units in the names."""

    step_v: float
    overshoot_pct: float
    rise_time_s: float
    oscillation_time_s: float
    peak_velocity_deg_s: float
    acceleration_deg_s2: float
    retardation_deg_s2: float
    final_value_v: float
    steady_state_error_deg: float
    ramp_slope_v_per_s: float
    #: The response reached the reference (else ``rise_time_s`` is the time of its peak).
    reached: bool = True
    #: Peak-to-peak change over the final window, % of the step.
    final_change_pct: float = 0.0
    #: ``final_change_pct`` at most :data:`SETTLED_CHANGE_PCT`.
    settled: bool = True

    json_none_for_nan = True


def step_metrics(
    times_s,
    response_v,
    *,
    reference_v: float,
    start_v: float | None = None,
    kb_v_per_deg: float,
    final_window_s: float = FINAL_WINDOW_S,
    band_pct: float = BAND_PCT,
    velocity=None,
    acceleration=None,
    smooth_s: float = 0.03,
) -> StepCharacteristics:
    """The one definition of a step response's characteristics (model or twin, §5.2, §5.5).

    ``times_s`` count from the step (the reference changes at t = 0), ``response_v`` is
    the joint's pot (or the model's output) at those times, ``start_v`` the response just
    before the step (default the first sample). The step is ``S = reference_v - start_v``
    and ``y = sign(S)·(response - start_v)`` the response in the step's direction:

    * overshoot_pct = 100 (max y - |S|)/|S|: measured against the reference, not the final
      value, so a response that stops short is negative (Table 5.5-6's body, -1.0 %;
      Table 5.2-1's "-0 %"; docs/thesis-errata.md#two-step-metrics).
    * rise_time_s: the first time the response reaches the reference, the crossing
      interpolated linearly between samples (the tables were read off plotted curves,
      docs/thesis-errata.md#rise-time); a response that never reaches it gives the time of
      its peak (``reached`` False; Table 5.5-6's body has a rise time).
    * final_value_v: the mean response over the last ``final_window_s`` (0.5 s);
      steady_state_error_deg = (reference - final value)/Kb (§5.3, §5.4); the run has
      ``settled`` when the response moved by at most :data:`SETTLED_CHANGE_PCT` % of the
      step (peak to peak, ``final_change_pct``) in that window.
    * oscillation_time_s ("transient oscillation time", Tables 5.5-3/5/6): from the rise
      time to the last sample outside ±``band_pct`` % of the step about the final value;
      0 if it never leaves the band (docs/thesis-errata.md#oscillation-time).
    * peak_velocity_deg_s, acceleration_deg_s2, retardation_deg_s2: the largest velocity,
      acceleration and deceleration in the step's direction, in degrees via Kb ("%/SEC"
      in Tables 5.5-3/5.5-5 is °/s). ``velocity``/``acceleration`` (V/s, V/s²) are used
      when given (a model's exact states); otherwise Savitzky-Golay derivatives
      (quadratic, window ``smooth_s`` for the velocity and three times it for the
      acceleration), so the 1-LSB steps of ADC samples do not dominate them.
    * ramp_slope_v_per_s: Table 5.2-1's "linear portion slope", the least-squares slope
      of the response over the contiguous stretch around the velocity peak where the
      velocity stays within 2 % of that peak; without a given ``velocity`` that stretch
      is found on the velocity smoothed over :data:`RAMP_SMOOTH_S` (0.1 s), since the
      quantisation noise of a 0.03 s derivative of ADC samples exceeds 2 % of a slow
      joint's ramp.
    """
    t, c = _checked_series(times_s, response_v, kb_v_per_deg, band_pct, smooth_s)
    start = float(c[0]) if start_v is None else float(start_v)
    step = float(reference_v) - start
    if step == 0:
        raise ValueError("the reference must differ from the start")
    sgn = 1.0 if step > 0 else -1.0
    size = abs(step)
    y = sgn * (c - start)
    vel, acc, ramp_vel = (sgn * d for d in _derivatives(t, c, velocity, acceleration, smooth_s))
    peak_i = int(np.argmax(y))
    rise, rise_i, reached = _rise(t, y, size, peak_i)
    tail = t >= t[-1] - final_window_s
    final = float(np.mean(y[tail]))
    final_change = float(np.ptp(y[tail])) / size * 100.0
    outside = np.nonzero(np.abs(y[rise_i:] - final) > band_pct / 100.0 * size)[0]
    osc = max(0.0, float(t[rise_i + outside[-1]]) - rise) if outside.size else 0.0
    kb = float(kb_v_per_deg)
    return StepCharacteristics(
        step_v=step,
        overshoot_pct=float(100.0 * (y[peak_i] - size) / size),
        rise_time_s=rise,
        oscillation_time_s=osc,
        peak_velocity_deg_s=float(np.max(vel)) / kb,
        acceleration_deg_s2=float(np.max(acc)) / kb,
        retardation_deg_s2=float(-np.min(acc)) / kb,
        final_value_v=start + sgn * final,
        steady_state_error_deg=(float(reference_v) - (start + sgn * final)) / kb,
        ramp_slope_v_per_s=sgn * _linear_portion_slope(t, y, ramp_vel),
        reached=reached,
        final_change_pct=final_change,
        settled=final_change <= SETTLED_CHANGE_PCT,
    )


def _checked_series(times_s, response_v, kb_v_per_deg, band_pct, smooth_s):
    t = np.asarray(times_s, dtype=float)
    c = np.asarray(response_v, dtype=float)
    if t.ndim != 1 or t.shape != c.shape or t.size < 5:
        raise ValueError("times and response must be 1-D arrays of the same length (>= 5)")
    if not kb_v_per_deg > 0:
        raise ValueError(f"kb_v_per_deg must be > 0, got {kb_v_per_deg}")
    if not 0 < band_pct < 50:
        raise ValueError(f"band_pct must be in (0, 50), got {band_pct}")
    if not smooth_s > 0:
        raise ValueError(f"smooth_s must be > 0, got {smooth_s}")
    return t, c


def _rise(t: np.ndarray, y: np.ndarray, size: float, peak_i: int) -> tuple[float, int, bool]:
    """Rise time (crossing interpolated between samples, from t = 0), the first sample at
    or past the target, and whether it was reached; the peak's when it never is."""
    reached = np.nonzero(y >= size)[0]
    if not reached.size:
        return float(t[peak_i]), peak_i, False
    i = int(reached[0])
    if i == 0 or not y[i] > y[i - 1]:
        return float(t[i]), i, True
    frac = (size - y[i - 1]) / (y[i] - y[i - 1])
    return float(t[i - 1] + frac * (t[i] - t[i - 1])), i, True


def _derivatives(t, c, velocity, acceleration, smooth_s: float):
    """Velocity, acceleration (given or smoothed) and the velocity the ramp's linear
    portion is found on (given, or smoothed over :data:`RAMP_SMOOTH_S`)."""
    ramp_vel = velocity
    if velocity is None:
        ramp_vel = _smoothed_derivatives(t, c, RAMP_SMOOTH_S)[0]
    if velocity is None or acceleration is None:
        v_est, a_est = _smoothed_derivatives(t, c, smooth_s)
        velocity = v_est if velocity is None else velocity
        acceleration = a_est if acceleration is None else acceleration
    return (
        np.asarray(velocity, dtype=float),
        np.asarray(acceleration, dtype=float),
        np.asarray(ramp_vel, dtype=float),
    )


def _smoothed_derivatives(t: np.ndarray, c: np.ndarray, smooth_s: float):
    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        raise ValueError("times must be increasing")

    def window(seconds: float) -> int:
        win = max(5, int(round(seconds / dt)) | 1)  # odd, at least 5 samples
        return min(win, c.size if c.size % 2 else c.size - 1)

    vel = savgol_filter(c, window(smooth_s), 2, deriv=1, delta=dt)
    acc = savgol_filter(c, window(3 * smooth_s), 2, deriv=2, delta=dt)
    return vel, acc


def _linear_portion_slope(t: np.ndarray, y: np.ndarray, vel: np.ndarray) -> float:
    """Least-squares slope of y over the contiguous run around the velocity peak where the
    velocity stays within 2 % of that peak (the "linear portion" of Table 5.2-1)."""
    i_pk = int(np.argmax(vel))
    v_pk = float(vel[i_pk])
    if not v_pk > 0:
        return math.nan
    ok = vel >= 0.98 * v_pk
    lo = i_pk
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    hi = i_pk
    while hi < ok.size - 1 and ok[hi + 1]:
        hi += 1
    if hi - lo < 2:
        return v_pk
    return float(np.polyfit(t[lo : hi + 1], y[lo : hi + 1], 1)[0])


def log_step_test(rec, twin, result: StepTestResult) -> None:
    """Log a step test run with a trace (``trace_rate_hz``) into a ``viz.recording.Recording``
    or a live view: the 3D arm, the twin's trace, and the host's ADC samples of the pot on
    the trace's time axis (the result's times count from the step)."""
    from twin.trace import qpos_of

    trace = twin.trace
    rec.log_arm(twin.arm.model, trace.times, qpos_of(trace, twin.arm.nq))
    rec.trace("twin", trace)
    t_adc = [t + result.step_time_s for t in result.times_s]
    rec.series(f"step/{result.joint}/pot_v", t_adc, result.pot_v, name="pot (ADC)")
