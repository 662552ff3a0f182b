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

Decisions (evidence in docs/thesis-errata.md and the tests):

* The saturation acts *before* the lag network.  Only this order reproduces Table 5.5-5
  (docs/thesis-errata.md#saturation-before-lag; test_loop_sim asserts the figures).
* Dead-space is a static-friction *threshold*: below D the motor gets nothing, above D it gets
  the whole voltage.  A subtractive dead zone (v - D sign v) would lower the saturated ramp
  slope to k(Q - D) and Table 5.2-2's k = slope/Q would not be recovered; Table 5.3-1's Vd is
  likewise "effective input minus Q" with no D term.  The threshold keeps both and still gives
  the steady-state bound D/(A Kb) of eq 5.4-1.
* Where Vd enters.  Fig. 5.3-1 draws Vd at the motor's input; but the Table 5.5-5 steps
  are reproduced only with Vd summed into the saturated amplifier output, *before* the lag
  network (default ``disturbance_at="lag_input"``; the figures both ways are in
  docs/thesis-errata.md#disturbance-before-lag).  In steady state the two places are
  equivalent (Gc(0) = 1), so eqs 5.3-1/5.4-1 are unaffected.  The body has Vd = 0.
* The thesis's compensated simulations are taken as made without dead-space
  (:data:`THESIS_SIM`): with the threshold on, the shoulder and elbow stop short of the
  target and "rise" at 1.9-3 s, far from the table.  Dead-space is switchable
  (``LoopOptions(deadspace=True)``).
* Integration: fixed step ``dt_s`` (default 1 ms); the linear blocks are advanced with their
  exact zero-order-hold transition matrices (the non-linear signals held over a step), so the
  result does not depend on an ODE solver's tolerance and a 10 s step costs ~10^4 scalar
  updates (fast enough for notebook sliders).

Step characteristics (:class:`StepCharacteristics`) are :func:`lab.steptest.step_metrics`
of the simulated output, the one definition the twin's step tests use
(docs/thesis-errata.md#two-step-metrics), with the velocity and acceleration from the
plant's state (exact), not from differencing the output. In an uncompensated step at the
thesis's gains the "linear portion" (velocity within 2 % of its peak) is the saturated
ramp (the amplifier stays saturated beyond 95 % of the step), so slope/Q recovers k
(Table 5.2-2).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import scipy.linalg

from controllers.compensation.plants import JointData
from lab.steptest import StepCharacteristics, step_metrics
from records import Record

__all__ = [
    "LoopOptions",
    "THESIS_SIM",
    "StepResponse",
    "simulate_step",
    "step_settings",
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
    resp.characteristics = step_metrics(
        t,
        cs,
        reference_v=r,
        start_v=0.0,
        kb_v_per_deg=joint.kb_v_per_deg,
        velocity=vs,
        acceleration=acs,
        band_pct=band_pct,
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


def step_settings(
    joint: JointData, step_v: float, gain: float | None, lag: tuple[float, float] | None
) -> tuple[float, float, float]:
    """The amplifier gain and lag network a reference step runs with, checked.

    Parameters
    ----------
    joint
        The joint (its gain and lag unless overridden).
    step_v
        The reference step (V), non-zero and within ±20 V.
    gain
        Amplifier gain A (V/V), > 0; None for the joint's.
    lag
        (T1, T2) of the lag network (s), both >= 0; None for the joint's.

    Returns
    -------
    tuple of float
        A (V/V), T1 (s), T2 (s).
    """
    if not (abs(step_v) > 0 and abs(step_v) <= 20):
        raise ValueError(f"step_v must be non-zero and within +-20 V, got {step_v}")
    a_gain = joint.gain if gain is None else float(gain)
    if not a_gain > 0:
        raise ValueError(f"gain must be > 0, got {a_gain}")
    t1, t2 = (joint.t1_s, joint.t2_s) if lag is None else (float(lag[0]), float(lag[1]))
    if t1 < 0 or t2 < 0:
        raise ValueError(f"lag T1, T2 must be >= 0, got {t1}, {t2}")
    return a_gain, t1, t2


def _loop_blocks(joint, step_v, duration_s, options, gain, lag) -> _LoopBlocks:
    """The arguments checked and the blocks fitted as ``options`` asks."""
    a_gain, t1, t2 = step_settings(joint, step_v, gain, lag)
    if not (0.1 <= duration_s <= 600):
        raise ValueError(f"duration_s must be in [0.1, 600] s, got {duration_s}")
    dt = options.dt_s
    if not (1e-5 <= dt <= 0.01):
        raise ValueError(f"options.dt_s must be in [1e-5, 0.01] s, got {dt}")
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
    # Python lists and floats: a numpy element store per signal per step costs more than
    # the step's arithmetic (the arrays are made from the lists at the end, the same values)
    cs, vs, acs, ss, us, ms = ([0.0] * n for _ in range(6))
    p00, p01, p02 = phi[0].tolist()
    p10, p11, p12 = phi[1].tolist()
    p20, p21, p22 = phi[2].tolist()
    g0, g1, g2 = np.asarray(gam, dtype=float).tolist()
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
    return tuple(np.array(h) for h in (cs, vs, acs, ss, us, ms))
