"""The catalogue of host laws, each tuned the one way the comparison uses it (§8.2b, ch. 5).

:func:`build_law` makes a law by name for the joints it drives. Every tuning targets the
speed of the thesis's own lag loop (its gain crossover ωc, eqs 5.2-9..11 with Tables
5.5-1 and 5.5-4), so the comparison asks what each structure does at the same speed:

* ``lag``: the analog board itself, the reference row (:class:`AnalogReference`: the host
  only writes the references with POSITN);
* ``lag_host``: the same lag loop computed on the host (:mod:`~controllers.digital.lag_law`);
* ``pid``: :func:`~controllers.digital.pidtune.tune_pid` to 60° at ωc;
* ``independent``: PD at ω = ωc, ζ = 1, gravity from the MJCF;
* ``computed_torque``: error dynamics at ω = ωc, ζ = 1, the MJCF's inverse dynamics;
* ``resolved_rate``: a straight line at 0.05 m/s, drift gain 5 /s, on the lag loops;
* ``self_tuning``: poles at ω = ωc, ζ = 0.9, RLS from the identified plant (20 ms: the
  ARX(3,3,1) of eq. 4.3-8 is ill-conditioned at a few ms).

The period: the base period, or the shortest whole millisecond the host keeps
(:func:`controllers.digital.host_time.loop_timing`) when that is longer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache

import numpy as np

from controllers.compensation.analysis import exact_margins, joint_loop
from controllers.compensation.plants import thesis_joint
from controllers.digital.computed_torque import ComputedTorqueLaw
from controllers.digital.host_time import HOST_1987, HostTimeModel, check_keepable, loop_timing
from controllers.digital.independent import IndependentLaw, pd_gains
from controllers.digital.lag_law import LagLaw
from controllers.digital.law import LAW_NAMES, Arithmetic, Law
from controllers.digital.pid import PidLaw
from controllers.digital.pidtune import tune_pid
from controllers.digital.resolved_rate import ResolvedRateLaw
from controllers.digital.self_tuning import SelfTuningLaw, arx_prior
from thesis import DC_JOINTS

__all__ = [
    "LAW_NAMES",
    "AnalogReference",
    "LawSetup",
    "build_law",
    "lag_crossover_rad_s",
    "SELF_TUNING_PERIOD_S",
]

SELF_TUNING_PERIOD_S = 0.02


class AnalogReference(Law):
    """The board's lag loops: the host writes the references and nothing else."""

    name = "lag"
    writes_references = True

    def __init__(self, joints: tuple[str, ...], period_s: float):
        super().__init__(joints, period_s)

    def reset(self, pots_v: np.ndarray, references_v: np.ndarray) -> None:
        """Nothing to remember."""

    def update(self, references_v: np.ndarray, pots_v: np.ndarray) -> np.ndarray:
        """The references themselves (V), for POSITN."""
        return np.asarray(references_v, dtype=float).copy()

    def arithmetic(self) -> Arithmetic:
        """None."""
        return Arithmetic(0, 0)


@dataclass
class LawSetup:
    """What the laws are built from: the base period, the host, the host's arm model."""

    period_s: float = 0.005
    host: HostTimeModel = HOST_1987
    dynamics: object = field(default=None, repr=False)
    #: A law to use instead of the catalogue's of its name (e.g. a PID with given gains).
    override: Law | None = None

    def arm(self):
        """The host's model of the arm (:class:`twin.dynamics.ArmDynamics`, nominal MJCF)."""
        if self.dynamics is None:
            from twin.dynamics import ArmDynamics

            self.dynamics = ArmDynamics()
        return self.dynamics


@cache
def lag_crossover_rad_s(joint: str) -> float:
    """The gain crossover of the thesis's lag loop on the identified plant (rad/s)."""
    return float(exact_margins(joint_loop(thesis_joint(joint))).gain_crossover_rad_s)


def _tau(joint: str) -> float:
    j = thesis_joint(joint)
    return max(j.ta_s, j.tb_s)


def _make(name: str, joints: tuple[str, ...], period_s: float, setup: LawSetup) -> Law:
    if name == "lag":
        return AnalogReference(joints, period_s)
    if name == "lag_host":
        return LagLaw(joints, period_s)
    if name == "pid":
        return PidLaw(
            {
                j: tune_pid(
                    thesis_joint(j).plant(), period_s, bandwidth_rad_s=lag_crossover_rad_s(j)
                ).gains
                for j in joints
            },
            period_s,
        )
    arm = setup.arm()
    if name == "independent":
        gains = {
            j: pd_gains(thesis_joint(j).k, _tau(j), lag_crossover_rad_s(j), 1.0) for j in joints
        }
        return IndependentLaw(
            gains, period_s, gravity=lambda y: arm.gravity_voltages(arm.angles_of_pots(y))
        )
    if name == "computed_torque":
        wn = min(lag_crossover_rad_s(j) for j in joints)
        gain = arm.pot_v_per_rad()
        mid = arm.angles_of_pots(np.zeros(3))
        return ComputedTorqueLaw(
            joints, period_s, arm.voltages, wn_rad_s=wn, scale=gain, offset=mid
        )
    if name == "resolved_rate":
        return ResolvedRateLaw(period_s, arm)
    if name == "self_tuning":
        if len(joints) != 1:
            raise ValueError("self_tuning drives one joint")
        j = joints[0]
        t = max(period_s, SELF_TUNING_PERIOD_S)
        return SelfTuningLaw(
            j, t, arx_prior(thesis_joint(j).plant(), t), wn_rad_s=lag_crossover_rad_s(j)
        )
    raise ValueError(f"law must be one of {', '.join(LAW_NAMES)}, got {name!r}")


def build_law(
    name: str,
    joints: tuple[str, ...],
    setup: LawSetup | None = None,
    *,
    strict: bool = False,
    extra_s: float = 0.0,
) -> Law:
    """The law ``name`` for ``joints``, at the base period or the shortest the host keeps.

    Parameters
    ----------
    name
        One of :data:`LAW_NAMES`.
    joints
        The DC joints it drives (``resolved_rate`` moves all three).
    setup
        Base period, host, arm model (default :class:`LawSetup`).
    strict
        Refuse a period the host cannot keep (ValueError) instead of lengthening it.
    extra_s
        More host time each sample needs (s; e.g. the POSITN of joints on their lag loops).

    Returns
    -------
    Law
    """
    setup = setup or LawSetup()
    if setup.override is not None and setup.override.name == name:
        return setup.override
    for j in joints:
        if j not in DC_JOINTS:
            raise ValueError(f"joint must be one of {DC_JOINTS}, got {j!r}")
    law = _make(name, tuple(joints), setup.period_s, setup)
    timing = loop_timing(law, setup.host)
    if strict:
        check_keepable(law, setup.host)
    elif timing.sample_s + extra_s > law.period_s:
        period = math.ceil((timing.sample_s + extra_s) * 1e3) / 1e3
        law = _make(name, tuple(joints), period, setup)
    return law
