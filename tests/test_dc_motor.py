"""Eq. 4.2-1 forward against python-control's product of the motor's factors, and the
two inverses as round trips of the forward equation."""

from __future__ import annotations

from dataclasses import astuple, replace

import control
import numpy as np
import pytest

from identification import dc_motor

# a body-like joint: R, L, K, N, J, B (Ω, H, N·m/A, -, kg·m², N·m·s/rad)
MOTOR = dc_motor.DCMotor(20.0, 0.45, 0.02, 500.0, 110.0, 110.0)
GAIN = 16.0 * 1.4  # G_id × pot V/rad


def _reference(m: dc_motor.DCMotor, gain: float) -> control.TransferFunction:
    """θ/V = gain·N K / (s [(L s + R)(J s + B) + N²K²]), built from its factors."""
    nk = m.gear * m.motor_constant_nm_per_a
    electrical = control.tf([m.inductance_h, m.resistance_ohm], [1.0])
    mechanical = control.tf([m.inertia_kg_m2, m.damping_nms_per_rad], [1.0])
    inner = electrical * mechanical + control.tf([nk * nk], [1.0])
    return control.tf([gain * nk], np.polymul(inner.num[0][0], [1.0, 0.0]))


def test_forward_matches_the_transfer_function_of_the_factors() -> None:
    form = dc_motor.forward(MOTOR, GAIN)
    g = _reference(MOTOR, GAIN)
    poles = np.sort(np.real(control.poles(g)))  # 0 and the two real poles
    assert poles[-1] == pytest.approx(0.0, abs=1e-9)
    assert sorted(-1.0 / poles[:2]) == pytest.approx([form.T3, form.T4], rel=1e-10)
    s_g = control.tf([1.0, 0.0], [1.0]) * g  # velocity constant: s·G(s) at s = 0
    assert control.dcgain(control.minreal(s_g, verbose=False)) == pytest.approx(form.k, rel=1e-10)
    den = np.asarray(g.den[0][0], dtype=float)
    assert form.k_prime == pytest.approx(g.num[0][0][-1] / den[0], rel=1e-12)
    assert (form.a, form.b) == pytest.approx((den[1] / den[0], den[2] / den[0]), rel=1e-12)


def test_complex_poles_have_no_time_constants() -> None:
    light = replace(MOTOR, inertia_kg_m2=1e-3, damping_nms_per_rad=1e-6, inductance_h=1.0)
    form = dc_motor.forward(light, GAIN)
    assert form.T3 is None and form.T4 is None
    assert form.a**2 < 4 * form.b


def _given_motor(k: float, form) -> dc_motor.DCMotor | None:
    """:func:`dc_motor.given_motor` of ``MOTOR``'s R, K and gear at ``k`` and ``form``'s T3, T4."""
    return dc_motor.given_motor(
        k,
        form.T3,
        form.T4,
        resistance_ohm=MOTOR.resistance_ohm,
        motor_constant_nm_per_a=MOTOR.motor_constant_nm_per_a,
        gear=MOTOR.gear,
        gain=GAIN,
    )


def test_given_motor_inverts_forward() -> None:
    form = dc_motor.forward(MOTOR, GAIN)
    back = _given_motor(form.k, form)
    assert back is not None
    assert astuple(back) == pytest.approx(astuple(MOTOR), rel=1e-9)
    too_fast = _given_motor(1e3, form)
    assert too_fast is None  # would need a negative damping


def _given_viscous_ratio(form, viscous_per_s: float) -> dc_motor.DCMotor:
    """:func:`dc_motor.given_viscous_ratio` of ``MOTOR``'s R and gear at ``form``'s k, T3, T4."""
    return dc_motor.given_viscous_ratio(
        form.k,
        form.T3,
        form.T4,
        resistance_ohm=MOTOR.resistance_ohm,
        gear=MOTOR.gear,
        viscous_per_s=viscous_per_s,
        gain=GAIN,
    )


def test_given_viscous_ratio_inverts_forward() -> None:
    form = dc_motor.forward(MOTOR, GAIN)
    beta = MOTOR.damping_nms_per_rad / MOTOR.inertia_kg_m2
    assert astuple(_given_viscous_ratio(form, beta)) == pytest.approx(astuple(MOTOR), rel=1e-9)
    with pytest.raises(ValueError, match="viscous ratio"):
        _given_viscous_ratio(form, form.a)
