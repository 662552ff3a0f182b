"""The open-loop step test's one analysis: the saturated ramp and its transient (thesis §5.2,
eq. 5.2-8, eqs. 5.2-9..11, Table 5.2-2).

Driven open loop with the saturation voltage Q, a DC joint's pot rises, after a transient,
as a ramp; its slope over Q is the velocity constant k of Table 5.2-2 (eq. 5.2-8). Both
drivers of the test use this: :func:`lab.characterise.step_test` on the arm itself (what
``tasrobot info`` reports) and :func:`lab.steptest.run_step_test` with ``open_loop`` through
the host door (``tasrobot step --open-loop``). Each driver says from when its ramp is
fitted (its own decision, in its module).

:func:`fit_ramp` is the least-squares line through the ramp; :func:`velocity_constant` is
k = |slope|/|Q|; :func:`fit_transient` fits T3 ≤ T4 of the modified plant
k/(s(T3 s + 1)(T4 s + 1)) to the whole record with k fixed (``scipy.optimize``), through
:func:`step_response`, the plant's exact response to a step from rest,

    y(t) − y(0) = k·Q·[t − (T3 + T4) + (T3² e^(−t/T3) − T4² e^(−t/T4)) / (T3 − T4)].
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.optimize import least_squares

__all__ = [
    "RampFit",
    "Transient",
    "fit_ramp",
    "fit_transient",
    "step_response",
    "velocity_constant",
]


class RampFit(NamedTuple):
    """The least-squares line ``y = slope·t + intercept`` through the ramp (V/s, V) and the
    number of samples it went through (NaN slope and intercept below 2)."""

    slope_v_per_s: float
    intercept_v: float
    samples: int


class Transient(NamedTuple):
    """The fitted transient: T3 ≤ T4 (s), a dead time (s; 0 unless fitted), the rms
    residual of the whole record (V)."""

    t3_s: float
    t4_s: float
    dead_time_s: float
    rms_v: float


def fit_ramp(t: np.ndarray, y: np.ndarray, from_s: float) -> RampFit:
    """The ramp's line through the samples at or after ``from_s``.

    Parameters
    ----------
    t : array
        Times from the step, s.
    y : array
        The pot, V.
    from_s : float
        Where the ramp starts, s.

    Returns
    -------
    RampFit
        Slope (V/s), intercept (V) and the samples used.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    ramp = t >= from_s
    n = int(ramp.sum())
    if n < 2:
        return RampFit(math.nan, math.nan, n)
    slope, intercept = np.polyfit(t[ramp], y[ramp], 1)
    return RampFit(float(slope), float(intercept), n)


def velocity_constant(slope_v_per_s: float, q_v: float) -> float:
    """Table 5.2-2's k = |ramp slope| / |Q|, V/s per V (NaN when Q is 0 or the slope
    is not finite).

    Parameters
    ----------
    slope_v_per_s : float
        The ramp's slope, V/s.
    q_v : float
        The saturation voltage the joint was driven with, V.

    Returns
    -------
    float
        k, 1/s.
    """
    if q_v == 0 or not math.isfinite(slope_v_per_s):
        return math.nan
    return abs(slope_v_per_s) / abs(q_v)


def step_response(t: np.ndarray, k: float, q: float, t3: float, t4: float) -> np.ndarray:
    """Exact response of k/(s(T3 s+1)(T4 s+1)) to a step of height q, from rest at t = 0.

    Parameters
    ----------
    t : array
        Times from the step, s.
    k : float
        Velocity constant, 1/s.
    q : float
        Step height, V.
    t3, t4 : float
        Time constants, s (> 0).

    Returns
    -------
    array
        The output's change since the step, V.
    """
    t = np.asarray(t, dtype=float)
    if t3 <= 0 or t4 <= 0:
        raise ValueError(f"time constants must be positive, got T3={t3}, T4={t4}")
    if abs(t3 - t4) < 1e-9 * max(t3, t4):
        tau = 0.5 * (t3 + t4)
        shape = t - 2 * tau + (t + 2 * tau) * np.exp(-t / tau)
    else:
        shape = t - (t3 + t4) + (t3**2 * np.exp(-t / t3) - t4**2 * np.exp(-t / t4)) / (t3 - t4)
    return k * q * shape


def fit_transient(
    t: np.ndarray, y: np.ndarray, q_v: float, ramp: RampFit, *, fit_dead_time: bool = False
) -> Transient:
    """T3 ≤ T4 (and optionally a dead time) of the whole record with k fixed at the ramp's.

    Parameters
    ----------
    t, y : array
        As for `fit_ramp`.
    q_v : float
        The drive, V.
    ramp : RampFit
        The ramp's line (its asymptote crosses ``y[0]`` at T3 + T4: the start).
    fit_dead_time : bool
        Fit a dead time (0..0.2 s) too.

    Returns
    -------
    Transient
        T3, T4, the dead time (s) and the rms residual (V).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    slope = ramp.slope_v_per_s
    k = slope / q_v
    t_sum = max((y[0] - ramp.intercept_v) / slope, 1e-3)
    dy = y - y[0]

    def resid(p: np.ndarray) -> np.ndarray:
        td = p[2] if fit_dead_time else 0.0
        return step_response(np.maximum(t - td, 0.0), k, q_v, p[0], p[1]) - dy

    x0 = [0.3 * t_sum, 0.7 * t_sum] + ([0.1 * t_sum] if fit_dead_time else [])
    lo_b = [1e-4, 1e-4] + ([0.0] if fit_dead_time else [])
    hi_b = [1.0, 1.0] + ([0.2] if fit_dead_time else [])
    fit = least_squares(resid, x0=x0, bounds=(lo_b, hi_b), x_scale=0.01)
    t3, t4 = sorted(float(x) for x in fit.x[:2])
    td = float(fit.x[2]) if fit_dead_time else 0.0
    return Transient(t3, t4, td, float(np.sqrt(np.mean(fit.fun**2))))
