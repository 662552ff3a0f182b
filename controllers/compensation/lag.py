"""Phase-lag compensator design and evaluation (thesis §5.5, Table 5.5-4; eq 4.1-1).

Network: Gc(s) = (T1 s + 1)/(T2 s + 1) with T2 > T1 (the circuit of eq 3.1a-2,
-(s R C1 + 1)/(s R C2 + 1), with its inversion absorbed by the loop wiring).

Classical lag procedure (:func:`design_lag`), for loop L = A·Gc·G and a target phase margin:

1. Choose the new gain crossover ωc where the uncompensated phase leaves the target margin
   plus the lag's own phase at ωc.
2. Put the zero ``zero_ratio`` times below ωc (T1 = zero_ratio/ωc; the textbook's decade,
   zero_ratio = 10, by default).
3. Choose T2 so that |A Gc(jωc) G(jωc)| = 1 exactly:
   1 + (ωc T2)² = |A G(jωc)|² (1 + zero_ratio²).

Instead of the textbook's 5-12° allowance for the lag's phase in step 1, ωc is found with
``brentq`` so that the *exact* phase margin of the resulting loop equals the target (the
lag's phase at ωc is -atan(zero_ratio) + atan(ωc T2), included exactly).  The result is
checked with :func:`controllers.compensation.analysis.exact_margins`.

:func:`evaluate_lag` evaluates any candidate (T1, T2): exact and asymptotic margins and the
non-linear step characteristics from :mod:`controllers.compensation.loop_sim`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from scipy.optimize import brentq

from controllers.compensation.analysis import Margins, asymptotic_margins, exact_margins, joint_loop
from controllers.compensation.loop_sim import THESIS_SIM, LoopOptions, simulate_step
from controllers.compensation.plants import JointData
from lab.steptest import StepCharacteristics
from records import Record

__all__ = ["LagTimes", "LagDesign", "LagEvaluation", "design_lag", "evaluate_lag"]


@dataclass(frozen=True)
class LagTimes(Record):
    """A lag network's time constants, s (their JSON keys the thesis's names T1, T2)."""

    t1_s: float
    t2_s: float

    json_rename = MappingProxyType({"t1_s": "T1", "t2_s": "T2"})


@dataclass(frozen=True)
class LagDesign(LagTimes):
    """A designed lag network and the margins it gives."""

    gain: float
    target_pm_deg: float
    crossover_rad_s: float
    margins: Margins


@dataclass(frozen=True)
class LagEvaluation(LagTimes):
    """Margins (exact and the thesis's asymptotic reading) and the non-linear step."""

    gain: float
    exact: Margins
    asymptotic: Margins
    step: StepCharacteristics


def _plant_response(joint: JointData, gain: float, w: float) -> complex:
    s = 1j * w
    p, q = joint.quadratic()
    return gain * joint.k / (s * (p * s * s + q * s + 1))


def design_lag(
    joint: JointData,
    target_pm_deg: float,
    *,
    gain: float | None = None,
    zero_ratio: float = 10.0,
) -> LagDesign:
    """(T1, T2) giving the loop A·Gc·G an exact phase margin of ``target_pm_deg``.

    Raises ``ValueError`` when the target is outside 1..89° or not reachable by a lag network
    at this gain (the plant's phase never leaves enough margin where |A G| > 1).
    """
    if not (1.0 <= target_pm_deg <= 89.0):
        raise ValueError(f"target_pm_deg must be in [1, 89] degrees, got {target_pm_deg}")
    if not (1.0 < zero_ratio <= 100.0):
        raise ValueError(f"zero_ratio must be in (1, 100], got {zero_ratio}")
    a = joint.gain if gain is None else float(gain)
    if not a > 0:
        raise ValueError(f"gain must be > 0, got {a}")

    def t2_at(w: float) -> float:
        mag = abs(_plant_response(joint, a, w))
        return math.sqrt(max(mag**2 * (1 + zero_ratio**2) - 1.0, 0.0)) / w

    def pm_at(w: float) -> float:
        g = _plant_response(joint, a, w)
        ph = math.degrees(np.angle(g))
        if ph > 0:
            ph -= 360.0
        lag_phase = math.degrees(math.atan(zero_ratio) - math.atan(w * t2_at(w)))
        return 180.0 + ph + lag_phase - target_pm_deg

    # crossover must lie where |A G| > 1 (a lag network only attenuates)
    uncomp = exact_margins(joint_loop(joint, gain=a, compensated=False))
    w_hi = uncomp.gain_crossover_rad_s
    if not math.isfinite(w_hi):
        raise ValueError("the uncompensated loop has no gain crossover")
    ws = np.logspace(math.log10(w_hi) - 4, math.log10(w_hi) - 1e-6, 600)
    vals = np.array([pm_at(w) for w in ws])
    idx = np.nonzero((vals[:-1] > 0) & (vals[1:] <= 0))[0]
    if idx.size == 0:
        if uncomp.phase_margin_deg >= target_pm_deg:
            raise ValueError(
                f"target_pm_deg={target_pm_deg} is already met without a lag network at gain "
                f"{a} (uncompensated PM {uncomp.phase_margin_deg:.1f} deg)"
            )
        best = float(np.max(vals) + target_pm_deg)
        raise ValueError(
            f"target_pm_deg={target_pm_deg} not reachable with a lag network at gain {a} "
            f"(best about {best:.1f} deg)"
        )
    i = int(idx[-1])
    wc = float(brentq(pm_at, ws[i], ws[i + 1], xtol=1e-12))
    t1 = zero_ratio / wc
    t2 = t2_at(wc)
    margins = exact_margins(joint_loop(joint, gain=a, lag=(t1, t2)))
    return LagDesign(t1, t2, a, float(target_pm_deg), wc, margins)


def evaluate_lag(
    joint: JointData,
    t1_s: float,
    t2_s: float,
    *,
    gain: float | None = None,
    step_v: float = 5.0,
    duration_s: float = 8.0,
    options: LoopOptions = THESIS_SIM,
) -> LagEvaluation:
    """Margins and non-linear step characteristics of a candidate network (T1, T2)."""
    if t1_s < 0 or t2_s < 0:
        raise ValueError(f"T1 and T2 must be >= 0, got T1={t1_s}, T2={t2_s}")
    a = joint.gain if gain is None else float(gain)
    loop = joint_loop(joint, gain=a, lag=(t1_s, t2_s))
    step = simulate_step(
        joint, step_v, duration_s=duration_s, options=options, gain=a, lag=(t1_s, t2_s)
    ).characteristics
    return LagEvaluation(t1_s, t2_s, a, exact_margins(loop), asymptotic_margins(loop), step)
