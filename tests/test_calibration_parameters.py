"""The calibration's design and its MJCF numbers: eq 4.2-1 inverted, and back (§4.1)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from calibration.fit import joint_constants, motor_params, start_design
from calibration.parameters import (
    FREE,
    derive,
    free_vector,
    params_of_model,
    recover,
    with_free,
)
from twin.arm import DC_JOINTS, Arm


@pytest.fixture(scope="module")
def constants():
    return {j: joint_constants(j) for j in DC_JOINTS}


@pytest.mark.parametrize("joint", DC_JOINTS)
def test_derive_gives_the_designed_plant(joint, constants) -> None:
    """K'/(s(s² + a s + b)) from the derived numbers has the design's k, T3 and T4
    (an independent check: python-control's poles and DC gain of s·G(s))."""
    design = start_design(joint)
    q = derive(design, j_link=constants[joint][0], pot_v_per_rad=constants[joint][1],
               half_range_rad=constants[joint][2])  # fmt: skip
    n, r = q.gear, q.r_ohm
    j = q.armature * n**2 + constants[joint][0]
    b_visc, nk = q.damping * n**2, q.k_nm_per_a * n
    kp = constants[joint][1]
    g = control.tf(
        [kp * nk / (j * q.inductance_h)],
        [1, r / q.inductance_h + b_visc / j, (r * b_visc + nk**2) / (j * q.inductance_h)],
    )
    poles = np.sort(-1 / np.real(control.poles(g)))
    np.testing.assert_allclose(poles, [design.t3_s, design.t4_s], rtol=1e-9)
    assert control.dcgain(g) == pytest.approx(design.k, rel=1e-9)


@pytest.mark.parametrize("joint", DC_JOINTS)
def test_recover_inverts_derive(joint, constants) -> None:
    design = with_free(start_design(joint), [17.0, 2.2, 1.3, 0.1, 1.5])
    j_link, kp, half = constants[joint]
    q = derive(design, j_link=j_link, pot_v_per_rad=kp, half_range_rad=half)
    back = recover(joint, q, j_link=j_link, pot_v_per_rad=kp)
    for name in ("k", "t3_s", "t4_s", "r_ohm", "viscous_per_s"):
        assert getattr(back, name) == pytest.approx(getattr(design, name), rel=1e-9)
    for name in ("static_v", "ratio", "stribeck_rad_s", "peak_v"):
        assert getattr(back.friction, name) == pytest.approx(getattr(design.friction, name))


@pytest.mark.parametrize("joint", DC_JOINTS)
def test_committed_mjcf_is_the_inversion_of_its_design(joint, constants) -> None:
    """The deterministic part of the calibration: the design recovered from the committed
    MJCF derives the committed numbers again, to their 6 significant figures."""
    arm = Arm()
    q = params_of_model(arm.model, joint)
    j_link, kp, half = constants[joint]
    again = derive(recover(joint, q, j_link=j_link, pot_v_per_rad=kp), j_link=j_link,
                   pot_v_per_rad=kp, half_range_rad=half)  # fmt: skip
    for name in ("r_ohm", "gear", "k_nm_per_a", "inductance_h", "armature", "damping"):
        assert getattr(again, name) == pytest.approx(getattr(q, name), rel=2e-5), name
    np.testing.assert_allclose(again.lugre, q.lugre, rtol=2e-5)
    np.testing.assert_allclose(again.profile, q.profile, rtol=2e-5)


@pytest.mark.parametrize("joint", DC_JOINTS)
def test_friction_voltages_reach_the_arm(joint, constants, tmp_path) -> None:
    """The static and Coulomb levels the arm applies, read back as stall volts through
    `Arm.static_friction_v`, are the design's: away from the spot and on it."""
    from calibration.write import candidate_scene, model_text, render

    design = with_free(start_design(joint), [25.0, 2.5, 1.25, 0.05, 1.0])
    q = motor_params(design, constants[joint])
    arm = Arm(candidate_scene(render(model_text(), joint, q), tmp_path))
    i = DC_JOINTS.index(joint)
    lo, hi = arm.joint_range(joint)
    assert arm.static_friction_v(i, hi - 0.05 * (hi - lo)) == pytest.approx(2.5, rel=2e-5)
    assert arm.coulomb_friction_v(i, hi - 0.05 * (hi - lo)) == pytest.approx(2.0, rel=2e-5)
    centre = q.profile[0]
    assert arm.static_friction_v(i, centre) == pytest.approx(design.friction.peak_v, rel=2e-5)
    assert arm.coulomb_friction_v(i, centre) == pytest.approx(
        design.friction.peak_v / 1.25, rel=2e-5
    )


def test_free_parameters_are_clipped_to_their_bounds() -> None:
    design = with_free(start_design("elbow"), [1e3, -1.0, 5.0, 0.0, 100.0])
    assert free_vector(design) == [b.hi if i in (0, 2, 4) else b.lo
                                   for i, b in enumerate(FREE.values())]  # fmt: skip
    assert all(b.lo < b.hi and b.why for b in FREE.values())
    assert FREE["ratio"].lo >= 1.0  # a static level never below the Coulomb level


def test_a_design_the_motor_cannot_make_is_refused(constants) -> None:
    design = start_design("body")
    j_link, kp, half = constants["body"]
    too_viscous = with_free(design, [20.0, 1.5, 1.5, 0.06, 4.0])
    object.__setattr__(too_viscous, "viscous_per_s", 1e3)
    with pytest.raises(ValueError, match="viscous ratio"):
        derive(too_viscous, j_link=j_link, pot_v_per_rad=kp, half_range_rad=half)
