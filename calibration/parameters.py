"""The calibration's parameters: a DC joint's design and its MJCF numbers (§4.1, eq 4.2-1, §5.4).

A `JointDesign` is what the calibration chooses for one DC joint: the linear plant it
aims the motor at (``k``, ``t3_s``, ``t4_s`` of eq 4.2-1's modified form, eqs 5.2-9..11),
the constants the thesis leaves free (resistance R, gear N, viscous ratio β = B/J) and a
dry friction a geared DC drive can have (`FrictionDesign`: a static level, a
static-to-Coulomb ratio, a Stribeck velocity and a tight spot whose static level is
``peak_v``), all as armature voltages at stall where they are forces.

`derive` inverts eq 4.2-1, y/V = K'/(s(s² + a s + b)), for the design (real poles; the
derivation is in models/README.md, "DC joints")::

    a = 1/T3 + 1/T4,  b = 1/(T3 T4),  L = R/(a − β),
    N K = (Kp/k)(bL − Rβ)/(bL),  J = (N K)²/(bL − Rβ),  B = βJ,
    rotor armature = (J − J_link)/N²,  motor damping = B/N²,

and turns the friction voltages into the motor-side torques of ``dcmotor lugre`` (× N K
/ R / N). `FREE` names the design's free parameters and their bounds, each justified in
its `Bound`'s ``why``; the fit (`calibration.fit`) moves them, and scales k, T3, T4 and
the tight spot's level by the experiments that measure them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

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
    values = dict(r_ohm=design.r_ohm, static_v=f.static_v, ratio=f.ratio,
                  stribeck_rad_s=f.stribeck_rad_s, viscous_per_s=design.viscous_per_s)  # fmt: skip
    return [values[name] for name in FREE]


def with_free(design: JointDesign, x) -> JointDesign:
    """``design`` with its free parameters set from ``x`` (`FREE` order), clipped to the
    bounds."""
    pairs = zip(FREE.items(), x, strict=True)
    v = {name: min(max(float(xi), b.lo), b.hi) for (name, b), xi in pairs}
    friction = replace(design.friction, static_v=v["static_v"], ratio=v["ratio"],
                       stribeck_rad_s=v["stribeck_rad_s"])  # fmt: skip
    friction = replace(friction, peak_v=max(friction.peak_v, friction.static_v))
    return replace(design, r_ohm=v["r_ohm"], viscous_per_s=v["viscous_per_s"],
                   friction=friction)  # fmt: skip


def derive(
    design: JointDesign, *, j_link: float, pot_v_per_rad: float, half_range_rad: float
) -> MotorParams:
    """The MJCF numbers of ``design`` (the inversion of the module docstring).

    ``j_link`` is the link inertia about the joint at the step test's pose (kg m², rotor
    armature zeroed), ``pot_v_per_rad`` the pot gain Kp and ``half_range_rad`` half the
    joint's range (the tight spot's place is given in fractions of it).
    """
    r, n, beta = design.r_ohm, design.gear, design.viscous_per_s
    a = 1.0 / design.t3_s + 1.0 / design.t4_s
    b = 1.0 / (design.t3_s * design.t4_s)
    if not a > beta:
        raise ValueError(f"{design.joint}: viscous ratio {beta} must be below a = {a:.3g}/s")
    ind = r / (a - beta)
    nk = pot_v_per_rad / design.k * (b * ind - r * beta) / (b * ind)
    j = nk**2 / (b * ind - r * beta)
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
        r_ohm=r, gear=n, k_nm_per_a=nk / n, inductance_h=ind, armature=(j - j_link) / n**2,
        damping=beta * j / n**2, lugre=lugre, profile=profile, j_total=j, nk=nk,
    )  # fmt: skip


def params_of_model(model, joint: str) -> MotorParams:
    """The `MotorParams` a compiled model holds for ``joint`` (``dcmotor`` + profile);
    ``j_total`` and ``nk`` are left NaN (they need the link inertia: `recover`)."""
    act = model.actuator(joint)
    r, k = float(act.gainprm[0]), float(act.gainprm[1])
    dyn, bias = act.dynprm, act.biasprm
    lugre = (float(dyn[5]), float(dyn[6]), float(bias[3]), float(bias[4]), float(bias[5]))
    profile = tuple(float(x) for x in model.numeric(f"static_profile_{joint}").data)
    return MotorParams(
        r_ohm=r, gear=float(act.gear[0]), k_nm_per_a=k, inductance_h=r * float(dyn[0]),
        armature=float(model.actuator_armature[act.id]),
        damping=float(model.actuator_damping[act.id]), lugre=lugre,
        profile=profile, j_total=math.nan, nk=math.nan,
    )  # fmt: skip


def recover(joint: str, q: MotorParams, *, j_link: float, pot_v_per_rad: float) -> JointDesign:
    """The `JointDesign` whose `derive` gives ``q``: eq 4.2-1 forward (module docstring).

    With J = armature·N² + J_link, B = damping·N², N K: a = R/L + B/J,
    b = (R B + (N K)²)/(J L), k = Kp N K/(R B + (N K)²); T3 ≤ T4 are the roots of
    s² + a s + b (real for every calibrated joint).
    """
    n, r = q.gear, q.r_ohm
    j = q.armature * n**2 + j_link
    b_visc = q.damping * n**2
    nk = q.k_nm_per_a * n
    a = r / q.inductance_h + b_visc / j
    b = (r * b_visc + nk**2) / (j * q.inductance_h)
    disc = a * a - 4 * b
    if disc < 0:
        raise ValueError(f"{joint}: the model's poles are complex (no T3, T4)")
    p_fast, p_slow = (a + math.sqrt(disc)) / 2, (a - math.sqrt(disc)) / 2
    per_volt = nk / r
    s0, _, fc, fs, vs = q.lugre
    peak = q.profile[3] * n / per_volt
    friction = FrictionDesign(fs * n / per_volt, fs / fc, vs / n, peak)
    k = pot_v_per_rad * nk / (r * b_visc + nk**2)
    return JointDesign(joint, k, 1 / p_fast, 1 / p_slow, r, n, b_visc / j, friction)
