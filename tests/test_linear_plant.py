"""Each law's step on the linear plant against python-control's closed loop (within 2 %)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from controllers.compensation.plants import thesis_joint
from controllers.digital.computed_torque import ComputedTorqueLaw, linear_inverse
from controllers.digital.independent import IndependentLaw, pd_gains
from controllers.digital.lag_law import LagLaw
from controllers.digital.linear_plant import simulate_linear
from controllers.digital.pid import PidGains, PidLaw
from controllers.digital.self_tuning import SelfTuningLaw, arx_prior
from thesis import DC_JOINTS

T = 0.005
N = 600


def _plants():
    return {j: thesis_joint(j).plant() for j in DC_JOINTS}


def _reference(controller_r, controller_y, plant, step, n=N):
    """y/r = Cr Pd / (1 + Cy Pd), stepped by python-control."""
    pd = control.ss(control.c2d(plant, T, "zoh"))
    cy = control.ss(
        controller_y if isinstance(controller_y, control.LTI) else control.tf(controller_y, 1, T)
    )
    cr = control.ss(
        controller_r if isinstance(controller_r, control.LTI) else control.tf(controller_r, 1, T)
    )
    closed = control.feedback(pd, cy) * cr
    _, y = control.step_response(closed, T=np.arange(n) * T)
    return step * np.squeeze(y)


def _close(run_y, ref_y, step):
    assert np.max(np.abs(run_y - ref_y)) <= 0.02 * abs(step)


def _z():
    return control.tf([1, 0], [1], T)


def _rate_tf(tf_s):
    a = tf_s / (tf_s + T)
    z = _z()
    return (1 - a) / T * (z - 1) / (z - a)


@pytest.mark.parametrize("joint", ["elbow"])
def test_lag_law_matches_python_control(joint):
    j = thesis_joint(joint)
    law = LagLaw((joint,), T)
    step = 0.02
    run = simulate_linear(law, _plants(), _refs(joint, step), N)
    z, a = _z(), np.exp(-T / j.t2_s)
    ratio = j.t1_s / j.t2_s
    c = j.gain * (ratio + (1 - ratio) * (1 - a) / (z - a))
    _close(run.pots_v[:, DC_JOINTS.index(joint)], _reference(c, c, j.plant(), step), step)


def _refs(joint, step):
    r = [0.0, 0.0, 0.0]
    r[DC_JOINTS.index(joint)] = step
    return tuple(r)


def test_pid_law_matches_python_control():
    plant = thesis_joint("shoulder").plant()
    g = PidGains(kp=7.5, ki=22.4, kd=0.62, tf_s=0.0083)
    law = PidLaw({"shoulder": g}, T)
    step = 0.01
    run = simulate_linear(law, _plants(), _refs("shoulder", step), N)
    z = _z()
    a, b = g.tf_s / (g.tf_s + T), g.kd / (g.tf_s + T)
    c = g.kp + g.ki * T * z / (z - 1) + b * (z - 1) / (z - a)
    _close(run.pots_v[:, 1], _reference(c, c, plant, step), step)


def test_independent_law_matches_python_control():
    j = thesis_joint("elbow")
    kp, kd = pd_gains(j.k, max(j.ta_s, j.tb_s), 6.0, 0.9)
    law = IndependentLaw({"elbow": (kp, kd)}, T, gravity=None, filter_s=0.02)
    step = 0.05
    run = simulate_linear(law, _plants(), _refs("elbow", step), N)
    cy = kp + kd * _rate_tf(0.02)
    _close(run.pots_v[:, 2], _reference(kp, cy, j.plant(), step), step)


def test_computed_torque_law_matches_python_control():
    joints = [thesis_joint(n) for n in DC_JOINTS]
    taus = tuple(max(j.ta_s, j.tb_s) for j in joints)
    inverse = linear_inverse(tuple(j.k for j in joints), taus)
    law = ComputedTorqueLaw(("body",), T, inverse, wn_rad_s=4.0, zeta=1.0, filter_s=0.02)
    step = 0.05
    run = simulate_linear(law, _plants(), _refs("body", step), N)
    k, tau = joints[0].k, taus[0]
    a1, a2 = tau * law.kp / k, (tau * law.kd - 1) / k
    cy = a1 + a2 * _rate_tf(0.02)
    _close(run.pots_v[:, 0], _reference(a1, cy, joints[0].plant(), step), step)


def test_self_tuning_law_fixed_matches_python_control_and_places_the_poles():
    plant = thesis_joint("body").plant()
    t = 0.02
    law = SelfTuningLaw("body", t, arx_prior(plant, t), wn_rad_s=5.0, adapt=False)
    step = 0.05
    n = 200
    run = simulate_linear(law, _plants(), _refs("body", step), n)
    rr, ss, t0, _ = law.rst
    zr = control.tf(rr, [1, 0, 0], t)
    cr = control.tf(t0 * law.ao, [1, 0, 0], t) / zr
    cy = control.tf(ss, [1, 0, 0], t) / zr
    pd = control.c2d(plant, t, "zoh")
    closed = control.feedback(control.ss(pd), control.ss(cy)) * control.ss(cr)
    _, y = control.step_response(closed, T=np.arange(n) * t)
    _close(run.pots_v[:, 0], step * np.squeeze(y), step)
    wanted = np.sort_complex(np.roots(np.polymul(law.am, law.ao)))
    got = np.sort_complex(
        np.roots(np.polyadd(np.polymul(pd.den[0][0], rr), np.polymul(pd.num[0][0], ss)))
    )
    assert np.allclose(got, wanted, atol=1e-6)


def test_self_tuning_law_adapts_from_a_wrong_prior():
    """Started at twice the plant's gain, the estimate moves toward the plant's."""
    plant = thesis_joint("body").plant()
    t = 0.02
    true = arx_prior(plant, t)
    wrong = true.copy()
    wrong[:3] *= 2.0
    law = SelfTuningLaw("body", t, wrong, wn_rad_s=5.0)
    simulate_linear(law, _plants(), _refs("body", 5.0), 300)
    assert law.updates > 0
    assert abs(np.sum(law.theta[:3]) / np.sum(true[:3]) - 1) < 0.5 * abs(2.0 - 1.0)
