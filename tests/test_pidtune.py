"""The PID tuner meets its target phase margin (python-control's margin on the same loop)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from controllers.compensation.plants import thesis_joint
from controllers.digital.pid import PidGains
from controllers.digital.pidtune import closed_loop_radius, pid_tf, tune_pid

T = 0.005


def test_tuned_to_a_bandwidth_meets_the_phase_margin_there():
    plant = thesis_joint("elbow").plant()
    tuning = tune_pid(plant, T, phase_margin_deg=50.0, bandwidth_rad_s=8.0)
    loop = pid_tf(tuning.gains, T) * control.c2d(plant, T, "zoh")
    gm, pm, wg, wp = control.margin(loop)
    assert pm == pytest.approx(50.0, abs=0.5)
    assert wp == pytest.approx(8.0, rel=0.01)
    assert closed_loop_radius(tuning.gains, plant, T) < 1.0


def test_the_stability_check_fires_on_a_reversed_gain_and_not_on_the_tuned_one():
    plant = thesis_joint("shoulder").plant()
    good = PidGains(kp=7.5, ki=22.4, kd=0.62, tf_s=0.0083)
    assert closed_loop_radius(good, plant, T) < 1.0
    closed = control.feedback(pid_tf(good, T) * control.c2d(plant, T, "zoh"), 1)
    assert np.max(np.abs(control.poles(closed))) == pytest.approx(
        closed_loop_radius(good, plant, T), abs=1e-6
    )
    bad = PidGains(kp=-20.0, ki=22.4, kd=0.62, tf_s=0.0083)
    assert closed_loop_radius(bad, plant, T) > 1.0


def test_bad_targets_are_refused():
    plant = thesis_joint("body").plant()
    with pytest.raises(ValueError, match="phase_margin_deg"):
        tune_pid(plant, T, phase_margin_deg=5.0)
    with pytest.raises(ValueError, match="bandwidth_rad_s"):
        tune_pid(plant, T, bandwidth_rad_s=1e4)
