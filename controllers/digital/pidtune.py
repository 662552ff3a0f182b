"""A PID tuner to a target phase margin or bandwidth on the identified plant (as ``pidtune``).

MATLAB's ``pidtune`` chooses a crossover and a phase margin (60° by default) and solves for
the gains. Here, on the sampled loop itself (the plant discretised with the zero-order
hold of the DAC, eq. 4.3-1, the law's own ``C(z)`` of :mod:`controllers.digital.pid`):

* the PID's shape is fixed as Ziegler and Nichols' ratio ``Ti = 4 Td`` with the filter
  ``Tf = Td/N``, ``N = 10`` (Åström & Hägglund 2006, §6.2), leaving ``Kp`` and ``Td``;
* at the crossover ωc the loop's phase must be ``−180° + PM``: a root in ``Td``;
  ``Kp`` then makes ``|C P| = 1`` at ωc;
* with a target bandwidth, ωc is that bandwidth; without one, ωc is the largest on a
  grid for which the phase condition has a root, the gain margin is at least
  :data:`MIN_GAIN_MARGIN_DB` and the closed loop is stable (a robust, fast choice).

The result's margins are computed by python-control on the same discrete loop.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import brentq

from controllers.digital.law import check_period
from controllers.digital.pid import PidGains

__all__ = [
    "PidTuning",
    "tune_pid",
    "pid_tf",
    "closed_loop_radius",
    "MIN_GAIN_MARGIN_DB",
    "TI_OVER_TD",
    "FILTER_N",
]

TI_OVER_TD = 4.0
FILTER_N = 10.0
MIN_GAIN_MARGIN_DB = 6.0


@dataclass(frozen=True)
class PidTuning:
    """A tuned PID and the margins of its loop (deg, dB, rad/s)."""

    gains: PidGains
    crossover_rad_s: float
    phase_margin_deg: float
    gain_margin_db: float
    target_phase_margin_deg: float


def _gains(kp: float, td: float) -> PidGains:
    return PidGains(kp=kp, ki=kp / (TI_OVER_TD * td), kd=kp * td, tf_s=td / FILTER_N)


def pid_tf(gains: PidGains, period_s: float) -> control.TransferFunction:
    """The PID law's ``C(z)`` (unsaturated), as python-control's discrete transfer function.

    Parameters
    ----------
    gains
        The PID.
    period_s
        Sample period (s).

    Returns
    -------
    control.TransferFunction
        ``Kp + Ki T z/(z − 1) + b (z − 1)/(z − a)``, ``dt = period_s``.
    """
    t = period_s
    z = control.tf([1, 0], [1], t)
    a = gains.tf_s / (gains.tf_s + t)
    b = gains.kd / (gains.tf_s + t)
    return gains.kp + gains.ki * t * z / (z - 1) + b * (z - 1) / (z - a)


def _pid_response(gains: PidGains, z: np.ndarray, t: float) -> np.ndarray:
    a = gains.tf_s / (gains.tf_s + t)
    b = gains.kd / (gains.tf_s + t)
    return gains.kp + gains.ki * t * z / (z - 1.0) + b * (z - 1.0) / (z - a)


class _Sampled:
    """The ZOH-sampled plant's frequency response, evaluated with numpy."""

    def __init__(self, plant: control.TransferFunction, t: float):
        self.tf = control.c2d(plant, t, "zoh")
        self.num = np.asarray(self.tf.num[0][0], dtype=float)
        self.den = np.asarray(self.tf.den[0][0], dtype=float)
        self.t = t

    def __call__(self, w: np.ndarray) -> np.ndarray:
        z = np.exp(1j * np.asarray(w) * self.t)
        return np.polyval(self.num, z) / np.polyval(self.den, z)

    def loop(self, gains: PidGains, w: np.ndarray) -> np.ndarray:
        z = np.exp(1j * np.asarray(w) * self.t)
        return _pid_response(gains, z, self.t) * self(w)


def _design_at(pd: _Sampled, w: float, pm_deg: float, t: float):
    """Kp and Td meeting the phase at ``w``, or None when no Td does."""
    target = np.exp(-1j * np.deg2rad(-180.0 + pm_deg))
    p_w = complex(pd(np.array([w]))[0])
    z = np.exp(1j * w * t)

    def phase_error(log_td: float) -> float:
        c = complex(_pid_response(_gains(1.0, float(np.exp(log_td))), np.array([z]), t)[0])
        return float(np.angle(c * p_w * target))

    grid = np.linspace(np.log(2.0 * t), np.log(1e3), 80)
    vals = [phase_error(x) for x in grid]
    for lo, hi, f0, f1 in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
        if f0 < 0.0 <= f1 and abs(f1 - f0) < np.pi:
            td = float(np.exp(brentq(phase_error, lo, hi, xtol=1e-10)))
            c = complex(_pid_response(_gains(1.0, td), np.array([z]), t)[0])
            return 1.0 / abs(c * p_w), td
    return None


def _quick_gain_margin_db(pd: _Sampled, gains: PidGains, t: float) -> float:
    """The smallest 1/|L| where the phase crosses −180° on a dense grid (dB)."""
    w = np.geomspace(1e-2, np.pi / t * 0.999, 4000)
    loop = pd.loop(gains, w)
    phase = np.unwrap(np.angle(loop))
    k = np.flatnonzero(np.diff(np.floor((phase + np.pi) / (2 * np.pi))) != 0)
    if k.size == 0:
        return float("inf")
    return float(-20.0 * np.log10(np.max(np.abs(loop[k]))))


def tune_pid(
    plant: control.TransferFunction,
    period_s: float,
    *,
    phase_margin_deg: float = 60.0,
    bandwidth_rad_s: float | None = None,
) -> PidTuning:
    """Tune the PID law on ``plant`` sampled every ``period_s``.

    Parameters
    ----------
    plant
        Continuous plant, armature volts to pot volts (e.g. eqs 5.2-9..11).
    period_s
        Sample period (s).
    phase_margin_deg
        Target phase margin (deg), 20..80.
    bandwidth_rad_s
        Target crossover (rad/s), or None for the largest robust one.

    Returns
    -------
    PidTuning
    """
    t = check_period(period_s)
    if not 20.0 <= phase_margin_deg <= 80.0:
        raise ValueError(f"phase_margin_deg must be in 20..80, got {phase_margin_deg}")
    pd = _Sampled(plant, t)
    if bandwidth_rad_s is not None:
        w = float(bandwidth_rad_s)
        if not 0.0 < w < np.pi / t:
            raise ValueError(f"bandwidth_rad_s must be in (0, {np.pi / t:.4g}) rad/s, got {w}")
        found = _design_at(pd, w, phase_margin_deg, t)
        if found is None:
            raise ValueError(f"no PID of this shape gives {phase_margin_deg:g}° at {w:g} rad/s")
        return _tuning(pd, found, w, phase_margin_deg, t)
    best = None
    for w in np.geomspace(0.2, 0.5 * np.pi / t, 60):
        found = _design_at(pd, float(w), phase_margin_deg, t)
        if found is None:
            continue
        gains = _gains(*found)
        if _quick_gain_margin_db(pd, gains, t) >= MIN_GAIN_MARGIN_DB and _stable(pd, gains, t):
            best = (found, float(w))
    if best is None:
        raise ValueError(f"no crossover gives a {phase_margin_deg:g}° phase margin")
    return _tuning(pd, best[0], best[1], phase_margin_deg, t)


def closed_loop_radius(gains: PidGains, plant: control.TransferFunction, period_s: float) -> float:
    """The largest closed-loop pole magnitude of the PID law on ``plant`` (< 1: stable).

    Parameters
    ----------
    gains
        The PID.
    plant
        Continuous plant, armature V to pot V.
    period_s
        Sample period (s).

    Returns
    -------
    float
        ``max |z|`` over the roots of ``den_C den_P + num_C num_P``.
    """
    return _radius(_Sampled(plant, check_period(period_s)), gains, period_s)


def _stable(pd: _Sampled, gains: PidGains, t: float) -> bool:
    return _radius(pd, gains, t) < 1.0


def _radius(pd: _Sampled, gains: PidGains, t: float) -> float:
    """Closed-loop poles' largest magnitude: roots of den_C den_P + num_C num_P."""
    a = gains.tf_s / (gains.tf_s + t)
    b = gains.kd / (gains.tf_s + t)
    # C(z) = [kp (z-1)(z-a) + ki t z (z-a) + b (z-1)^2] / [(z-1)(z-a)]
    num_c = gains.kp * np.polymul([1, -1], [1, -a]) + gains.ki * t * np.array([1, -a, 0])
    num_c = num_c + b * np.polymul([1, -1], [1, -1])
    den_c = np.polymul([1, -1], [1, -a])
    char = np.polyadd(np.polymul(den_c, pd.den), np.polymul(num_c, pd.num))
    return float(np.max(np.abs(np.roots(char))))


def _tuning(pd: _Sampled, found: tuple[float, float], w: float, pm_deg: float, t: float):
    kp, td = found
    gains = _gains(kp, td)
    with warnings.catch_warnings():  # python-control's note that it used the 'frd' method
        warnings.simplefilter("ignore", UserWarning)
        gm, pm, _, _ = control.margin(pid_tf(gains, t) * pd.tf)
    gm_db = float(20.0 * np.log10(gm)) if np.isfinite(gm) and gm > 0 else float("inf")
    return PidTuning(gains, w, float(pm), gm_db, pm_deg)
