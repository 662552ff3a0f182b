"""The direction-dependent step figures: Tables 5.2-1, 5.2-2 (both directions), 5.3-1, 5.2-3.

The experiments, each a ±5 V reference step of one DC joint, uncompensated (the lag
network a wire), at Table 5.4-1's minimum dead-space gains (computed: 63 / 36 / 36,
docs/thesis-errata.md#min-gain-36):

* **Table 5.2-1 / 5.2-2** — on the twin, in the §4.5 fixture (no gravity about the
  axis): the linear-portion slope and the overshoot of each direction; k = slope / Q with
  the board's saturation Q of that direction (eq. 5.2-8), the thesis's way.
* **Table 5.3-1** — on the twin, shoulder and elbow in the normal orientation: the slope
  of each direction and the disturbance voltage the thesis deduces from it, ``Vd =
  slope / k_avg − (±Q)``, with the twin's own k_avg from the fixture runs.
* **Table 5.2-3** — the thesis's own simulation: eqs 5.2-9..11 with Table 5.2-2's
  saturations through :func:`controllers.compensation.loop_sim.simulate_step` (no twin involved).

Decisions (docs/thesis-errata.md#directional-gains, #table-5-3-1-elbow):

* The gain of Tables 5.2-1 and 5.2-3 is not printed. The minimum gains reproduce Table
  5.2-3's overshoots more closely than Table 5.5-1's gains do (the figures are in
  docs/thesis-errata.md#directional-gains). The twin is stepped at the same gains, since
  the thesis compares the two tables.
* Slopes and overshoots are measured by :func:`lab.steptest.step_metrics` (the
  linear portion: the stretch around the velocity peak within 2 % of it), on the twin's
  host record (velocity smoothed over :data:`SLOPE_SMOOTH_S`) and on the simulation
  (exact velocity) alike.
* Bands (a residual of 1): k 5 % (Table 5.2-2, the calibration's target); slopes 15 %;
  overshoot 15 % of the thesis's value or 1 percentage point, whichever is larger (the
  tables print 0 % and one decimal read off a plot); k's direction asymmetry
  ``k− / k+ − 1`` 15 % of the thesis's or the reading resolution of its two 2-digit
  slopes (±0.05 V/s each), whichever is larger; Vd 15 % of the thesis's or the Vd that
  a 2 % slope reading error makes (``0.02·|slope|/k``), whichever is larger — the
  elbow's +5 V Vd is the small difference of 11.6 V and 11.75 V.
* Weights (:data:`WEIGHTS`): k both directions and Vd 1 (the calibration's figures);
  k's asymmetry 0.5 (it can only be met with the twin's drive offset,
  :mod:`twin.drive_offset`); the overshoots 0.25 (measured off plots, and the twin's
  overshoot is set mostly by the thesis's plant); the slopes 0 (k and Vd carry them);
  Table 5.2-3 0 (the thesis against itself: no twin parameter moves it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import thesis
from calibration.figure import Figure, Weights
from calibration.measured import STEP_POLL_S
from controllers.compensation.gain import minimum_gain
from controllers.compensation.loop_sim import LoopOptions, simulate_step
from controllers.compensation.plants import thesis_joint
from controllers.compensation.steps_on_twin import twin_kb_v_per_deg
from lab.steptest import StepCharacteristics, run_step_test, step_metrics
from records import Record

__all__ = [
    "STEP_V",
    "WEIGHTS",
    "DirectionalDetails",
    "step_gain",
    "measure_details",
    "figures",
    "measure_figures",
]

#: Size of the reference steps, V (Tables 5.2-1, 5.2-3, 5.3-1).
STEP_V = 5.0
#: Recording length after each step, s (long enough for the slowest joint, the body, to
#: rise and settle).
DURATION_S = 6.0
#: Velocity smoothing window for the twin's host record, s: on the thesis's plant sampled
#: as the twin is (5 ms, 12-bit codes) it gives the exact linear-portion slope for every
#: joint and direction, where the default 0.03 s does not (the body's 2-code steps per
#: sample shorten the stretch within 2 % of the peak; tests/test_calibration_directional.py).
SLOPE_SMOOTH_S = 0.1
#: Wire in place of the lag network (the board's setter needs T1 = T2 > 0).
_WIRE_S = (1.0, 1.0)


#: Weight of each kind of figure in the one objective (see the module docstring).
WEIGHTS = Weights(k=1.0, k_asymmetry=0.5, vd=1.0, overshoot=0.25, slope=0.0, simulated=0.0)
_DIRECTIONS = (("up", 1.0), ("down", -1.0))


@dataclass(frozen=True)
class DirectionalDetails(Record):
    """One joint's direction figures (units in the names; ``None`` where not measured).

    Each step is its :class:`lab.steptest.StepCharacteristics` (the tables read its
    ``ramp_slope_v_per_s``, signed, and its ``overshoot_pct``). ``fixture_*``: the twin in
    the §4.5 fixture; ``normal_*``: the twin with gravity (shoulder, elbow);
    ``simulated_*``: the thesis's plant through the loop simulation. ``q_pos_v``/
    ``q_neg_v``: the board's saturations (magnitudes); ``k_*`` = fixture slope / Q;
    ``vd_*_v`` = normal slope / k_avg − (±Q).
    """

    joint: str
    gain: float
    q_pos_v: float
    q_neg_v: float
    fixture_up: StepCharacteristics
    fixture_down: StepCharacteristics
    simulated_up: StepCharacteristics
    simulated_down: StepCharacteristics
    normal_up: StepCharacteristics | None
    normal_down: StepCharacteristics | None

    derived = ("k_up", "k_down", "k_avg", "k_asymmetry", "vd_up_v", "vd_down_v")

    @property
    def k_up(self) -> float:
        return self.fixture_up.ramp_slope_v_per_s / self.q_pos_v

    @property
    def k_down(self) -> float:
        return -self.fixture_down.ramp_slope_v_per_s / self.q_neg_v

    @property
    def k_avg(self) -> float:
        """Table 5.2-2's "average" column."""
        return 0.5 * (self.k_up + self.k_down)

    @property
    def k_asymmetry(self) -> float:
        """``k− / k+ − 1`` (Table 5.2-2: 0.022 / 0.023 / 0.043)."""
        return self.k_down / self.k_up - 1.0

    @property
    def vd_up_v(self) -> float | None:
        if self.normal_up is None:
            return None
        return self.normal_up.ramp_slope_v_per_s / self.k_avg - self.q_pos_v

    @property
    def vd_down_v(self) -> float | None:
        if self.normal_down is None:
            return None
        return self.normal_down.ramp_slope_v_per_s / self.k_avg + self.q_neg_v


def step_gain(joint: str) -> float:
    """The steps' amplifier gain: Table 5.4-1's minimum for the dead-space (eq. 5.4-1)."""
    return minimum_gain(thesis_joint(joint), deadspace=True, disturbance=False)


def _twin_step(
    model_path: Path | None, joint: str, volts: float, fixture: bool
) -> StepCharacteristics:
    """One uncompensated step on a fresh twin, measured as the simulation is."""
    from calibration.measured import fresh_twin

    return _step_on(fresh_twin(model_path), joint, volts, fixture)


def _step_on(tw, joint: str, volts: float, fixture: bool) -> StepCharacteristics:
    """One uncompensated step on the fresh twin ``tw``, measured as the simulation is."""
    res = run_step_test(
        tw,
        joint=joint,
        volts=volts,
        gain=step_gain(joint),
        lag_s=_WIRE_S,
        fixture=fixture,
        duration_s=DURATION_S,
        poll_s=STEP_POLL_S,
    )
    c = np.asarray(res.pot_v, dtype=float)
    t = np.concatenate([[0.0], np.asarray(res.times_s, dtype=float)])
    c0 = float(res.start_v)
    c = np.concatenate([[c0], c]) - c0
    kb = twin_kb_v_per_deg(tw, joint)
    return step_metrics(
        t,
        c,
        reference_v=res.reference_v - c0,
        start_v=0.0,
        kb_v_per_deg=kb,
        smooth_s=SLOPE_SMOOTH_S,
    )


def _simulated_step(joint: str, volts: float) -> StepCharacteristics:
    """Table 5.2-3's experiment on the thesis's plant: no disturbance, no lag network."""
    options = LoopOptions(compensated=False, disturbance=False)
    resp = simulate_step(
        thesis_joint(joint), volts, duration_s=DURATION_S, options=options, gain=step_gain(joint)
    )
    return resp.characteristics


def _saturations(tw, joint: str) -> tuple[float, float]:
    """The board's saturations (magnitudes, V) of ``joint`` on the twin ``tw``."""
    ch = tw.analog.channel(joint)
    return float(ch.sat_pos_v), float(ch.sat_neg_v)


def _check_joints(joints: tuple[str, ...]) -> None:
    if not joints:
        raise ValueError("joints must name at least one DC joint")
    for j in joints:
        if j not in thesis.DC_JOINTS:
            raise ValueError(f"joint must be one of {thesis.DC_JOINTS}, got {j!r}")


def measure_details(
    model_path: Path | None = None, joints: tuple[str, ...] = thesis.DC_JOINTS
) -> list[DirectionalDetails]:
    """Every direction experiment for ``joints`` on the MJCF scene ``model_path`` (the
    board's saturations read off the first step's twin before its step)."""
    from calibration.measured import fresh_twin

    _check_joints(joints)
    out = []
    for j in joints:
        steps, first = {}, fresh_twin(model_path)
        q_pos, q_neg = _saturations(first, j)
        for name, sign in _DIRECTIONS:
            v = sign * STEP_V
            tw = first if name == "up" else fresh_twin(model_path)
            steps[f"fixture_{name}"] = _step_on(tw, j, v, fixture=True)
            steps[f"simulated_{name}"] = _simulated_step(j, v)
            gravity = j in thesis.TABLE_5_3_1_SLOPES
            steps[f"normal_{name}"] = _twin_step(model_path, j, v, False) if gravity else None
        out.append(DirectionalDetails(j, step_gain(j), q_pos, q_neg, **steps))
    return out


def _overshoot_scale(ref: float) -> float:
    return max(0.15 * abs(ref), 1.0)


def _pair(kind, source, joint, unit, refs, twins, scales, weight) -> list[Figure]:
    """The ``up`` and ``down`` figures of one quantity (each argument a pair)."""
    rows = zip(("up", "down"), refs, twins, scales, strict=True)
    return [
        Figure(f"{kind}.{joint}.{way}", source, joint, way, unit, ref, twin, scale, weight)
        for way, ref, twin, scale in rows
    ]


def _fixture_figures(d: DirectionalDetails, w: Weights) -> list[Figure]:
    """Tables 5.2-1 and 5.2-2 for one joint."""
    j = d.joint
    k, s = thesis.TABLE_5_2_2_K[j], thesis.TABLE_5_2_1_SLOPES[j]
    os_ = thesis.TABLE_5_2_1_OVERSHOOT_PCT[j]
    asym = k.neg / k.pos - 1.0
    reading = math.hypot(0.05 / abs(s.pos), 0.05 / abs(s.neg))
    up, down = d.fixture_up, d.fixture_down
    k_scales = (0.05 * k.pos, 0.05 * k.neg)
    slopes = (s.pos, s.neg)
    overshoots = (os_.pos, os_.neg)
    return [
        *_pair(
            "step_k",
            "Table 5.2-2",
            j,
            "1/s",
            (k.pos, k.neg),
            (d.k_up, d.k_down),
            k_scales,
            w["k"],
        ),
        Figure(
            f"k_asymmetry.{j}",
            "Table 5.2-2",
            j,
            None,
            "1",
            asym,
            d.k_asymmetry,
            max(0.15 * abs(asym), reading),
            w["k_asymmetry"],
        ),
        *_pair(
            "slope",
            "Table 5.2-1",
            j,
            "V/s",
            slopes,
            (up.ramp_slope_v_per_s, down.ramp_slope_v_per_s),
            [0.15 * abs(x) for x in slopes],
            w["slope"],
        ),
        *_pair(
            "step_overshoot",
            "Table 5.2-1",
            j,
            "%",
            overshoots,
            (up.overshoot_pct, down.overshoot_pct),
            [_overshoot_scale(x) for x in overshoots],
            w["overshoot"],
        ),
    ]


def _gravity_figures(d: DirectionalDetails, w: Weights) -> list[Figure]:
    """Table 5.3-1 for the shoulder or elbow."""
    j = d.joint
    if d.normal_up is None or d.normal_down is None:
        return []
    slopes, vd = thesis.TABLE_5_3_1_SLOPES[j], thesis.DISTURBANCE_V[j]
    k = thesis.PLANTS[j].k
    out = []
    for name, slope_ref, vd_ref, step, vd_twin in (
        ("up", slopes.pos, vd.pos, d.normal_up, d.vd_up_v),
        ("down", slopes.neg, vd.neg, d.normal_down, d.vd_down_v),
    ):
        vd_scale = max(0.15 * abs(vd_ref), 0.02 * abs(slope_ref) / k)
        out.append(
            Figure(
                f"gravity_slope.{j}.{name}",
                "Table 5.3-1",
                j,
                name,
                "V/s",
                slope_ref,
                step.ramp_slope_v_per_s,
                0.15 * abs(slope_ref),
                w["slope"],
            )
        )
        out.append(
            Figure(
                f"vd.{j}.{name}", "Table 5.3-1", j, name, "V", vd_ref, vd_twin, vd_scale, w["vd"]
            )
        )
    return out


def _simulated_figures(d: DirectionalDetails, w: Weights) -> list[Figure]:
    """Table 5.2-3: the thesis's simulation reproduced by the project's."""
    j = d.joint
    slopes, overshoots = thesis.TABLE_5_2_3_SLOPES[j], thesis.TABLE_5_2_3_OVERSHOOT_PCT[j]
    out = []
    for name, slope_ref, os_ref, step in (
        ("up", slopes.pos, overshoots.pos, d.simulated_up),
        ("down", slopes.neg, overshoots.neg, d.simulated_down),
    ):
        out.append(
            Figure(
                f"simulated_slope.{j}.{name}",
                "Table 5.2-3",
                j,
                name,
                "V/s",
                slope_ref,
                step.ramp_slope_v_per_s,
                0.15 * abs(slope_ref),
                w["simulated"],
            )
        )
        out.append(
            Figure(
                f"simulated_overshoot.{j}.{name}",
                "Table 5.2-3",
                j,
                name,
                "%",
                os_ref,
                step.overshoot_pct,
                0.15 * abs(os_ref),
                w["simulated"],
            )
        )
    return out


def figures(details: list[DirectionalDetails], weights: Weights = WEIGHTS) -> list[Figure]:
    """The :class:`calibration.figure.Figure` list of measured details."""
    out: list[Figure] = []
    for d in details:
        out += _fixture_figures(d, weights) + _gravity_figures(d, weights)
        out += _simulated_figures(d, weights)
    return out


def measure_figures(
    model_path: Path | None = None,
    joints: tuple[str, ...] = thesis.DC_JOINTS,
    *,
    weights: Weights = WEIGHTS,
) -> list[Figure]:
    """Tables 5.2-1, 5.2-2, 5.3-1 on the twin of ``model_path`` (None: the project's
    scene) and Table 5.2-3 from the thesis's model, as figures."""
    return figures(measure_details(model_path, joints), weights)
