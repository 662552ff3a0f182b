"""The second-order form k/(s(a2 s² + a1 s + 1)) of a model, real whatever its poles."""

import control
import numpy as np
import pytest
import scipy.stats

from identification import dc_motor
from identification import second_order as so
from identification import uncertainty as unc


@pytest.mark.parametrize("a1, a2", [(0.072, 0.00126), (0.02, 0.0004), (0.1, 0.0009)])
def test_poles_are_the_roots_of_the_denominator(a1, a2):
    t3, t4, wn, zeta = so.split_of(a1, a2)
    roots = np.roots([a2, a1, 1.0])
    if np.all(np.isreal(roots)):
        assert sorted(-1.0 / roots.real) == pytest.approx([t3, t4], rel=1e-9)
        assert wn is None and zeta is None
    else:
        w, z = control.damp(control.tf([1.0], [a2, a1, 1.0]))[:2]
        assert (wn, zeta) == pytest.approx((w[0], z[0]), rel=1e-9)
        assert t3 is None and t4 is None


def _fd_std(f, x, cov, h=1e-7):
    """The delta method's std by central differences (an independent gradient)."""
    g = np.array([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(3)])
    return float(np.sqrt(g @ cov @ g))


@pytest.mark.parametrize("a1, a2", [(0.08, 0.0012), (0.02, 0.0004)])
def test_intervals_by_the_delta_method_match_finite_differences(a1, a2):
    cov = np.array([[1e-4, 2e-7, 1e-8], [2e-7, 4e-6, 5e-8], [1e-8, 5e-8, 1e-9]])
    form = so.from_covariance("grey-box", 3.0, a1, a2, [(cov, 1000)])
    x = np.array([3.0, a1, a2])
    t = float(scipy.stats.t.ppf(0.975, 1000))
    assert form.interval("T3_plus_T4").std == pytest.approx(2e-3)
    assert form.interval("k").ci95[1] == pytest.approx(3.0 + t * 1e-2)
    if form.complex_poles:
        keys = {"wn": lambda v: 1 / np.sqrt(v[2]), "zeta": lambda v: v[1] / (2 * np.sqrt(v[2]))}
    else:
        keys = {
            "T3": lambda v: min(-1 / np.roots([v[2], v[1], 1]).real),
            "T4": lambda v: max(-1 / np.roots([v[2], v[1], 1]).real),
        }
    for key, f in keys.items():
        assert form.interval(key).std == pytest.approx(_fd_std(f, x, cov), rel=1e-4), key
        assert form.interval(key).contains(f(x))


def test_several_covariances_give_the_hull():
    small, big = np.eye(3) * 1e-10, np.eye(3) * 1e-8
    a = so.from_covariance("grey-box", 3.0, 0.08, 0.0012, [(small, 1000)])
    b = so.from_covariance("grey-box", 3.0, 0.08, 0.0012, [(small, 1000), (big, 4)])
    for key in ("k", "T3_plus_T4", "T3_times_T4", "T3", "T4"):
        lo, hi = b.interval(key).ci95
        assert lo <= a.interval(key).ci95[0] and hi >= a.interval(key).ci95[1]
        assert hi - lo > a.interval(key).ci95[1] - a.interval(key).ci95[0]


def test_from_uncertainty_keeps_the_model_uncertainty_intervals():
    u = unc.model_uncertainty(3.0, 0.05, 0.02, np.diag([1e-4, 1e-4, 1e-4]), 4000)
    form = so.from_uncertainty("black-box", u)
    assert (form.T3, form.T4) == (0.02, 0.05) and not form.complex_poles
    assert form.interval("T3") == u.T4 and form.interval("T3_plus_T4") == u.T3_plus_T4
    assert "wn" not in form.to_dict() and form.to_dict()["model"] == "black-box"


def test_physical_coefficients_are_eq_4_2_1(body_params):
    from types import SimpleNamespace

    base = SimpleNamespace(**body_params)
    k, a1, a2 = so.physical_coefficients(base)
    motor = dc_motor.DCMotor(
        base.resistance_ohm,
        base.inductance_h,
        base.motor_constant_nm_per_a,
        base.gear,
        base.inertia_kg_m2,
        base.damping_nms_per_rad,
    )
    # the block diagram θ/V = N K/(s[(Ls + R)(Js + b) + N²K²]) multiplied out by python-control
    s = control.tf("s")
    n_k = base.gear * base.motor_constant_nm_per_a
    inner = (motor.inductance_h * s + motor.resistance_ohm) * (
        motor.inertia_kg_m2 * s + motor.damping_nms_per_rad
    ) + n_k**2
    den = np.asarray(inner.num[0][0], dtype=float)
    assert (a1, a2) == pytest.approx((den[1] / den[2], den[0] / den[2]), rel=1e-9)
    assert k == pytest.approx(
        base.identification_gain * base.pot_v_per_rad * n_k / den[2], rel=1e-9
    )


@pytest.mark.parametrize("a1, a2", [(0.08, 0.0012), (0.02, 0.0004)])
def test_zoh_model_is_control_sample_system(a1, a2):
    m = so.zoh_model(3.0, a1, a2, 0.05)
    ref = control.sample_system(control.tf([3.0], [a2, a1, 1.0, 0.0]), 0.05, method="zoh")
    num, den = (np.asarray(p[0][0], dtype=float) for p in (ref.num, ref.den))
    num = np.r_[np.zeros(4 - num.size), num] / den[0]
    assert m.b == pytest.approx(num[1:], rel=1e-8)
    assert m.a == pytest.approx(-den[1:] / den[0], rel=1e-8)
