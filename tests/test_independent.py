"""Independent-joint PD: its pole placement (exact on the model) and its gravity term."""

from __future__ import annotations

import control
import numpy as np
import pytest

from controllers.digital.independent import IndependentLaw, pd_gains


def test_pd_gains_place_the_poles_of_the_model():
    k, tau, wn, zeta = 0.658, 0.039, 40.0, 0.8
    kp, kd = pd_gains(k, tau, wn, zeta)
    plant = control.tf([k], [tau, 1.0, 0.0])
    closed = control.feedback(plant * control.tf([kd, kp], [1.0]), 1)  # PD on the output
    poles = np.sort_complex(control.poles(closed))
    wanted = np.sort_complex(np.roots([1.0, 2 * zeta * wn, wn**2]))
    assert np.allclose(poles, wanted)


def test_gravity_is_added_and_only_driven_joints_are_written():
    law = IndependentLaw(
        {"shoulder": (10.0, 0.0)}, 0.01, gravity=lambda y: np.array([1.0, 2.0, 3.0])
    )
    law.reset(np.zeros(3), np.zeros(3))
    out = law.update(np.array([0.0, 0.1, 0.0]), np.zeros(3))
    assert out[1] == pytest.approx(10.0 * 0.1 + 2.0)
    assert out[0] == out[2] == 0.0
    assert law.arithmetic().library_flops > 0
    with pytest.raises(ValueError):
        pd_gains(-1.0, 0.1, 1.0, 1.0)
