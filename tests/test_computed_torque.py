"""Computed torque: with the plant's exact inverse the error obeys ë + Kd ė + Kp e = 0."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.digital.computed_torque import ComputedTorqueLaw, linear_inverse


def test_the_law_asks_the_inverse_for_the_pd_acceleration():
    seen = {}

    def inverse(q, qd, qdd):
        seen.update(q=q.copy(), qd=qd.copy(), qdd=qdd.copy())
        return np.array([0.0, 7.0, 0.0])

    law = ComputedTorqueLaw(
        ("shoulder",),
        0.01,
        inverse,
        wn_rad_s=4.0,
        zeta=1.0,
        scale=np.full(3, 2.0),
        offset=np.ones(3),
    )
    law.reset(np.zeros(3), np.zeros(3))
    out = law.update(np.array([0.0, 1.0, 0.0]), np.zeros(3))
    assert seen["qdd"][1] == pytest.approx(16.0 * 1.0 / 2.0)
    assert np.allclose(seen["q"], 1.0)
    assert out[1] == 7.0 and out[0] == 0.0


def test_linear_inverse_is_the_model_inverted():
    inv = linear_inverse((0.5, 1.0, 2.0), (0.1, 0.2, 0.3))
    v = inv(np.zeros(3), np.array([1.0, 1.0, 1.0]), np.array([10.0, 10.0, 10.0]))
    assert np.allclose(v, [(1.0 + 1.0) / 0.5, (2.0 + 1.0) / 1.0, (3.0 + 1.0) / 2.0])
