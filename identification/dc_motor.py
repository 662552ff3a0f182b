"""A DC joint's linear model from its physical parameters, and back (thesis §4.2, eq. 4.2-1).

Eq. 4.2-1 is the armature-controlled DC motor driving its link through a gear N: with
armature resistance R and inductance L, motor constant K (torque per ampere and back-emf
per rad/s), total inertia J and viscous damping B about the joint, the pot angle per
armature volt is

    θ/V = N K / (s [(L s + R)(J s + B) + N² K²])
        = K' / (s (s² + a s + b))                      (the thesis's modified form)
        = k / (s (T3 s + 1)(T4 s + 1))                 (eqs. 5.2-9..11's form)

with K' = N K / (L J), a = (L B + R J)/(L J), b = (R B + N² K²)/(L J) and
k = N K / (R B + N² K²) times the gain in front of the motor (the identification path's
G_id and the pot's volts per radian, when the output is pot volts per DAC volt).

:func:`forward` is the equation forward; two inverses recover the physical parameters
from a linear model, each with the two of them the caller keeps fixed:
:func:`given_motor` (R, K and N known: J, B, L — the grey-box's start) and
:func:`given_viscous_ratio` (R, N and B/J known: L, K, J — the calibration's design).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from twin.modelling.joint_parameters import DCMotor

__all__ = ["DCMotor", "LinearForm", "forward", "given_motor", "given_viscous_ratio"]


class LinearForm(NamedTuple):
    """Eq. 4.2-1 in its forms: ``k/(s(T3 s+1)(T4 s+1))`` and ``K'/(s(s² + a s + b))``.

    ``k`` (output per input volt per second), ``k_prime`` (1/s³ per input volt), ``a``
    (1/s), ``b`` (1/s²); ``T3 ≤ T4`` (s) are None when the poles are complex.
    ``denominator`` is ``(L J, L B + R J, R B + N² K²)``, the quadratic of the first form.
    """

    k: float
    T3: float | None
    T4: float | None
    k_prime: float
    a: float
    b: float
    denominator: tuple[float, float, float]


def forward(motor: DCMotor, gain: float = 1.0) -> LinearForm:
    """Eq. 4.2-1 forward: the linear model of ``motor`` behind a gain.

    Parameters
    ----------
    motor : DCMotor
        The physical parameters (Ω, H, N·m/A, kg·m², N·m·s/rad).
    gain : float
        Output per radian times input volts to armature volts (1 for rad per armature
        volt; G_id × pot V/rad for pot volts per DAC volt).

    Returns
    -------
    LinearForm
        ``k`` (output/s per input volt), ``T3 ≤ T4`` (s, None if complex), ``K'``, ``a``
        (1/s), ``b`` (1/s²) and the quadratic's coefficients.
    """
    r, ind, n, kt = (
        motor.resistance_ohm,
        motor.inductance_h,
        motor.gear,
        motor.motor_constant_nm_per_a,
    )
    j, damping = motor.inertia_kg_m2, motor.damping_nms_per_rad
    quad = np.array([ind * j, ind * damping + r * j, r * damping + n * n * kt * kt])
    k = float(gain * n * kt / quad[2])
    coefficients = (float(quad[0]), float(quad[1]), float(quad[2]))
    t3 = t4 = None
    if quad[1] ** 2 - 4 * quad[0] * quad[2] >= 0:
        roots = np.roots(quad / quad[2])
        t3, t4 = sorted(float(t) for t in -1.0 / roots.real)
    k_prime = float(gain * n * kt / quad[0])
    a, b = float(quad[1] / quad[0]), float(quad[2] / quad[0])
    return LinearForm(k, t3, t4, k_prime, a, b, coefficients)


def given_motor(
    k: float,
    t3: float,
    t4: float,
    *,
    resistance_ohm: float,
    motor_constant_nm_per_a: float,
    gear: float,
    gain: float,
) -> DCMotor | None:
    """Eq. 4.2-1 inverted for J, B, L with R, K and N fixed.

    ``c = R B + N²K² = gain·N K/k``; ``L J = c·T3T4`` and ``L B + R J = c(T3+T4)``: J is
    the larger root of ``R J² − c σ J + c π B = 0`` (the mechanical time constant is the
    slow one).

    Parameters
    ----------
    k : float
        Output/s per input volt.
    t3, t4 : float
        The two time constants (s).
    resistance_ohm : float
        Armature resistance R (Ω).
    motor_constant_nm_per_a : float
        Motor constant K (N·m/A).
    gear : float
        Gear ratio N.
    gain : float
        As for :func:`forward`.

    Returns
    -------
    DCMotor or None
        The parameters, or None when the numbers admit no positive solution.
    """
    r, n, kt = resistance_ohm, gear, motor_constant_nm_per_a
    c = gain * n * kt / k
    damping = (c - n * n * kt * kt) / r
    sigma, pi = t3 + t4, t3 * t4
    if damping <= 0:
        return None
    disc = (c * sigma) ** 2 - 4 * r * c * pi * damping
    if disc < 0:
        return None
    j = (c * sigma + np.sqrt(disc)) / (2 * r)
    return DCMotor(r, float(c * pi / j), kt, n, float(j), float(damping))


def given_viscous_ratio(
    k: float,
    t3: float,
    t4: float,
    *,
    resistance_ohm: float,
    gear: float,
    viscous_per_s: float,
    gain: float,
) -> DCMotor:
    """Eq. 4.2-1 inverted for L, K, J with R, N and the viscous ratio β = B/J fixed.

    With ``a = 1/T3 + 1/T4`` and ``b = 1/(T3 T4)``: ``L = R/(a − β)``,
    ``N K = (gain/k)(bL − Rβ)/(bL)``, ``J = (N K)²/(bL − Rβ)``, ``B = βJ``.

    Parameters
    ----------
    k, t3, t4, resistance_ohm, gear, gain : float
        As for :func:`given_motor`.
    viscous_per_s : float
        β = B/J (1/s); must be below ``a``.

    Returns
    -------
    DCMotor
        The parameters (ValueError when β ≥ a).
    """
    r, beta = resistance_ohm, viscous_per_s
    a = 1.0 / t3 + 1.0 / t4
    b = 1.0 / (t3 * t4)
    if not a > beta:
        raise ValueError(f"viscous ratio {beta} must be below a = {a:.3g}/s")
    ind = r / (a - beta)
    nk = gain / k * (b * ind - r * beta) / (b * ind)
    j = nk**2 / (b * ind - r * beta)
    return DCMotor(r, ind, nk / gear, gear, j, beta * j)
