"""The calibration's parameters: a DC joint's design and its MJCF numbers (§4.1, eq 4.2-1, §5.4).

A `JointDesign` is what the calibration chooses for one DC joint: the linear plant it
aims the motor at (``k``, ``t3_s``, ``t4_s`` of eq 4.2-1's modified form, eqs 5.2-9..11),
the constants the thesis leaves free (resistance R, gear N, viscous ratio β = B/J) and a
dry friction a geared DC drive can have (`FrictionDesign`: a static level, a
static-to-Coulomb ratio, a Stribeck velocity and a tight spot whose static level is
``peak_v``), all as armature voltages at stall where they are forces.

`derive` inverts eq 4.2-1 for the design with R, N and β fixed
(:func:`identification.dc_motor.given_viscous_ratio`; the derivation is in
models/README.md, "DC joints"), then rotor armature = (J − J_link)/N², motor damping =
B/N², and turns the friction voltages into the motor-side torques of ``dcmotor lugre``
(× N K / R / N). `FREE` names the design's free parameters and their bounds, each justified in
its `Bound`'s ``why``; the fit (`calibration.fit`) moves them, and scales k, T3, T4 and
the tight spot's level by the experiments that measure them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

from identification import dc_motor

__all__ = [
    "BRISTLE_DAMPING",
    "Bound",
    "FREE",
    "FrictionDesign",
    "JointDesign",
    "MotorParams",
    "PRESLIDE_RAD",
    "SPOT",
    "derive",
    "free_vector",
    "params_of_model",
    "recover",
    "with_free",
]

#: Joint-side pre-sliding displacement of the LuGre bristles at the base static level,
#: rad (σ0 = Fs/this): 5e-5 rad keeps the pre-sliding creep under gravity below 0.01°.
PRESLIDE_RAD = 5e-5
#: Bristle damping σ1 as a fraction of √(σ0 J) (models/README.md, "bristle damping").
BRISTLE_DAMPING = 0.25
#: The tight spot's centre, plateau half-width and flank as fractions of the half-range
#: about mid-range (assumption, §5.4: "static friction in a joint is not constant"): one
#: narrow spot a little below mid-range, 5.4°/10.8° (body) and 1.8°/3.6° (shoulder,
#: elbow). Both saturated ramps of Table 5.2-2 cross it whole, inside their fitted
#: stretch, so it lowers their k alike (models/README.md, "tight spot").
SPOT = (-0.2, 0.04, 0.08)


class Bound(NamedTuple):
    """A free parameter's bounds and the physical reason for them."""

    lo: float
    hi: float
    why: str


#: The free parameters of a joint design (`with_free` order) and their bounds.
FREE: dict[str, Bound] = {
    "r_ohm": Bound(
        8.0, 40.0,
        "armature resistance of a small 12 V permanent-magnet motor: 0.3..1.5 A at stall; "
        "it scales the gravity disturbance voltage (Table 5.3-1) and nothing else",
    ),
    "static_v": Bound(
        0.5, 4.0,
        "base static level (V at stall) away from the tight spot: below the dead-space of "
        "Table 5.4-1, above the ADC's resolution",
    ),
    "ratio": Bound(
        1.0, 2.0,
        "static over Coulomb level: 1..2 for lubricated spur and worm gear trains",
    ),
    "stribeck_rad_s": Bound(
        0.02, 0.3,
        "joint-side Stribeck velocity: 3..50 % of the joints' top speed (0.62 rad/s)",
    ),
    "viscous_per_s": Bound(
        0.3, 4.0,
        "viscous ratio B/J (1/s): gear-oil drag, below the back-EMF's (NK)²/(RJ) ~ 20/s",
    ),
}  # fmt: skip


@dataclass(frozen=True)
class FrictionDesign:
    """A DC joint's dry friction as armature voltages at stall (V) and its velocities."""

    static_v: float
    ratio: float
    stribeck_rad_s: float
    peak_v: float

    @property
    def coulomb_v(self) -> float:
        """The base Coulomb level, V (``static_v / ratio``)."""
        return self.static_v / self.ratio


@dataclass(frozen=True)
class JointDesign:
    """Everything the calibration chooses for one DC joint (module docstring)."""

    joint: str
    k: float
    t3_s: float
    t4_s: float
    r_ohm: float
    gear: float
    viscous_per_s: float
    friction: FrictionDesign


class MotorParams(NamedTuple):
    """The MJCF numbers of one DC joint (``dcmotor`` and ``static_profile_<joint>``)."""

    r_ohm: float
    gear: float
    k_nm_per_a: float
    inductance_h: float
    armature: float
    damping: float
    lugre: tuple[float, float, float, float, float]
    profile: tuple[float, float, float, float]
    j_total: float
    nk: float


def free_vector(design: JointDesign) -> list[float]:
    """The design's free parameters in `FREE` order."""
    f = design.friction
    values = dict(
        r_ohm=design.r_ohm,
        static_v=f.static_v,
        ratio=f.ratio,
        stribeck_rad_s=f.stribeck_rad_s,
        viscous_per_s=design.viscous_per_s,
    )
    return [values[name] for name in FREE]


def with_free(design: JointDesign, x) -> JointDesign:
    """``design`` with its free parameters set from ``x`` (`FREE` order), clipped to the
    bounds."""
    pairs = zip(FREE.items(), x, strict=True)
    v = {name: min(max(float(xi), b.lo), b.hi) for (name, b), xi in pairs}
    friction = replace(
        design.friction,
        static_v=v["static_v"],
        ratio=v["ratio"],
        stribeck_rad_s=v["stribeck_rad_s"],
    )
    friction = replace(friction, peak_v=max(friction.peak_v, friction.static_v))
    return replace(design, r_ohm=v["r_ohm"], viscous_per_s=v["viscous_per_s"], friction=friction)


def derive(
    design: JointDesign, *, j_link: float, pot_v_per_rad: float, half_range_rad: float
) -> MotorParams:
    """The MJCF numbers of ``design``: eq 4.2-1 inverted (module docstring).

    ``j_link`` is the link inertia about the joint at the step test's pose (kg m², rotor
    armature zeroed), ``pot_v_per_rad`` the pot gain Kp and ``half_range_rad`` half the
    joint's range (the tight spot's place is given in fractions of it).

    Parameters
    ----------
    design : JointDesign
        The design (k 1/s, T3 and T4 s, R Ω, N, β 1/s, the friction in V).
    j_link : float
        Link inertia about the joint, kg·m².
    pot_v_per_rad : float
        Kp, V/rad.
    half_range_rad : float
        Half the joint's range, rad.

    Returns
    -------
    MotorParams
        The MJCF numbers (``dcmotor`` and the static profile).
    """
    r, n = design.r_ohm, design.gear
    try:
        motor = dc_motor.given_viscous_ratio(
            design.k,
            design.t3_s,
            design.t4_s,
            resistance_ohm=r,
            gear=n,
            viscous_per_s=design.viscous_per_s,
            gain=pot_v_per_rad,
        )
    except ValueError as exc:
        raise ValueError(f"{design.joint}: {exc}") from None
    j, nk = motor.inertia_kg_m2, motor.motor_constant_nm_per_a * n
    if not j > j_link:
        raise ValueError(f"{design.joint}: the design needs J {j:.4g} > link inertia {j_link:.4g}")
    per_volt = nk / r  # joint torque per armature volt at stall
    f = design.friction
    fs = f.static_v * per_volt
    s0 = fs / PRESLIDE_RAD
    s1 = BRISTLE_DAMPING * math.sqrt(s0 * j)
    lugre = (s0 / n**2, s1 / n**2, f.coulomb_v * per_volt / n, fs / n, f.stribeck_rad_s * n)
    centre, half, flank = (x * half_range_rad for x in SPOT)
    profile = (centre, half, flank, f.peak_v * per_volt / n)
    return MotorParams(
        r_ohm=r,
        gear=n,
        k_nm_per_a=motor.motor_constant_nm_per_a,
        inductance_h=motor.inductance_h,
        armature=(j - j_link) / n**2,
        damping=motor.damping_nms_per_rad / n**2,
        lugre=lugre,
        profile=profile,
        j_total=j,
        nk=nk,
    )


def params_of_model(model, joint: str) -> MotorParams:
    """The `MotorParams` a compiled model holds for ``joint`` (``dcmotor`` + profile);
    ``j_total`` and ``nk`` are left NaN (they need the link inertia: `recover`)."""
    act = model.actuator(joint)
    r, k = float(act.gainprm[0]), float(act.gainprm[1])
    dyn, bias = act.dynprm, act.biasprm
    lugre = (float(dyn[5]), float(dyn[6]), float(bias[3]), float(bias[4]), float(bias[5]))
    profile = tuple(float(x) for x in model.numeric(f"static_profile_{joint}").data)
    return MotorParams(
        r_ohm=r,
        gear=float(act.gear[0]),
        k_nm_per_a=k,
        inductance_h=r * float(dyn[0]),
        armature=float(model.actuator_armature[act.id]),
        damping=float(model.actuator_damping[act.id]),
        lugre=lugre,
        profile=profile,
        j_total=math.nan,
        nk=math.nan,
    )


def recover(joint: str, q: MotorParams, *, j_link: float, pot_v_per_rad: float) -> JointDesign:
    """The `JointDesign` whose `derive` gives ``q``: eq 4.2-1 forward
    (:func:`identification.dc_motor.forward`) with J = armature·N² + J_link and
    B = damping·N² (T3 ≤ T4 real for every calibrated joint).

    Parameters
    ----------
    joint : str
        The DC joint.
    q : MotorParams
        Its MJCF numbers.
    j_link : float
        Link inertia about the joint, kg·m².
    pot_v_per_rad : float
        The pot gain Kp, V/rad.

    Returns
    -------
    JointDesign
        k (1/s), T3, T4 (s), R, N, β and the friction.
    """
    n, r = q.gear, q.r_ohm
    j = q.armature * n**2 + j_link
    b_visc = q.damping * n**2
    nk = q.k_nm_per_a * n
    motor = dc_motor.DCMotor(r, q.inductance_h, q.k_nm_per_a, n, j, b_visc)
    linear = dc_motor.forward(motor, pot_v_per_rad)
    if linear.T3 is None:
        raise ValueError(f"{joint}: the model's poles are complex (no T3, T4)")
    per_volt = nk / r
    s0, _, fc, fs, vs = q.lugre
    peak = q.profile[3] * n / per_volt
    friction = FrictionDesign(fs * n / per_volt, fs / fc, vs / n, peak)
    return JointDesign(joint, linear.k, linear.T3, linear.T4, r, n, b_visc / j, friction)
