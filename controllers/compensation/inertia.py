"""Effects of the variation of effective inertia on the body joint (thesis §5.6).

Models: the body's pulse transfer functions identified at minimum and maximum moment of
inertia, eqs 5.6-1 and 5.6-2 (T = 0.05 s), scaled by 1/16 to armature-voltage plants (see
:mod:`controllers.compensation.plants`).  As in the thesis, the loop is simulated in discrete time:
the lag
network designed for the body (Table 5.5-4) is discretised by the bilinear (Tustin) transform
at the same sample time::

    e_k = r - y_k
    s_k = clip(A e_k, Q-, Q+)               (saturation before the lag, as in loop_sim)
    u_k = Gc(z) s_k,  Gc(z) = Gc(s) at s = (2/T)(z - 1)/(z + 1)
    y   = G(z) u                            (5.6-1 / 5.6-2, relative degree 1)

Decision: the min-inertia model has a pole at z = -0.077 (no continuous-time ZOH
equivalent), so no continuous simulation is attempted; this matches the thesis's "the step
responses in discrete-time were then simulated".  The nominal body plant (eq 5.2-9) is
included for reference, sampled with a zero-order hold at the same T.

:func:`inertia_comparison` runs the compensated and the uncompensated loop on both models and
reports how much overshoot and rise time change between them (§5.6's claim: the compensator
reduces the effect of the inertia variation).

Decision (how "vary less" is measured): overshoot by its change in percentage points, rise
time by its change *relative to the mean rise time*.  Evidence: the rise time of a +5 V step
is dominated by the saturated ramp (slope k·Q, and k differs between the two models), and
the compensated loop is slower overall, so the absolute changes are nearly equal while the
relative ones are not (the figures: docs/thesis-errata.md#inertia-variation).  The measured
numbers are in the report, not hidden: :meth:`InertiaComparison.to_dict` gives all three
measures.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from controllers.compensation.loop_sim import step_settings
from controllers.compensation.plants import (
    SECTION_5_6_SAMPLE_TIME_S,
    JointData,
    body_inertia_pulse_tf,
    lag_tf,
    thesis_joint,
)
from lab.steptest import StepCharacteristics, step_metrics
from records import Record

if TYPE_CHECKING:  # imported where a transfer function is made: it is slow to load
    import control

__all__ = [
    "discrete_lag",
    "discrete_plant",
    "simulate_discrete_step",
    "InertiaComparison",
    "inertia_comparison",
    "step_variation",
    "claim_holds",
]


def discrete_lag(t1_s: float, t2_s: float, dt_s: float = SECTION_5_6_SAMPLE_TIME_S):
    """Gc(z) from Gc(s) = (T1 s + 1)/(T2 s + 1) by the bilinear (Tustin) transform."""
    if not dt_s > 0:
        raise ValueError(f"dt_s must be > 0, got {dt_s}")
    import control

    return control.sample_system(lag_tf(t1_s, t2_s), dt_s, method="bilinear")


def discrete_plant(which: str, joint: JointData | None = None) -> control.TransferFunction:
    """The body plant at T = 0.05 s: ``which`` = "min", "max" (eqs 5.6-1/2) or "nominal"
    (eq 5.2-9 or ``joint``'s plant, ZOH-sampled)."""
    import control

    if which == "nominal":
        j = joint if joint is not None else thesis_joint("body")
        return control.sample_system(j.plant(), SECTION_5_6_SAMPLE_TIME_S, method="zoh")
    return body_inertia_pulse_tf(which)


def _ss(sys: control.TransferFunction) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    import control

    s = control.tf2ss(sys)
    return (
        np.asarray(s.A, dtype=float),
        np.asarray(s.B, dtype=float).ravel(),
        np.asarray(s.C, dtype=float).ravel(),
        float(np.asarray(s.D).ravel()[0]),
    )


def simulate_discrete_step(
    plant_z: control.TransferFunction,
    joint: JointData,
    *,
    step_v: float = 5.0,
    duration_s: float = 8.0,
    compensated: bool = True,
    gain: float | None = None,
    lag: tuple[float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray, StepCharacteristics]:
    """Discrete-time closed-loop step on ``plant_z``; returns (t, y, characteristics)."""
    dt = float(plant_z.dt)
    if not dt > 0:
        raise ValueError("plant_z must be discrete-time (dt > 0)")
    a, t1, t2 = step_settings(joint, step_v, gain, lag)
    pa, pb, pc, pd = _ss(plant_z)
    if abs(pd) > 1e-12:
        raise ValueError("plant_z must be strictly proper (relative degree >= 1)")
    if compensated:
        la, lb, lc, ld = _ss(discrete_lag(t1, t2, dt))
    else:
        la, lb, lc, ld = np.zeros((1, 1)), np.zeros(1), np.zeros(1), 1.0
    n = int(round(duration_s / dt)) + 1
    x = np.zeros(pa.shape[0])
    xl = np.zeros(la.shape[0])
    y = np.empty(n)
    for i in range(n):
        y[i] = pc @ x
        s = float(np.clip(a * (step_v - y[i]), joint.sat_neg_v, joint.sat_pos_v))
        u = float(lc @ xl) + ld * s
        x = pa @ x + pb * u
        xl = la @ xl + lb * s
    t = np.arange(n) * dt
    kb = joint.kb_v_per_deg
    return t, y, step_metrics(t, y, reference_v=step_v, start_v=0.0, kb_v_per_deg=kb)


def step_variation(a: StepCharacteristics, b: StepCharacteristics) -> dict[str, float]:
    """Overshoot change (percentage points), rise-time change (s) and relative rise-time
    change (|Δ| / mean rise time) between two steps."""
    d_rise = abs(b.rise_time_s - a.rise_time_s)
    mean_rise = 0.5 * (a.rise_time_s + b.rise_time_s)
    return {
        "overshoot_pct": abs(b.overshoot_pct - a.overshoot_pct),
        "rise_time_s": d_rise,
        "rise_time_rel": d_rise / mean_rise if mean_rise > 0 else float("inf"),
    }


def claim_holds(compensated: dict[str, float], uncompensated: dict[str, float]) -> bool:
    """§5.6's claim on two :func:`step_variation` results (decision in the module doc)."""
    return (
        compensated["overshoot_pct"] < uncompensated["overshoot_pct"]
        and compensated["rise_time_rel"] < uncompensated["rise_time_rel"]
    )


@dataclass(frozen=True)
class InertiaComparison(Record):
    """Steps on the min/max-inertia models, compensated and uncompensated."""

    compensated: dict[str, StepCharacteristics]
    uncompensated: dict[str, StepCharacteristics]

    def variation(self, which: str) -> dict[str, float]:
        """Change between the min- and max-inertia steps (see :func:`step_variation`)."""
        if which not in ("compensated", "uncompensated"):
            raise ValueError(f"which must be 'compensated' or 'uncompensated', got {which!r}")
        d = self.compensated if which == "compensated" else self.uncompensated
        return step_variation(d["min"], d["max"])

    @property
    def compensator_reduces_variation(self) -> bool:
        """§5.6's claim: overshoot and (relative) rise-time variation smaller compensated."""
        return claim_holds(self.variation("compensated"), self.variation("uncompensated"))

    @property
    def variations(self) -> dict[str, dict[str, float]]:
        """:meth:`variation` of both, compensated first (the JSON's ``variation``)."""
        return {w: self.variation(w) for w in ("compensated", "uncompensated")}

    derived = ("variations", "compensator_reduces_variation")
    json_rename = {"variations": "variation"}


def inertia_comparison(
    joint: JointData | None = None,
    *,
    step_v: float = 5.0,
    duration_s: float = 8.0,
    progress: Callable[[float], None] | None = None,
) -> InertiaComparison:
    """§5.6 comparison on the body: min/max inertia × compensated/uncompensated (+ nominal)."""
    j = joint if joint is not None else thesis_joint("body")
    comp: dict[str, StepCharacteristics] = {}
    unc: dict[str, StepCharacteristics] = {}
    cases = ("min", "max", "nominal")
    for i, which in enumerate(cases):
        plant = discrete_plant(which, j)
        comp[which] = simulate_discrete_step(
            plant, j, step_v=step_v, duration_s=duration_s, compensated=True
        )[2]
        unc[which] = simulate_discrete_step(
            plant, j, step_v=step_v, duration_s=duration_s, compensated=False
        )[2]
        if progress is not None:
            progress((i + 1) / len(cases))
    return InertiaComparison(comp, unc)
