"""Closed-loop simulation of a DC joint with its non-linearities (thesis §4.1 Fig. 4.1-4, §5.2-5.5).

Block diagram simulated (per DC joint; all signals in volts)::

    r ─(+)─ e ─ A ─ sat[Q-, Q+] ─ s ─(+)─ w ─ Gc(s) ─ u ─(+)─ v ─ dead-space(D) ─ m ─ G(s) ─┬─ c
        │-                             Vd (lag_input)       Vd (motor_input)                     │
        └─────────────────────────────────────────────────────────────────────────────────────┘

    e = r - c                                   (5.2-1)
    s = clip(A e, Q-, Q+)                       (5.2-2, Table 5.2-2, asymmetric)
    w = s + Vd            (disturbance_at = "lag_input", default)
    u = Gc(s) w,  Gc(s) = (T1 s + 1)/(T2 s + 1) (4.1-1, Table 5.5-4)
    v = u  (+ Vd instead, with disturbance_at = "motor_input", Fig. 5.3-1)
    m = v if |v| > D else 0                     (dead-space, Table 5.4-1; off by default)
    C(s) = G(s) M(s),  G(s) = k/(s(Ta s+1)(Tb s+1))   (5.2-5, 5.2-9..11)

Decisions (evidence in docs/thesis-notes.md and the tests):

* The saturation acts *before* the lag network.  Only this order reproduces Table 5.5-5
  (docs/thesis-notes.md#saturation-before-lag; test_loop_sim asserts the figures).
* Dead-space is a static-friction *threshold*: below D the motor gets nothing, above D it gets
  the whole voltage.  A subtractive dead zone (v - D sign v) would lower the saturated ramp
  slope to k(Q - D) and Table 5.2-2's k = slope/Q would not be recovered; Table 5.3-1's Vd is
  likewise "effective input minus Q" with no D term.  The threshold keeps both and still gives
  the steady-state bound D/(A Kb) of eq 5.4-1.
* Where Vd enters.  Fig. 5.3-1 draws Vd at the motor's input; but the Table 5.5-5 steps
  are reproduced only with Vd summed into the saturated amplifier output, *before* the lag
  network (default ``disturbance_at="lag_input"``; the figures both ways are in
  docs/thesis-notes.md#disturbance-before-lag).  In steady state the two places are
  equivalent (Gc(0) = 1), so eqs 5.3-1/5.4-1 are unaffected.  The body has Vd = 0.
* The thesis's compensated simulations are taken as made without dead-space
  (:data:`THESIS_SIM`): with the threshold on, the shoulder and elbow stop short of the
  target and "rise" at 1.9-3 s, far from the table.  Dead-space is switchable
  (``LoopOptions(deadspace=True)``).
* Integration: fixed step ``dt_s`` (default 1 ms); the linear blocks are advanced with their
  exact zero-order-hold transition matrices (the non-linear signals held over a step), so the
  result does not depend on an ODE solver's tolerance and a 10 s step costs ~10^4 scalar
  updates (fast enough for notebook sliders).

Step characteristics (:class:`StepCharacteristics`), for a step of size R from c = 0:

* overshoot_pct = 100 (max c - R)/R (negative if the target is never reached, as the
  thesis's measured body step, Table 5.5-6: -1.0 %).
* rise_time_s = first time c reaches R ("first reaching the target",
  docs/thesis-notes.md#rise-time), linearly interpolated between samples; if it never does, the time
  of the response's peak.
* oscillation_time_s ("transient oscillation time"): from the rise time to the last time the
  output is outside a band of +-``band_pct`` (default 0.2 %) of R about its final value; 0 if
  it never leaves the band after rising.  The final value is the mean over the last 5 % of the
  run.  The thesis does not define it; this is the time spent oscillating about the target
  after first reaching it.  The band was chosen against Table 5.5-5
  (docs/thesis-notes.md#oscillation-time; ``test_loop_sim`` asserts the figures).
* peak_velocity_deg_s, acceleration_deg_s2 (max of d²c/dt² in the direction of the step) and
  retardation_deg_s2 (max of the deceleration, reported positive), all converted from V to
  degrees with Kb (Table 5.4-1, 20 V / range); "%/SEC" in Tables 5.5-3/5.5-5 means °/s.
  Derivatives come from the plant's state (exact), not from differencing the output.
* ramp_slope_v_per_s: Table 5.2-1's "linear portion slope": the least-squares slope of c over
  the contiguous stretch around the velocity peak where dc/dt stays within 2 % of that peak.
  In an uncompensated step at the thesis's gains that stretch is the saturated ramp (the
  amplifier stays saturated beyond 95 % of the step), so slope/Q recovers k (Table 5.2-2).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import NamedTuple

import numpy as np
import scipy.linalg

from controllers.plants import JointData
from twin.records import Record

__all__ = [
    "LoopOptions",
    "THESIS_SIM",
    "StepCharacteristics",
    "StepResponse",
    "simulate_step",
    "characterise",
]


@dataclass(frozen=True)
class LoopOptions:
    """Which non-linearities are active, and the integration step."""

    saturation: bool = True
    deadspace: bool = False
    disturbance: bool = True
    disturbance_at: str = "lag_input"
    compensated: bool = True
    dt_s: float = 1e-3

    def __post_init__(self) -> None:
        if self.disturbance_at not in ("lag_input", "motor_input"):
            raise ValueError(
                f"disturbance_at must be 'lag_input' or 'motor_input', got {self.disturbance_at!r}"
            )


#: Configuration that reproduces the thesis's simulated Table 5.5-5 (see module docstring).
THESIS_SIM = LoopOptions()


@dataclass(frozen=True)
class StepCharacteristics:
    """The thesis's step characteristics (Tables 5.5-3, 5.5-5), units in the names."""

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

    def to_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}


@dataclass
class StepResponse(Record):
    """Time histories of one simulated step (volts; velocity/acceleration in V/s, V/s²)."""

    t: np.ndarray
    r: np.ndarray
    c: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    s: np.ndarray
    u: np.ndarray
    m: np.ndarray
    characteristics: StepCharacteristics = field(init=False)

    json_omit = ("r", "velocity", "acceleration", "s", "m")
    json_lists = ("t", "c", "u")


def _zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    n = a.shape[0]
    big = np.zeros((n + 1, n + 1))
    big[:n, :n] = a * dt
    big[:n, n] = b * dt
    e = scipy.linalg.expm(big)
    return e[:n, :n], e[:n, n]


def _plant_matrices(k: float, p: float, q: float) -> tuple[np.ndarray, np.ndarray]:
    """States x = (c, dc/dt, d2c/dt2) of p c3 + q c2 + c1 = k m (p = Ta Tb, q = Ta + Tb)."""
    if p > 0:
        a = np.array([[0, 1, 0], [0, 0, 1], [0, -1 / p, -q / p]], dtype=float)
        b = np.array([0, 0, k / p], dtype=float)
    else:
        if q <= 0:
            raise ValueError("the plant needs at least one time constant > 0")
        a = np.array([[0, 1, 0], [0, -1 / q, 0], [0, 0, 0]], dtype=float)
        b = np.array([0, k / q, 0], dtype=float)
    return a, b


def simulate_step(
    joint: JointData,
    step_v: float = 5.0,
    *,
    duration_s: float = 8.0,
    options: LoopOptions = THESIS_SIM,
    gain: float | None = None,
    lag: tuple[float, float] | None = None,
    band_pct: float = 0.2,
    progress: Callable[[float], None] | None = None,
) -> StepResponse:
    """Simulate a reference step of ``step_v`` volts applied at t = 0 from rest at c = 0.

    ``gain`` and ``lag`` = (T1, T2) override the joint's; ``options.compensated = False``
    removes the lag network.  ``progress`` is called with the fraction done (every 10 %).
    """
    loop = _loop_blocks(joint, step_v, duration_s, options, gain, lag)
    ap, bp = _plant_matrices(joint.k, *joint.quadratic())
    phi, gam = _zoh(ap, bp, options.dt_s)
    n = int(round(duration_s / options.dt_s)) + 1
    t = np.arange(n) * options.dt_s
    r = float(step_v)
    cs, vs, acs, ss, us, ms = _run_loop(loop, phi, gam, r, n, progress)
    resp = StepResponse(t=t, r=np.full(n, r), c=cs, velocity=vs, acceleration=acs, s=ss, u=us, m=ms)
    resp.characteristics = characterise(
        t, cs, r, joint.kb_v_per_deg, velocity=vs, acceleration=acs, band_pct=band_pct
    )
    return resp


class _LoopBlocks(NamedTuple):
    """The loop's blocks other than the plant, discretised: amplifier gain A and
    saturations, the lag network's update (state pole ``lphi``, input ``lgam``, direct
    share ``ld`` = T1/T2), the disturbance voltage at the lag's input or at the motor, and
    the dead-space."""

    gain: float
    sat_pos_v: float
    sat_neg_v: float
    lphi: float
    lgam: float
    ld: float
    vd_lag_v: float
    vd_motor_v: float
    deadspace_v: float


def _loop_blocks(joint, step_v, duration_s, options, gain, lag) -> _LoopBlocks:
    """The arguments checked and the blocks fitted as ``options`` asks."""
    if not (abs(step_v) > 0 and abs(step_v) <= 20):
        raise ValueError(f"step_v must be non-zero and within +-20 V, got {step_v}")
    if not (0.1 <= duration_s <= 600):
        raise ValueError(f"duration_s must be in [0.1, 600] s, got {duration_s}")
    dt = options.dt_s
    if not (1e-5 <= dt <= 0.01):
        raise ValueError(f"options.dt_s must be in [1e-5, 0.01] s, got {dt}")
    a_gain = joint.gain if gain is None else float(gain)
    if not a_gain > 0:
        raise ValueError(f"gain must be > 0, got {a_gain}")
    t1, t2 = (joint.t1_s, joint.t2_s) if lag is None else (float(lag[0]), float(lag[1]))
    if t1 < 0 or t2 < 0:
        raise ValueError(f"lag T1, T2 must be >= 0, got {t1}, {t2}")
    if not options.compensated:
        t1 = t2 = 0.0
    # lag network: x' = (s - x)/T2, u = (T1/T2) s + (1 - T1/T2) x
    if t2 > 0:
        lphi = math.exp(-dt / t2)
        lgam = 1.0 - lphi
        ld = t1 / t2
    else:
        lphi, lgam, ld = 0.0, 0.0, 1.0
    qp, qn = (joint.sat_pos_v, joint.sat_neg_v) if options.saturation else (math.inf, -math.inf)
    vd = (joint.vd_pos_v if step_v > 0 else joint.vd_neg_v) if options.disturbance else 0.0
    vd_lag, vd_motor = (vd, 0.0) if options.disturbance_at == "lag_input" else (0.0, vd)
    dz = joint.deadspace_v if options.deadspace else 0.0
    return _LoopBlocks(a_gain, qp, qn, lphi, lgam, ld, vd_lag, vd_motor, dz)


def _run_loop(loop: _LoopBlocks, phi, gam, r: float, n: int, progress):
    """``n`` steps of the discretised loop from rest; the c, c', c'', s, u, m histories."""
    a_gain, qp, qn, lphi, lgam, ld, vd_lag, vd_motor, dz = loop
    cs, vs, acs, ss, us, ms = (np.empty(n) for _ in range(6))
    p00, p01, p02 = phi[0]
    p10, p11, p12 = phi[1]
    p20, p21, p22 = phi[2]
    g0, g1, g2 = gam
    x0 = x1 = x2 = 0.0
    xl = 0.0
    tick = max(1, n // 10)
    for i in range(n):
        e = r - x0
        s = a_gain * e
        if s > qp:
            s = qp
        elif s < qn:
            s = qn
        w = s + vd_lag
        u = ld * w + (1.0 - ld) * xl
        v = u + vd_motor
        m = v if abs(v) > dz else 0.0
        cs[i], vs[i], acs[i], ss[i], us[i], ms[i] = x0, x1, x2, s, u, m
        x0, x1, x2 = (
            p00 * x0 + p01 * x1 + p02 * x2 + g0 * m,
            p10 * x0 + p11 * x1 + p12 * x2 + g1 * m,
            p20 * x0 + p21 * x1 + p22 * x2 + g2 * m,
        )
        xl = lphi * xl + lgam * w
        if progress is not None and i % tick == 0:
            progress(i / n)
    if progress is not None:
        progress(1.0)
    return cs, vs, acs, ss, us, ms


def _smoothed_derivatives(
    t: np.ndarray, c: np.ndarray, smooth_s: float
) -> tuple[np.ndarray, np.ndarray]:
    from scipy.signal import savgol_filter

    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        raise ValueError("t must be increasing")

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
        return float("nan")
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


def characterise(
    t: np.ndarray,
    c: np.ndarray,
    step_v: float,
    kb_v_per_deg: float,
    *,
    velocity: np.ndarray | None = None,
    acceleration: np.ndarray | None = None,
    band_pct: float = 0.2,
    smooth_s: float = 0.03,
) -> StepCharacteristics:
    """Step characteristics of a response ``c`` (V) to a step ``step_v`` from c(0) (see module doc).

    Works on any sampled response (model or twin); without ``velocity``/``acceleration`` the
    derivatives come from Savitzky-Golay filters (quadratic; window ``smooth_s`` seconds for the
    velocity, three times that for the acceleration), so the 1-LSB steps of ADC-sampled data
    (twin) do not dominate them.  Default 0.03 s, chosen on the model's own steps sampled
    like the twin's (5 ms, 12-bit codes): peak velocity within 2 %, acceleration and
    retardation within 20 % of the exact values; a 0.1 s window halves the brief
    acceleration peak, 0.02 s lets the quantisation noise through.
    """
    t = np.asarray(t, dtype=float)
    c = np.asarray(c, dtype=float)
    if t.ndim != 1 or t.shape != c.shape or t.size < 5:
        raise ValueError("t and c must be 1-D arrays of the same length (>= 5 samples)")
    if step_v == 0:
        raise ValueError("step_v must be non-zero")
    if not kb_v_per_deg > 0:
        raise ValueError(f"kb_v_per_deg must be > 0, got {kb_v_per_deg}")
    if not 0 < band_pct < 50:
        raise ValueError(f"band_pct must be in (0, 50), got {band_pct}")
    if not smooth_s > 0:
        raise ValueError(f"smooth_s must be > 0, got {smooth_s}")
    sgn = 1.0 if step_v > 0 else -1.0
    y = sgn * (c - c[0])  # normalised so the step is positive
    big_r = abs(step_v)
    if velocity is None or acceleration is None:
        v_est, a_est = _smoothed_derivatives(t, c, smooth_s)
        velocity = v_est if velocity is None else velocity
        acceleration = a_est if acceleration is None else acceleration
    vel = sgn * np.asarray(velocity, dtype=float)
    acc = sgn * np.asarray(acceleration, dtype=float)

    peak_idx = int(np.argmax(y))
    overshoot = 100.0 * (y[peak_idx] - big_r) / big_r
    reached = np.nonzero(y >= big_r)[0]
    rise_idx = int(reached[0]) if reached.size else peak_idx
    rise_time = float(t[rise_idx] - t[0])
    if reached.size and rise_idx > 0 and y[rise_idx] > y[rise_idx - 1]:
        # linear interpolation of the crossing between samples
        frac = (big_r - y[rise_idx - 1]) / (y[rise_idx] - y[rise_idx - 1])
        rise_time = float(t[rise_idx - 1] + frac * (t[rise_idx] - t[rise_idx - 1]) - t[0])

    tail = max(1, int(0.05 * y.size))
    final = float(np.mean(y[-tail:]))
    band = band_pct / 100.0 * big_r
    outside = np.nonzero(np.abs(y[rise_idx:] - final) > band)[0]
    osc = float(t[rise_idx + outside[-1]] - t[rise_idx]) if outside.size else 0.0

    slope = _linear_portion_slope(t, y, vel)

    kb = kb_v_per_deg
    return StepCharacteristics(
        step_v=float(step_v),
        overshoot_pct=float(overshoot),
        rise_time_s=rise_time,
        oscillation_time_s=osc,
        peak_velocity_deg_s=float(np.max(vel)) / kb,
        acceleration_deg_s2=float(np.max(acc)) / kb,
        retardation_deg_s2=float(-np.min(acc)) / kb,
        final_value_v=sgn * final + float(c[0]),
        steady_state_error_deg=(big_r - final) / kb,
        ramp_slope_v_per_s=sgn * slope,
    )
