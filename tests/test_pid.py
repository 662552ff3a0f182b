"""The PID law: its difference equations, the derivative filter and the anti-windup clamp."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.digital.pid import PidGains, PidLaw


def test_one_sample_by_hand():
    g = PidGains(kp=2.0, ki=10.0, kd=0.1, tf_s=0.01)
    law = PidLaw({"body": g}, 0.01)
    law.reset(np.zeros(3), np.zeros(3))
    out = law.update(np.array([0.5, 0, 0]), np.zeros(3))
    a, b = 0.01 / 0.02, 0.1 / 0.02
    assert out[0] == pytest.approx(2.0 * 0.5 + 10.0 * 0.01 * 0.5 + b * 0.5)
    out = law.update(np.array([0.5, 0, 0]), np.zeros(3))
    assert out[0] == pytest.approx(1.0 + 0.1 + a * b * 0.5)
    assert out[1] == out[2] == 0.0


def test_integration_stops_while_saturated_and_pushing():
    g = PidGains(kp=100.0, ki=100.0, kd=0.0, tf_s=0.0)
    law = PidLaw({"shoulder": g}, 0.01)
    law.reset(np.zeros(3), np.zeros(3))
    for _ in range(50):
        out = law.update(np.array([0, 1.0, 0]), np.zeros(3))
    assert out[1] == pytest.approx(law.clip(1e9, 1))
    assert law.integral[1] == pytest.approx(100.0 * 0.01 * 1.0)  # the first sample only
    clamped = law.integral[1]
    law.update(np.array([0, -1.0, 0]), np.zeros(3))  # the error turns: integration resumes
    assert law.integral[1] < clamped


def test_bad_gains_are_refused():
    with pytest.raises(ValueError, match="kp"):
        PidGains(kp=float("nan"), ki=0, kd=0, tf_s=0)
    with pytest.raises(ValueError, match="tf_s"):
        PidGains(kp=1, ki=0, kd=0, tf_s=-1)
