"""Tests for controllers.compensation.analysis: exact margins against python-control, and the
thesis's
asymptotic reading against Tables 5.5-2 / 5.5-4."""

import math

import control
import numpy as np
import pytest

from controllers.compensation.analysis import (
    asymptotic_magnitude,
    asymptotic_margins,
    exact_margins,
    joint_loop,
    loop_tf,
)
from controllers.compensation.plants import (
    DC_JOINTS,
    thesis_joint,
    thesis_table_5_5_2,
    thesis_table_5_5_4_margins,
)


@pytest.mark.parametrize("name", DC_JOINTS)
@pytest.mark.parametrize("compensated", [False, True])
def test_exact_margins_agree_with_control_margin(name, compensated):
    loop = joint_loop(thesis_joint(name), compensated=compensated)
    m = exact_margins(loop)
    gm, pm, wcg, wcp = control.margin(loop)
    assert m.gain_margin_db == pytest.approx(20 * math.log10(gm), abs=1e-3)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-3)
    assert m.phase_crossover_rad_s == pytest.approx(wcg, rel=1e-5)
    assert m.gain_crossover_rad_s == pytest.approx(wcp, rel=1e-5)


def test_exact_margins_analytic_second_order():
    # L = K/(s(s+1)): |L(jw)| = 1 at w^4 + w^2 = K^2; PM = 180 - 90 - atan(w)
    k = 4.0
    w = math.sqrt((-1 + math.sqrt(1 + 4 * k**2)) / 2)
    m = exact_margins(control.tf([k], [1, 1, 0]))
    assert m.gain_crossover_rad_s == pytest.approx(w, rel=1e-9)
    assert m.phase_margin_deg == pytest.approx(90 - math.degrees(math.atan(w)), abs=1e-6)
    assert math.isinf(m.gain_margin_db)


def test_uncompensated_shoulder_barely_stable_exactly():
    m = exact_margins(joint_loop(thesis_joint("shoulder"), compensated=False))
    assert m.phase_margin_deg == pytest.approx(7.94, abs=0.05)
    assert m.gain_margin_db == pytest.approx(2.36, abs=0.05)


@pytest.mark.parametrize("name", DC_JOINTS)
@pytest.mark.parametrize("compensated", [False, True])
def test_asymptotic_margins_reproduce_thesis_tables(name, compensated):
    table = thesis_table_5_5_4_margins() if compensated else thesis_table_5_5_2()
    ref = table[name]
    m = asymptotic_margins(joint_loop(thesis_joint(name), compensated=compensated))
    if ref["phase_margin_deg"] is None:  # printed as "unstable"
        assert m.phase_margin_deg < 0 and m.gain_margin_db < 0
        return
    assert m.gain_margin_db == pytest.approx(ref["gain_margin_db"], abs=1.0)
    assert m.phase_margin_deg == pytest.approx(ref["phase_margin_deg"], abs=4.5)


def test_asymptotic_magnitude_corners():
    loop = loop_tf(10.0, 1.0, 0.1, 0.0)  # 10/(s(0.1s+1))
    w = np.array([1.0, 10.0, 100.0])
    assert asymptotic_magnitude(loop, w) == pytest.approx([10.0, 1.0, 0.01], rel=1e-9)


def test_body_asymptotic_analytic():
    # asymptotic crossover in the -40 dB/dec segment: w = sqrt(A k / Tb)
    j = thesis_joint("body")
    m = asymptotic_margins(joint_loop(j, compensated=False))
    assert m.gain_crossover_rad_s == pytest.approx(math.sqrt(j.gain * j.k / j.tb_s), rel=1e-6)


def test_bad_input():
    with pytest.raises(ValueError):
        loop_tf(0.0, 1.0, 0.1, 0.1)
    with pytest.raises(ValueError):
        exact_margins(control.tf([1], [1, 1], 0.1))


def test_plots_draw():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from controllers.compensation.analysis import bode_plot, step_plot
    from controllers.compensation.loop_sim import simulate_step

    ax_m, ax_p = bode_plot(joint_loop(thesis_joint("body")))
    assert len(ax_m.lines) >= 2
    ax = step_plot({"body": simulate_step(thesis_joint("body"), duration_s=2.0)})
    assert len(ax.lines) >= 1


def test_bode_plot_writes_the_exact_margins_on_the_axes():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from controllers.compensation.analysis import bode_plot

    loop = joint_loop(thesis_joint("shoulder"))
    m = exact_margins(loop)
    ax_m, ax_p = bode_plot(loop)
    texts = [t.get_text() for t in ax_m.texts + ax_p.texts]
    assert f"GM {m.gain_margin_db:.1f} dB\nat {m.phase_crossover_rad_s:.3g} rad/s" in texts
    assert f"PM {m.phase_margin_deg:.1f}°\nat {m.gain_crossover_rad_s:.3g} rad/s" in texts


def test_settling_time_of_a_first_order_step_is_tau_ln_50():
    from controllers.compensation.analysis import settling_time_s

    tau = 0.7
    t = np.linspace(0.0, 10.0, 20001)
    c = 3.0 * (1.0 - np.exp(-t / tau))
    # exact: |c - 3| = 0.02 * 3  <=>  t = tau ln 50
    assert settling_time_s(t, c, final=3.0) == pytest.approx(tau * math.log(50.0), abs=1e-4)
    # a 5 % band and a downward step
    assert settling_time_s(t, -c, final=-3.0, band=0.05) == pytest.approx(
        tau * math.log(20.0), abs=1e-4
    )


def test_settling_time_of_an_underdamped_step_is_its_last_band_entry():
    from controllers.compensation.analysis import settling_time_s

    zeta, wn = 0.2, 4.0
    sys = control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])
    t = np.linspace(0.0, 12.0, 60001)
    _, y = control.step_response(sys, t)
    ts = settling_time_s(t, y, final=1.0)
    after = t >= ts + 1e-3
    assert np.all(np.abs(y[after] - 1.0) <= 0.02 + 1e-9)
    assert np.abs(np.interp(ts, t, y) - 1.0) == pytest.approx(0.02, abs=1e-4)
    # the envelope estimate 4/(zeta wn) bounds it from above
    assert 0.5 * 4.0 / (zeta * wn) < ts <= 4.0 / (zeta * wn)


def test_settling_time_bad_and_degenerate_input():
    from controllers.compensation.analysis import settling_time_s

    with pytest.raises(ValueError, match="equal 1-D"):
        settling_time_s([0.0, 1.0], [0.0])
    with pytest.raises(ValueError, match="band"):
        settling_time_s([0.0, 1.0], [0.0, 1.0], band=0.0)
    assert math.isnan(settling_time_s([0.0, 1.0], [1.0, 1.0]))  # no step
    assert math.isnan(settling_time_s([0.0, 1.0, 2.0], [0.0, 1.0, 0.5], final=1.0))


@pytest.mark.parametrize("name", ["body", "shoulder", "elbow"])
def test_negative_margins_are_named_and_the_thesis_design_is_not(name):
    stable = exact_margins(joint_loop(thesis_joint(name)))
    assert stable.gain_margin_db > 0 and stable.phase_margin_deg > 0 and stable.warning is None
    unstable = exact_margins(joint_loop(thesis_joint(name), gain=50 * thesis_joint(name).gain))
    assert unstable.gain_margin_db < 0 and unstable.phase_margin_deg < 0
    assert unstable.warning.startswith("negative exact margins (gain margin -")
    assert "the closed loop is unstable" in unstable.warning
