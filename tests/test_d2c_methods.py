"""The d2c methods beside the thesis's ZOH (§4.6, §5.6): each inverts python-control's
forward conversion of the same name, eq. 5.6-1 included."""

import control
import numpy as np
import pytest

import thesis
from identification import d2c, d2c_methods
from tasrobot.cli import main

DT = thesis.SECTION_5_6_SAMPLE_TIME_S
EQ_5_6 = thesis.EQ_5_6_BODY_INERTIA
#: python-control's forward conversion for each method.
FORWARD = {"zoh": "zoh", "tustin": "tustin", "matched": "matched"}


def _discrete(pulse) -> control.TransferFunction:
    return control.tf(list(pulse.num), list(pulse.den), DT)


def _max_response_error(g_back, g) -> float:
    """Largest relative difference of two discrete models' responses up to Nyquist."""
    w = np.logspace(-2, np.log10(0.99 * np.pi / DT), 200)
    z = np.exp(1j * w * DT)
    return float(np.max(np.abs(g_back(z) - g(z)) / np.abs(g(z))))


def _monic_minimal(g):
    g = control.minreal(g, tol=1e-7, verbose=False)
    num, den = np.asarray(g.num[0][0]), np.asarray(g.den[0][0])
    return np.trim_zeros(num / den[0], "f"), den / den[0]


def _round_trip(g, method: str):
    res = d2c_methods.convert(g, method)
    back = control.sample_system(control.tf(res.num, res.den), DT, FORWARD[method])
    return res, back


@pytest.mark.parametrize("inertia", ["min", "max"])
@pytest.mark.parametrize("method", ["zoh", "tustin"])
def test_eq_5_6_sampled_back_gives_the_thesis_model(inertia, method):
    g = _discrete(EQ_5_6[inertia])
    res, back = _round_trip(g, method)
    num, den = _monic_minimal(back)
    assert den == pytest.approx(np.asarray(EQ_5_6[inertia].den), abs=1e-6)
    assert num == pytest.approx(np.asarray(EQ_5_6[inertia].num), abs=1e-6)
    assert _max_response_error(back, g) < 1e-6


def test_eq_5_6_1_zoh_raises_the_order_by_its_negative_pole():
    g = _discrete(EQ_5_6["min"])
    assert np.sum(np.roots(EQ_5_6["min"].den).real < 0) == 1
    with pytest.raises(ValueError, match="negative real axis"):
        d2c.d2c(g)
    res = d2c_methods.convert(g, "zoh")
    assert res.added_order == 1
    assert len(res.den) == len(EQ_5_6["min"].den) + 1
    poles = np.roots(res.den)
    nyquist = poles[np.abs(np.abs(poles.imag) - np.pi / DT) < 1e-6 * np.pi / DT]
    assert nyquist.size == 2  # the negative pole became a pair on the Nyquist line
    lam = np.roots(EQ_5_6["min"].den).real.min()
    assert nyquist.real == pytest.approx([np.log(-lam) / DT] * 2, rel=1e-9)


def test_zoh_without_a_negative_pole_is_the_thesis_conversion():
    g = control.tf([0.02, 0.015], [1.0, -1.6, 0.63], DT)
    res = d2c_methods.convert(g, "zoh")
    ref = d2c.d2c(g)
    assert res.added_order == 0
    assert res.num == pytest.approx(list(ref.num[0][0]), rel=1e-12)
    assert res.den == pytest.approx(list(ref.den[0][0]), rel=1e-12)


def test_zoh_with_two_negative_poles_adds_two_and_samples_back():
    g = control.tf([0.1, 0.02, 0.01], np.poly([-0.3, -0.6, 0.9]), DT)
    res, back = _round_trip(g, "zoh")
    assert res.added_order == 2
    assert _max_response_error(back, g) < 1e-6


def test_zoh_refuses_a_repeated_negative_pole_and_a_delay():
    with pytest.raises(ValueError, match="repeated|negative real axis"):
        d2c_methods.convert(control.tf([1.0], np.poly([-0.5, -0.5, 0.8]), DT), "zoh")
    with pytest.raises(ValueError, match="z = 0"):
        d2c_methods.convert(control.tf([1.0], np.poly([0.0, -0.5]), DT), "zoh")


def test_known_continuous_system_comes_back_by_each_method():
    gc = control.tf([3.0, 30.0], [1.0, 7.0, 10.0])  # zero at -10, poles -2 and -5
    for method in d2c_methods.METHODS:
        gd = control.sample_system(gc, DT, FORWARD[method])
        res = d2c_methods.convert(gd, method)
        assert res.added_order == 0
        num, den = np.asarray(res.num), np.asarray(res.den)
        assert np.sort(np.roots(den).real) == pytest.approx([-5.0, -2.0], rel=1e-8)
        assert np.polyval(num, 0.0) / np.polyval(den, 0.0) == pytest.approx(3.0, rel=1e-8)


def test_matched_refuses_what_has_no_matched_pre_image():
    with pytest.raises(ValueError, match="z = -0.0765"):
        d2c_methods.convert(_discrete(EQ_5_6["min"]), "matched")
    with pytest.raises(ValueError, match="z = 1"):
        d2c_methods.convert(control.tf([0.1], [1.0, -1.0], DT), "matched")
    with pytest.raises(ValueError, match="unknown conversion method"):
        d2c_methods.convert(_discrete(EQ_5_6["min"]), "foh")


def test_tustin_refuses_a_pole_at_minus_one():
    with pytest.raises(ValueError, match="z = -1"):
        d2c_methods.convert(control.tf([1.0], [1.0, 1.0], DT), "tustin")


def _convert(num, den, dt, *, integrator=False, method="zoh"):
    return d2c_methods.conversion(
        num, den, dt, integrator=integrator, integrator_tol=0.02, method=method
    ).to_dict()


def test_conversion_of_the_command():
    m = thesis.EQ_4_7_DISCRETE["elbow"]
    c = thesis.EQ_4_7_5_CONTINUOUS["elbow"]
    out = _convert(
        list(m.num), list(np.poly(m.poles)), thesis.EQ_4_7_CONVERSION_DT_S, integrator=True
    )
    assert set(out) >= {"num", "den", "thesis_form", "method", "added_order"}
    assert out["den"][-1] == 0.0
    assert out["thesis_form"]["T4"] == pytest.approx(c.t4_s, rel=5e-3)
    assert out["thesis_form"]["k"] == pytest.approx(c.k_zoh, rel=1e-3)
    stable = _convert([0.1], [1.0, -0.5], 0.1)
    assert "thesis_form" not in stable
    assert stable["den"] == pytest.approx([1.0, np.log(2) / 0.1])
    tustin = _convert([0.1], [1.0, -0.999], 0.1, integrator=True, method="tustin")
    assert tustin["den"][-1] == 0.0
    with pytest.raises(ValueError, match="dt"):
        _convert([0.1], [1.0, -0.5], 0.0)


def test_command_converts_eq_5_6_1_and_refuses_matched_in_one_line(capsys):
    eq = EQ_5_6["min"]
    argv = ["d2c", "--num", *map(str, eq.num), "--den", *map(str, eq.den), "--dt", str(DT)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "order was raised by 1" in out and "method: zoh" in out
    assert main([*argv, "--method", "tustin"]) == 0
    assert "order was raised" not in capsys.readouterr().out
    assert main([*argv, "--method", "matched"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no matched pre-image" in err[0]
