"""Measuring a DC joint of the twin the thesis's way (§4.5, §5.2, §5.4, Tables 5.2-2, 5.4-1).

Three bench experiments on an `twin.arm.Arm`, each with the joint in the identification
fixture of §4.5 (its axis vertical, so gravity exerts no torque about it) and the other
joints left at the home pose:

Step test (§5.2, Table 5.2-2)
    The armature is driven open loop with the amplifier's saturation voltage Q from rest
    near the low end of the range. After the transient the pot voltage rises as a ramp;
    its slope divided by Q is the velocity constant k (V/s per V). The transient is fitted
    to the exact step response of the modified plant k/(s(T3 s + 1)(T4 s + 1)) (eqs
    5.2-9..11) with k fixed at the ramp value; T3 ≤ T4 is reported. The analysis is the
    open-loop step test's one (:mod:`lab.open_loop`), shared with the host-door driver
    of :mod:`lab.steptest`.
Dead-space (§5.4, Table 5.4-1)
    At several positions over the range the voltage is ramped slowly from 0 in each
    direction until the joint breaks away; the largest magnitude is the dead-space voltage
    D ("the maximum magnitude ... is adopted as the model parameter", §5.4).
Feedback constant (Table 5.4-1)
    The pot voltage at the two ends of the range divided by the range, V/rad.
Gravity (§5.3, Table 5.3-1)
    The equivalent disturbance voltage of gravity at the home pose in the normal
    orientation: gravity torque over the motor's stall torque per volt N·Kt/R.

Decisions (thesis ambiguous):
    * Q is the positive saturation of Table 5.2-2 (the thesis divides the ramp slope by
      the saturation it drove with; the positive values reproduce its k exactly).
    * The ramp is fitted from 0.5 s after the step (≥ 5 (T3 + T4) for every joint) to the
      end of the run; the transient fit uses the whole run, with k fixed at the ramp's
      value. `fit_step` can add a dead time for records that need one; the thesis's form
      (no dead time) is the default and is what `tasrobot info` reports.
    * Breakaway is the voltage at which the joint has moved 0.1° from where it rested
      (the LuGre pre-sliding displacement is below 0.01°), ramping at 4 V/s; the inductive
      current lag at that rate is below 0.1 V.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

import thesis
from lab.open_loop import fit_ramp, fit_transient, step_response, velocity_constant
from records import Record
from twin.arm import DC_JOINTS, Arm

__all__ = [
    "JointMeasurement",
    "StepTest",
    "THESIS",
    "THESIS_STEP_VOLTAGE",
    "breakaway_voltages",
    "feedback_constant",
    "fit_step",
    "gravity_voltage",
    "measure_all",
    "measure_joint",
    "step_response",
    "step_test",
]

#: Saturation voltages Q the thesis drove its step tests with (Table 5.2-2, positive): the
#: analog board's default positive saturations. An experiment setting, not a model parameter.
THESIS_STEP_VOLTAGE: dict[str, float] = {j: thesis.SATURATION_V[j].pos for j in DC_JOINTS}

#: The thesis's figures for each joint, as reference columns and test oracles only:
#: k and T3, T4 from eqs 5.2-9..11; D from Table 5.4-1; pot gain 20 V over the range
#: (Table 5.4-1, the body's corrected 20/270 V/deg: docs/thesis-errata.md#kb-body).
THESIS: dict[str, dict[str, float]] = {
    j: {
        "k": thesis.PLANTS[j].k,
        "T3": thesis.PLANTS[j].t3_s,
        "T4": thesis.PLANTS[j].t4_s,
        "breakaway_v_max": thesis.DEAD_SPACE[j].deadspace_v,
        "pot_v_per_deg": thesis.DEAD_SPACE[j].kb_v_per_deg,
    }
    for j in DC_JOINTS
}

_RAMP_START_S = 0.5
_START_FRACTION = 0.1  # start 10 % of the range above the low stop
_BREAKAWAY_RATE_V_PER_S = 4.0
_BREAKAWAY_MOVE_RAD = np.radians(0.1)
_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0

Progress = Callable[[int], None]


@dataclass
class StepTest:
    """Result of one open-loop step test (§5.2)."""

    joint: str
    voltage_v: float
    t_s: np.ndarray = field(repr=False)
    pot_v: np.ndarray = field(repr=False)
    ramp_slope_v_per_s: float
    k: float
    T3: float
    T4: float
    dead_time_s: float
    fit_rms_v: float


def _check_joint(joint: str) -> int:
    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    return DC_JOINTS.index(joint)


def _drive(arm: Arm, i: int, v: float) -> None:
    volts = [0.0, 0.0, 0.0]
    volts[i] = v
    arm.set_armature_voltages(*volts)


def _place(arm: Arm, joint: str, q: float) -> None:
    """Home pose, joint at q, fixture on, settled for 50 ms at 0 V."""
    arm.reset("home")
    arm.set_joint_angles({joint: q})
    arm.set_fixture(joint)
    arm.step(int(round(0.05 / arm.dt)))


def fit_step(
    t: np.ndarray, y: np.ndarray, q_v: float, *, fit_dead_time: bool = False
) -> tuple[float, float, float, float, float, float]:
    """Fit a step-test record with the open-loop analysis (:mod:`lab.open_loop`): the ramp
    from 0.5 s, k = slope/Q, then T3 ≤ T4 of the transient.

    Parameters
    ----------
    t, y, q_v, fit_dead_time
        As for :func:`lab.open_loop.fit_transient`.

    Returns
    -------
    tuple
        (slope V/s, k 1/s, T3 s, T4 s, dead time s (0 unless ``fit_dead_time``), rms
        residual V).
    """
    ramp = fit_ramp(t, y, _RAMP_START_S)
    if ramp.samples < 50:
        raise ValueError("record too short for a ramp fit: need 50 samples after 0.5 s")
    tr = fit_transient(t, y, q_v, ramp, fit_dead_time=fit_dead_time)
    k = velocity_constant(ramp.slope_v_per_s, q_v)
    return ramp.slope_v_per_s, k, tr.t3_s, tr.t4_s, tr.dead_time_s, tr.rms_v


def step_test(
    arm: Arm,
    joint: str,
    voltage_v: float | None = None,
    duration_s: float = 2.0,
    fit_dead_time: bool = False,
) -> StepTest:
    """Drive ``joint`` with ``voltage_v`` (default Table 5.2-2) from rest; fit k, T3, T4.

    Parameters
    ----------
    arm : Arm
        The arm (left in the fixture, at rest).
    joint : str
        ``body``, ``shoulder`` or ``elbow``.
    voltage_v : float, optional
        The drive Q, V (magnitude 1 V up to the drive's rail, the MJCF's ``ctrlrange``).
    duration_s : float
        Longest record, s (0.8..10; the run stops short of the far end stop).
    fit_dead_time : bool
        Fit a dead time too.

    Returns
    -------
    StepTest
        The record and its ramp slope (V/s), k (1/s), T3, T4 (s), dead time (s), rms (V).
    """
    i = _check_joint(joint)
    q_v = THESIS_STEP_VOLTAGE[joint] if voltage_v is None else float(voltage_v)
    v_lo, v_hi = arm.voltage_range(i)
    rail = v_hi if q_v > 0 else -v_lo
    if not 1.0 <= abs(q_v) <= rail:
        raise ValueError(f"voltage_v must have magnitude in [1, {rail:g}] V, got {q_v}")
    if not 0.8 <= duration_s <= 10.0:
        raise ValueError(f"duration_s must be in [0.8, 10] s, got {duration_s}")
    lo, hi = arm.joint_range(joint)
    frac = _START_FRACTION if q_v > 0 else 1 - _START_FRACTION
    _place(arm, joint, lo + frac * (hi - lo))
    n = int(round(duration_s / arm.dt))
    stop_v = 8.0 * np.sign(q_v)  # stop short of the far end stop (pot ±10 V)
    t = np.empty(n + 1)
    y = np.empty(n + 1)
    t0 = arm.time
    t[0], y[0] = 0.0, arm.pot_voltage(i)
    _drive(arm, i, q_v)
    m = arm.record_pot(i, t, y, t0, stop_v)  # until y passes stop_v or fills
    _drive(arm, i, 0.0)
    t, y = t[: m + 1], y[: m + 1]
    slope, k, t3, t4, td, rms = fit_step(t, y, q_v, fit_dead_time=fit_dead_time)
    return StepTest(joint, q_v, t, y, slope, k, t3, t4, td, rms)


def breakaway_voltages(
    arm: Arm,
    joint: str,
    positions: int = 9,
    progress: Progress | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Breakaway voltage at ``positions`` points over the range, each direction.

    Returns (positions_rad, positive_v, negative_v); the voltages are magnitudes, NaN where
    the joint did not move within the rails.
    """
    i = _check_joint(joint)
    if not 2 <= positions <= 200:
        raise ValueError(f"positions must be in [2, 200], got {positions}")
    lo, hi = arm.joint_range(joint)
    # golden-ratio spacing over the middle 80 % of the range, sorted: no two runs with
    # different counts share a regular grid, and any stretch of the range gets samples
    frac = np.sort(np.mod((np.arange(positions) + 0.5) * _GOLDEN, 1.0))
    qs = lo + (0.1 + 0.8 * frac) * (hi - lo)
    v_max = arm.voltage_range(i)[1]
    dv = _BREAKAWAY_RATE_V_PER_S * arm.dt
    n_max = int(v_max / dv) + 1
    out = {1: np.full(positions, np.nan), -1: np.full(positions, np.nan)}
    for p, q in enumerate(qs):
        _place(arm, joint, float(q))
        placed = arm.snapshot()  # both directions start from the one placement
        for sign in (1, -1):
            arm.restore(placed)
            s = arm.ramp_until_moved(i, sign, dv, n_max, float(_BREAKAWAY_MOVE_RAD))
            if s is not None:
                out[sign][p] = s * dv
            _drive(arm, i, 0.0)
        if progress is not None:
            progress(1)
    return qs, out[1], out[-1]


def feedback_constant(arm: Arm, joint: str) -> float:
    """Pot voltage across the full range divided by the range, V/rad (Table 5.4-1)."""
    i = _check_joint(joint)
    lo, hi = arm.joint_range(joint)
    arm.reset("home")
    arm.set_joint_angles({joint: lo})
    v_lo = arm.pot_voltage(i)
    arm.set_joint_angles({joint: hi})
    v_hi = arm.pot_voltage(i)
    return (v_hi - v_lo) / (hi - lo)


def gravity_voltage(arm: Arm, joint: str) -> float:
    """Armature voltage whose stall torque equals the gravity torque on ``joint``, V: the
    equivalent disturbance voltage Vd of Fig. 4.1-4 and §5.3, at the arm's present pose
    (:meth:`twin.arm.Arm.gravity_voltage`; 0 in the fixture).

    Parameters
    ----------
    arm : Arm
        The arm, at the pose to evaluate.
    joint : str
        ``body``, ``shoulder`` or ``elbow``.

    Returns
    -------
    float
        Vd, V.
    """
    _check_joint(joint)
    return arm.gravity_voltage(joint)


#: The figures of a :class:`StepTest` a :class:`JointMeasurement` carries (all but the
#: time series and the dead time).
_STEP_FIGURES = ("voltage_v", "ramp_slope_v_per_s", "k", "T3", "T4", "fit_rms_v")


@dataclass
class JointMeasurement(Record):
    """A DC joint measured the thesis's way."""

    joint: str
    voltage_v: float
    ramp_slope_v_per_s: float
    k: float
    T3: float
    T4: float
    fit_rms_v: float
    breakaway_v_max: float
    breakaway_positions_rad: list[float]
    breakaway_positive_v: list[float]
    breakaway_negative_v: list[float]
    pot_v_per_rad: float
    gravity_home_v: float

    @property
    def pot_v_per_deg(self) -> float:
        """Feedback constant, V/° (as Table 5.4-1 states it)."""
        return self.pot_v_per_rad * np.pi / 180

    derived = ("pot_v_per_deg",)
    #: NaN: no breakaway found at that position.
    json_none_for_nan = ("breakaway_positive_v", "breakaway_negative_v")


def measure_joint(
    arm: Arm,
    joint: str,
    *,
    voltage_v: float | None = None,
    positions: int = 9,
    progress: Progress | None = None,
) -> JointMeasurement:
    """Step test, dead-space and feedback constant of one DC joint; the arm is restored."""
    _check_joint(joint)
    snap = arm.snapshot()
    try:
        st = step_test(arm, joint, voltage_v)
        if progress is not None:
            progress(1)
        qs, pos, neg = breakaway_voltages(arm, joint, positions, progress)
        kb = feedback_constant(arm, joint)
        arm.reset("home")
        arm.set_fixture(None)
        vd = gravity_voltage(arm, joint)
    finally:
        arm.restore(snap)
    both = np.concatenate([pos, neg])
    d_max = float(np.nanmax(both)) if np.isfinite(both).any() else float("nan")
    return JointMeasurement(
        joint=joint,
        **{name: getattr(st, name) for name in _STEP_FIGURES},
        breakaway_v_max=d_max,
        breakaway_positions_rad=[float(x) for x in qs],
        breakaway_positive_v=[float(x) for x in pos],
        breakaway_negative_v=[float(x) for x in neg],
        pot_v_per_rad=float(kb),
        gravity_home_v=vd,
    )


def measure_all(
    arm: Arm | None = None,
    joints: Sequence[str] = DC_JOINTS,
    *,
    positions: int = 9,
    progress: Progress | None = None,
) -> dict[str, JointMeasurement]:
    """`measure_joint` for each of ``joints`` (default all three) on ``arm`` (or a new Arm).

    ``progress`` is called with 1 after each step test and each breakaway position, i.e.
    ``len(joints) * (positions + 1)`` times in all.
    """
    arm = Arm() if arm is None else arm
    return {j: measure_joint(arm, j, positions=positions, progress=progress) for j in joints}
