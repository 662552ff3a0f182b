"""Tests for controllers.compensation.plants: the thesis's data and the transfer functions built
from it."""

import control
import numpy as np
import pytest

import thesis
from controllers.compensation.plants import (
    DC_JOINTS,
    body_inertia_pulse_tf,
    joint_from_identified,
    lag_tf,
    plant_tf,
    thesis_joint,
)

# eqs 5.2-9..11 and Tables 5.2-2, 5.4-1, 5.5-1, 5.5-4
TABLE = [
    ("body", 0.185, 0.02145, 0.05192, 12.00, -12.25, 4.6, 270, 124, 0.47, 1.0),
    ("shoulder", 0.658, 0.02893, 0.03867, 12.30, -12.50, 8.0, 90, 70, 1.0, 2.2),
    ("elbow", 0.956, 0.01038, 0.07682, 11.75, -12.80, 8.0, 90, 54, 0.47, 1.5),
]


@pytest.mark.parametrize("name,k,ta,tb,qp,qn,d,rng,a,t1,t2", TABLE)
def test_thesis_data(name, k, ta, tb, qp, qn, d, rng, a, t1, t2):
    j = thesis_joint(name)
    assert (j.k, j.ta_s, j.tb_s) == (k, ta, tb)
    assert (j.sat_pos_v, j.sat_neg_v, j.deadspace_v) == (qp, qn, d)
    assert (j.gain, j.t1_s, j.t2_s) == (a, t1, t2)
    assert j.kb_v_per_deg == pytest.approx(20.0 / rng, rel=1e-12)


def test_body_kb_is_20_over_270_not_printed():
    j = thesis_joint("body")
    assert j.kb_v_per_deg == pytest.approx(0.074074, abs=1e-6)
    assert j.kb_printed_v_per_deg == 0.07274


@pytest.mark.parametrize("name", DC_JOINTS)
def test_plant_tf_matches_poles_and_velocity_constant(name):
    j = thesis_joint(name)
    g = j.plant()
    poles = np.sort(np.real(control.poles(g)))
    assert poles == pytest.approx(np.sort([-1 / j.ta_s, -1 / j.tb_s, 0.0]), abs=1e-9)
    # velocity constant: lim s->0 s G(s) = k
    sg = control.tf([1, 0], [1]) * g
    assert float(np.real(sg(1e-9))) == pytest.approx(j.k, rel=1e-6)


def test_lag_tf_dc_and_hf_gain():
    gc = lag_tf(0.47, 1.0)
    assert abs(gc(0)) == pytest.approx(1.0)
    assert abs(gc(1e9j)) == pytest.approx(0.47, rel=1e-6)


def test_disturbance_table_5_3_1():
    assert thesis_joint("shoulder").vd_pos_v == -1.73
    assert thesis_joint("shoulder").vd_neg_v == -2.98
    assert thesis_joint("elbow").vd_pos_v == -0.34
    assert thesis_joint("elbow").vd_neg_v == -2.26
    assert thesis_joint("body").vd_pos_v == 0.0


def test_joint_from_identified_keeps_nonlinear_data():
    j = joint_from_identified("shoulder", 0.7, 0.03, 0.04, source="twin", gain=80)
    assert (j.k, j.ta_s, j.tb_s, j.gain, j.source) == (0.7, 0.03, 0.04, 80, "twin")
    assert j.sat_pos_v == 12.30 and j.deadspace_v == 8.0


def test_table_5_2_2_k_is_slope_over_q():
    # Table 5.2-2 per-direction k = Table 5.2-1 slope / Q
    # (within 0.0015: the slopes are printed to 2-3 figures)
    for name, slope in thesis.TABLE_5_2_1_SLOPES.items():
        j, k = thesis_joint(name), thesis.TABLE_5_2_2_K[name]
        assert slope.pos / j.sat_pos_v == pytest.approx(k.pos, abs=1.5e-3)
        assert slope.neg / j.sat_neg_v == pytest.approx(k.neg, abs=1.5e-3)
        assert (k.pos + k.neg) / 2 == pytest.approx(j.k, abs=1.5e-3)


def test_section_5_6_scaled_velocity_constant():
    # 4.7-1 with T = 0.05: k = 2.961 1/s; /16 = 0.185. The 5.6 models scaled likewise.
    for which, expected in (("min", 0.2048), ("max", 0.2151)):
        g = body_inertia_pulse_tf(which)
        num, den = g.num[0][0], g.den[0][0]
        p1 = np.roots(den)[np.argmin(np.abs(np.roots(den) - 1))].real
        rest = np.polydiv(den, [1.0, -p1])[0]
        k = np.polyval(num, 1.0) / np.polyval(rest, 1.0) / g.dt
        assert k == pytest.approx(expected, rel=2e-3)
    assert body_inertia_pulse_tf("min", scaled=False).num[0][0][0] == pytest.approx(0.0419657)


@pytest.mark.parametrize(
    "call",
    [
        lambda: thesis_joint("wrist"),
        lambda: plant_tf(-1, 0.1, 0.1),
        lambda: lag_tf(-1, 1),
        lambda: body_inertia_pulse_tf("mid"),
    ],
)
def test_bad_input(call):
    with pytest.raises(ValueError):
        call()


def test_complex_pole_identified_plant():
    # k/(s(s²/wn² + 2ζ s/wn + 1)) for an identified pair of complex poles
    j = joint_from_identified("body", 0.19, wn_rad_s=15.0, zeta=0.8)
    poles = control.poles(j.plant())
    assert sorted(np.abs(poles))[1:] == pytest.approx([15.0, 15.0], rel=1e-9)
    assert np.min(np.real(poles[np.abs(poles) > 1])) == pytest.approx(-12.0, rel=1e-9)
    with pytest.raises(ValueError, match="both"):
        joint_from_identified("body", 0.19, wn_rad_s=15.0)


def test_python_control_is_imported_where_a_transfer_function_is_made():
    """In a fresh process: the plants and the gain report load without python-control (a
    command that only reads the thesis's data waits for none of it); a plant loads it."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from controllers.compensation import gain, plants\n"
        "print('control' in sys.modules)\n"
        "plants.thesis_joint('elbow').plant()\n"
        "print('control' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "True"]
