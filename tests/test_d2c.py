"""ZOH discrete-to-continuous conversion (thesis §4.6, App. C, eqs 4.7-1..5)."""

import re

import control
import numpy as np
import pytest

import thesis
from identification import d2c

T = thesis.EQ_4_7_CONVERSION_DT_S
# Eqs 4.7-1..3 (numerator, poles) and 4.7-5a..c (b2, b1, T3, T4), b1 signs as Appendix C
# gives them (the body's printed + is a typo, docs/thesis-errata.md#appendix-c), and the
# ZOH-correct gains k.
THESIS = {
    j: (
        list(m.num),
        list(m.poles),
        (c.b2, c.b1, c.t3_s, c.t4_s, c.k_zoh),
    )
    for j, m, c in (
        (j, thesis.EQ_4_7_DISCRETE[j], thesis.EQ_4_7_5_CONTINUOUS[j]) for j in thesis.DC_JOINTS
    )
}


def _monic(g):
    num = np.asarray(g.num[0][0], dtype=float)
    den = np.asarray(g.den[0][0], dtype=float)
    num, den = num / den[0], den / den[0]
    return np.trim_zeros(num, "f"), den


def _assert_same(g1, g2, tol):
    n1, d1 = _monic(g1)
    n2, d2 = _monic(g2)
    assert d1.size == d2.size
    width = max(n1.size, n2.size)
    n1 = np.r_[np.zeros(width - n1.size), n1]
    n2 = np.r_[np.zeros(width - n2.size), n2]
    scale_d = np.max(np.abs(d1))
    scale_n = np.max(np.abs(n1))
    assert np.max(np.abs(d1 - d2)) <= tol * scale_d
    assert np.max(np.abs(n1 - n2)) <= tol * scale_n


@pytest.mark.parametrize("joint", list(THESIS))
@pytest.mark.parametrize("method", ["matrix_log", "appendix_c"])
def test_thesis_models_convert_to_eqs_4_7_5(joint, method):
    num, poles, (b2, b1, t3, t4, k) = THESIS[joint]
    g = control.tf(num, np.poly(poles), T)
    conv = d2c.d2c if method == "matrix_log" else d2c.appendix_c
    form = d2c.thesis_form(conv(g, integrator=True))
    assert form.T3 == pytest.approx(t3, rel=5e-3)
    assert form.T4 == pytest.approx(t4, rel=5e-3)
    assert form.b1 == pytest.approx(b1, rel=5e-3)
    assert form.b2 == pytest.approx(b2, rel=5e-3)
    assert form.k == pytest.approx(k, rel=1e-3)


@pytest.mark.parametrize("joint", list(THESIS))
def test_thesis_gain_is_f1_over_t(joint):
    num, poles, _ = THESIS[joint]
    f1 = sum(num) / ((1 - poles[1]) * (1 - poles[2]))
    form = d2c.thesis_form(d2c.appendix_c(control.tf(num, np.poly(poles), T), integrator=True))
    assert form.k == pytest.approx(f1 / T, rel=1e-12)


def _case_models():
    """One discrete model per Appendix C case (the caller samples each from G(s))."""
    cont = {
        "case1": control.tf([0.3, -2.0, 40.0], np.poly([-0.5, -20.0, -45.0])),
        "case2": control.tf([1.1, -28.0, 2658.0], np.poly([0.0, -19.26, -46.6])),
        "case3": control.tf([0.2, 3.0, 500.0], np.polymul([1.0, 4.0], [1.0, 12.0, 900.0])),
        "case4": control.tf([0.1, 2.0, 300.0], np.polymul([1.0, 0.0], [1.0, 10.0, 625.0])),
    }
    return {name: (g, control.sample_system(g, T, "zoh")) for name, g in cont.items()}


@pytest.mark.parametrize("case", ["case1", "case2", "case3", "case4"])
def test_closed_forms_agree_with_matrix_log(case):
    g_cont, g_disc = _case_models()[case]
    integ = case in ("case2", "case4")
    closed = d2c.appendix_c(g_disc, integrator=integ)
    general = d2c.d2c(g_disc, integrator=integ)
    _assert_same(closed, general, 1e-9)
    _assert_same(closed, g_cont, 1e-8)


def _systems():
    rng = np.random.default_rng(7)
    out = []
    for order in range(1, 6):
        for integrating in (False, True):
            poles = []
            while len(poles) < order - int(integrating):
                if order - int(integrating) - len(poles) >= 2 and rng.random() < 0.4:
                    re, im = -rng.uniform(1, 30), rng.uniform(2, 40)
                    poles += [complex(re, im), complex(re, -im)]
                else:
                    poles.append(-rng.uniform(0.5, 60))
            if integrating:
                poles.append(0.0)
            den = np.real(np.poly(poles))
            zeros = -rng.uniform(1, 50, size=rng.integers(0, order))
            num = rng.uniform(1, 5) * np.real(np.poly(zeros)) * abs(den[-1] or 100.0)
            out.append(
                pytest.param(control.tf(num, den), integrating, id=f"n{order}-i{int(integrating)}")
            )
    return out


@pytest.mark.parametrize("g_cont, integrating", _systems())
def test_round_trip_sample_system_returns_g(g_cont, integrating):
    g = control.sample_system(g_cont, T, "zoh")
    back = d2c.d2c(g, integrator=integrating)
    again = control.sample_system(back, T, "zoh")
    _assert_same(again, g, 1e-9)
    _assert_same(back, g_cont, 1e-7)


def test_integrator_option_snaps_nearest_pole():
    num, poles, _ = THESIS["body"]
    g = control.tf(num, np.poly(poles), T)
    exact = d2c.d2c(g, integrator=True)
    assert exact.den[0][0][-1] == 0.0
    free = d2c.d2c(g)
    # Without snapping, the pole at 0.9999464 maps to s = ln(0.9999464)/T.
    s_poles = np.sort(np.real(control.poles(free)))
    assert s_poles[-1] == pytest.approx(np.log(0.9999464) / T, rel=1e-6)
    with pytest.raises(ValueError, match="integrator"):
        d2c.thesis_form(free)


@pytest.mark.parametrize(
    "den, match",
    [
        (np.poly([0.9, -0.5]), "negative real axis"),
        (np.poly([0.9, 0.0]), "z = 0"),
        (np.poly([1.0, -0.3, 0.5]), "negative real axis"),
    ],
)
def test_no_real_pre_image(den, match):
    g = control.tf([0.1, 0.05], den, T)
    with pytest.raises(ValueError, match=match):
        d2c.d2c(g)


def test_bad_models():
    with pytest.raises(ValueError, match="discrete"):
        d2c.d2c(control.tf([1.0], [1.0, 1.0]))
    with pytest.raises(ValueError, match="proper"):
        d2c.d2c(control.tf([1.0, 0.0, 0.0], [1.0, -0.5], T))
    with pytest.raises(ValueError, match="not real"):
        d2c.d2c(control.tf([0.1], np.real(np.poly([0.9 + 0.2j, 0.9 - 0.2j])), T), integrator=True)
    with pytest.raises(ValueError, match="third-order"):
        d2c.appendix_c(control.tf([0.1], [1.0, -0.5], T))
    with pytest.raises(ValueError, match="negative real"):
        d2c.appendix_c(control.tf([0.1, 0.1, 0.1], np.poly([1.0, -0.2, 0.5]), T))


def test_thesis_form_with_complex_pair():
    g = control.tf([0.1, 2.0, 300.0], np.polymul([1.0, 0.0], [1.0, 10.0, 625.0]))
    form = d2c.thesis_form(g)
    assert form.T3 is None and form.T4 is None
    assert form.wn == pytest.approx(25.0)
    assert form.zeta == pytest.approx(0.2)
    assert form.k == pytest.approx(300.0 / 625.0)
    assert form.b1 == pytest.approx(2.0 / 300.0)
    assert form.b2 == pytest.approx(0.1 / 300.0)
    assert "s^2/25" in str(form)


@pytest.mark.parametrize("k, a, b", [(3000.0, 66.0, 1500.0), (50.0, 4.0, 400.0), (1.0, 0.5, 9.0)])
def test_eq_4_3_4_with_corrected_d_is_exact_zoh(k, a, b):
    bs, as_ = d2c.eq_4_3_4(k, a, b, T)
    g = control.sample_system(control.tf([k], [1.0, a, b, 0.0]), T, "zoh")
    num, den = _monic(g)
    assert np.allclose(bs, num, rtol=1e-10, atol=1e-15)
    assert np.allclose(-as_, den[1:], rtol=1e-12)
    printed, _ = d2c.eq_4_3_4(k, a, b, T, printed_d=True)
    assert np.max(np.abs(printed - num)) > 1e-3 * np.max(np.abs(num))
    # and the inverse gives the plant back
    back = d2c.d2c(control.tf(bs, np.r_[1.0, -as_], T), integrator=True)
    _assert_same(back, control.tf([k], [1.0, a, b, 0.0]), 1e-8)


def test_check_integrator_pole_snaps_only_a_real_pole_near_one():
    from identification.d2c import check_integrator_pole

    assert check_integrator_pole([1.0, -0.999], 0.02) == pytest.approx(0.999)
    with pytest.raises(ValueError, match="z = 2"):
        check_integrator_pole([1.0, -2.0], 0.02)
    with pytest.raises(ValueError, match="not real"):
        check_integrator_pole([1.0, -2.0, 1.01], 0.5)  # z = 1 ± 0.1j
    with pytest.raises(ValueError, match="integrator-tol"):
        check_integrator_pole([1.0, -1.0], 1.5)


def _coefficient_models() -> list[tuple[np.ndarray, np.ndarray]]:
    """Strictly proper third-order G(z) of every pole class the conversions meet: an exact
    and a near integrator with real poles, complex pairs, a pole on the negative axis."""
    rng = np.random.default_rng(7)
    classes = (
        [1.0, 0.6, 0.3],
        [0.99995, 0.45, 0.2],
        [0.999, 0.5 + 0.3j, 0.5 - 0.3j],
        [1.0, 0.7 + 0.2j, 0.7 - 0.2j],
        [0.9, 0.5, 0.2],
        [0.999, 0.5, -0.3],
    )
    return [
        (np.r_[0.0, rng.normal(size=3) * 1e-3], np.real(np.poly(poles)))
        for poles in classes
        for _ in range(2)
    ]


def _same_bits(got: np.ndarray, tf_part) -> bool:
    return np.asarray(got).tobytes() == np.asarray(tf_part, dtype=float).tobytes()


@pytest.mark.parametrize("integrator", [False, True])
def test_the_coefficient_conversions_are_the_transfer_functions_bit_for_bit(integrator):
    """zoh_inverse / appendix_c_coefficients / thesis_form_of give the very coefficients
    and form d2c / appendix_c / thesis_form give through python-control, and refuse what
    they refuse with the same message."""
    pairs = ((d2c.d2c, d2c.zoh_inverse), (d2c.appendix_c, d2c.appendix_c_coefficients))
    outcomes = set()
    for num, den in _coefficient_models():
        g = control.tf(num, den, T)
        for on_tf, on_coefficients in pairs:
            try:
                ref = on_tf(g, integrator=integrator)
            except ValueError as exc:
                with pytest.raises(ValueError, match=re.escape(str(exc))):
                    on_coefficients(num, den, T, integrator=integrator)
                outcomes.add("refused")
                continue
            got = on_coefficients(num, den, T, integrator=integrator)
            assert _same_bits(got[0], ref.num[0][0]) and _same_bits(got[1], ref.den[0][0])
            try:
                form = d2c.thesis_form(ref)
            except ValueError as exc:
                with pytest.raises(ValueError, match=re.escape(str(exc))):
                    d2c.thesis_form_of(*got)
                outcomes.add("no form")
                continue
            assert d2c.thesis_form_of(*got) == form
            outcomes.add("form")
    expected = {"refused", "form"} if integrator else {"refused", "no form", "form"}
    assert outcomes == expected
