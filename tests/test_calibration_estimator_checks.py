"""§4.7's estimator behaviour, on the thesis's own models and on the twin
(calibration/estimator_checks.py; docs/thesis-errata.md#rls-quantisation)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal
from conftest import offset_scene

import thesis
from calibration import estimator_checks as ec
from calibration.measured import identification_record
from identification import arx, d2c, validate
from identification.experiment import run_experiment, thesis_settings
from twin.system import Twin


def _arx(poles, dt: float = 0.05) -> arx.ArxModel:
    a = -np.real(np.poly(poles))[1:]
    return arx.ArxModel(b=np.array([0.02, 0.03, 0.02]), a=a, dt=dt)


@pytest.mark.parametrize(
    ("poles", "cls", "defect"),
    [
        ((1.0, 0.4, 0.1), "convertible", 0.0),
        ((0.9999, 0.4, -0.27), "negative real", 0.27),
        ((1.0, 0.2 + 0.03j, 0.2 - 0.03j), "complex", 0.03),
        ((1.0, 0.4, 0.0), "negative real", 0.0),
    ],
)
def test_pole_class_names_the_appendix_c_obstacle(poles, cls, defect) -> None:
    got, d, rest = ec.pole_class(_arx(poles))
    assert got == cls and d == pytest.approx(defect, abs=1e-9)
    assert len(rest) == 2


def test_the_thesis_model_without_quantisation_recovers_eqs_4_7_1_to_5() -> None:
    """The reference plant is eqs 4.7-1..3: RLS recovers its poles, Appendix C eq. 4.7-5."""
    for joint in thesis.DC_JOINTS:
        rec = ec.thesis_model_record(joint, quantise=False, limit_code=None)
        check = ec.check_record(rec)
        printed = sorted(thesis.EQ_4_7_DISCRETE[joint].poles[1:])
        assert sorted(p[0] for p in check.rls_poles) == pytest.approx(
            printed, abs=1e-4
        )  # P0 = 100·I's prior
        assert check.pole_class == "convertible" and check.theta_shift_pct < 0.01
        assert check.optimum_theta_shift_pct < 0.01
        assert abs(check.k_shift_pct) < 0.01 and abs(check.t3_shift_pct) < 0.01
        assert check.model_shift_pct == max(abs(check.k_shift_pct), abs(check.t3_shift_pct),
                                            abs(check.t4_shift_pct))  # fmt: skip
        # the ZOH-correct form of eq. 4.7-5 at the 0.05 s it was converted with
        # (docs/thesis-errata.md#elbow-clock): T3, T4 as printed
        gz = check.rls_form
        assert gz is not None
        model = thesis.EQ_4_7_5_CONTINUOUS[joint]
        if rec.sample_interval_s == thesis.EQ_4_7_CONVERSION_DT_S:
            assert (gz.T3, gz.T4) == pytest.approx((model.t3_s, model.t4_s), rel=2e-3)
            assert gz.k == pytest.approx(model.k_zoh, rel=2e-3)


def test_quantisation_alone_gives_the_thesis_model_a_negative_pole() -> None:
    """The errata's evidence: the 12-bit ADC turns the printed body and elbow models'
    small pole negative; the shoulder's (0.178) survives."""
    checks = {j: ec.check_record(ec.thesis_model_record(j)) for j in thesis.DC_JOINTS}
    classes = {j: c.pole_class for j, c in checks.items()}
    assert classes == {"body": "negative real", "shoulder": "convertible", "elbow": "negative real"}
    # ... while the optimum is within §4.7's "about 2 %" (docs/thesis-errata.md#refinement-shift)
    assert checks["body"].optimum_theta_shift_pct < 2.5
    assert checks["shoulder"].optimum_theta_shift_pct < 2.5


def test_a_drive_torque_noise_restores_the_pole_and_shrinks_p() -> None:
    """What plant would behave as §4.7 reports: ARX-type noise of 10 codes per sample (a
    random drive torque) makes the body's RLS model convert and P reach §4.7's range."""
    noisy = ec.thesis_model_record("body", torque_noise_codes=10.0, seed=1)
    check = ec.check_record(noisy, refine=False)
    assert check.pole_class == "convertible" and check.p_within_decade
    assert math.isnan(check.theta_shift_pct) and check.descent_form is None
    quiet = ec.check_record(ec.thesis_model_record("body"), refine=False)
    assert not quiet.p_within_decade and quiet.p_decades_outside > 1.0


def test_table_5_2_2s_offset_with_a_smaller_torque_noise_gives_section_4_7s_estimates() -> None:
    """The plant closest to §4.7 found: the printed models with the drive offset Table 5.2-2
    implies and a drive-torque noise of 3 codes per sample: all three RLS models convert,
    P within a decade of §4.7's range, the elbow's record its 1426 samples."""
    for joint, offset_v in zip(thesis.DC_JOINTS, (-0.128, -0.142, -0.257), strict=True):
        rec = ec.thesis_model_record(joint, drive_offset_v=offset_v, torque_noise_codes=3.0, seed=0)
        check = ec.check_record(rec, refine=False)
        assert check.pole_class == "convertible" and check.p_within_decade, joint
        if joint == "elbow":
            assert check.samples == 1426 and not check.stopped_by_limit


@pytest.mark.slow
def test_with_that_noise_the_refinement_moves_far_more_than_2_percent() -> None:
    noisy = ec.thesis_model_record("body", torque_noise_codes=10.0, seed=1)
    assert ec.check_record(noisy).optimum_theta_shift_pct > 10.0


def test_the_integrated_prbs_reaches_the_limit_before_the_thesis_counts() -> None:
    """Rotation 0, the 1843-code limit: the thesis's shoulder and elbow models stop at
    752 and 182 samples; the body's runs 4095. A drive offset of Table 5.2-2's size lets
    the elbow run its 1426 (docs/thesis-errata.md#drive-offset)."""
    counts = {j: ec.thesis_model_record(j).output_codes.size for j in thesis.DC_JOINTS}
    assert counts == {"body": 4095, "shoulder": 752, "elbow": 182}
    offset = ec.thesis_model_record("elbow", drive_offset_v=-0.257)
    assert offset.output_codes.size == 1426 and not offset.stopped_by_limit
    check = ec.check_record(offset)
    assert check.pole_class == "convertible" and check.count_ok


def test_steepest_descent_lowers_the_output_error_and_stops_where_no_step_helps() -> None:
    """§4.7's method on a quantised record of the printed shoulder model: the cost falls,
    θ moves little; from the exact optimum of a noise-free record it does not move."""
    rec = ec.thesis_model_record("shoulder")
    x, y = rec.input_codes.astype(float), rec.output_codes.astype(float)
    ls = arx.recursive_least_squares(x, y, rec.sample_interval_s, p0=100.0).model
    sd = ec.steepest_descent(ls, x, y, iterations=20)
    assert sd.cost_ratio < 1.0 and sd.iterations >= 1
    assert sd.fit_after_percent >= sd.fit_before_percent
    assert sd.theta_shift_pct < 2.0
    exact = ec.thesis_model_record("shoulder", quantise=False, limit_code=None)
    xe, ye = exact.input_codes.astype(float), exact.output_codes.astype(float)
    model = thesis.EQ_4_7_DISCRETE["shoulder"]
    den = np.real(np.poly([1.0, *model.poles[1:]]))
    truth = arx.ArxModel(b=np.array(model.num), a=-den[1:], dt=0.05)
    still = ec.steepest_descent(truth, xe, ye, iterations=5)
    assert still.theta_shift_pct < 1e-6 and still.cost_ratio == pytest.approx(1.0, abs=1e-6)


def test_decades_outside_the_section_4_7_range() -> None:
    assert ec._decades_outside(np.array([1e-9, 1e-5])) == 0.0
    assert ec._decades_outside(np.array([1e-8, 1e-3])) == pytest.approx(2.0)
    assert ec._decades_outside(np.array([1e-11, 1e-6])) == pytest.approx(2.0)


@pytest.fixture(
    scope="module",
    params=[("elbow",), pytest.param(thesis.DC_JOINTS, marks=pytest.mark.slow)],
    ids=["elbow", "every-joint"],
)
def twin_checks(request) -> list[ec.EstimatorCheck]:
    """The §4.7 checks on the twin: the elbow's record (the shortest of the three) in the
    default suite, every joint's in ``-m slow``."""
    return ec.measure_checks(None, joints=request.param)


def test_the_twin_checks_are_consistent_with_their_records(twin_checks) -> None:
    for c in twin_checks:
        assert c.pole_class in ec.POLE_CLASSES
        assert (c.pole_defect == 0.0) == (c.pole_class == "convertible")
        assert c.stopped_by_limit == (c.samples < c.requested_samples)
        assert c.requested_samples == thesis.SECTION_4_7_SETTINGS[c.joint].samples
        assert c.count_ok  # the thesis's count, or a stop at the limit (its reason)
        assert len(c.p_diag_final) == 6 and all(p > 0 for p in c.p_diag_final)
        if c.pole_class == "convertible":
            assert c.rls_form is not None
        else:  # no eq. 5.1-1 form with real T3, T4 (App. C refuses, or case 4's pair)
            try:
                form = d2c.thesis_form(d2c.appendix_c(c.rls_model().tf(), integrator=True))
            except ValueError:
                continue
            assert c.pole_class == "complex" and form.T3 is None


def test_figures_carry_the_thesis_values_and_the_measured_ones(twin_checks) -> None:
    figs = ec.figures(twin_checks)
    assert len(figs) == 6 * len(twin_checks)
    by_key = {f.key: f for f in figs}
    assert len(by_key) == len(figs)
    for c in twin_checks:
        j = c.joint
        assert by_key[f"rls.pole_defect.{j}"].twin == c.pole_defect
        assert by_key[f"record.samples.{j}"].thesis == thesis.SECTION_4_7_SETTINGS[j].samples
        assert by_key[f"record.samples.{j}"].twin == c.samples
        shift = by_key[f"refinement.theta_shift.{j}"]
        assert shift.thesis == 100 * thesis.SECTION_4_7_REFINEMENT_CHANGE
        assert shift.twin == c.theta_shift_pct
        assert by_key[f"rls.p_diag_decades_outside.{j}"].within_band == c.p_within_decade
        model = by_key[f"refinement.model_shift.{j}"]
        assert math.isnan(model.twin) == (c.rls_form is None or c.descent_form is None)
        assert by_key[f"refinement.optimum_shift.{j}"].twin == c.optimum_theta_shift_pct
        # §4.7's method moves the estimate little and improves the fit
        assert c.descent_fit_after_percent >= c.descent_fit_before_percent
    assert all(f.weight == 0.0 for f in figs)
    assert {
        f.weight for f in ec.figures(twin_checks, ec.WEIGHTS.replace(pole=1.0)) if "pole" in f.key
    } == {1.0}
    assert c.to_dict()["stop_reason"] == c.stop_reason


def test_a_records_figures_are_its_measured_checks_figures(twin_checks) -> None:
    """The figures of the one §4.7 record a plan shares are the measured checks' (the
    elbow's: its record the shortest)."""
    (check,) = [c for c in twin_checks if c.joint == "elbow"]
    figs = ec.record_figures(identification_record(None, "elbow"))
    assert repr(figs) == repr(ec.figures([check]))  # repr: NaN figures compare equal


def test_table_5_2_2s_drive_offset_lengthens_the_twins_shoulder_record(tmp_path) -> None:
    """The offset Table 5.2-2 implies (−0.142 V, docs/thesis-errata.md#drive-offset) drifts
    the shoulder against the PRBS's own wander, so its record runs longer before the limit
    (today's MJCF: 1024 → 1607 samples, the RLS model then converts)."""

    def shoulder(model_path: str | None) -> ec.EstimatorCheck:
        record = run_experiment(Twin(model_path=model_path), thesis_settings("shoulder"))
        return ec.check_record(record, refine=False)

    plain, drifting = shoulder(None), shoulder(offset_scene(tmp_path, [0.0, -0.142, 0.0]))
    assert plain.stopped_by_limit and drifting.samples > plain.samples + 200


def test_bad_joints_are_refused() -> None:
    with pytest.raises(ValueError):
        ec.measure_checks(None, ("wrist",))
    with pytest.raises(ValueError):
        ec.measure_checks(None, ())
    with pytest.raises(ValueError):
        ec.thesis_model_record("elbow", samples=1)


def test_descent_cost_is_the_output_errors_sum_of_squares_bit_for_bit() -> None:
    """The descent's cost is Σ(y − ŷ)² of validate.output_error, to the last bit (the
    gradient differences it at δ = 1e-7), and ∞ where the trial model's output diverges."""
    rec = ec.thesis_model_record("elbow")
    x, y = rec.input_codes.astype(float), rec.output_codes.astype(float)
    ls = arx.recursive_least_squares(x, y, rec.sample_interval_s, p0=100.0).model
    cost = ec._OutputCost(x, y)
    rng = np.random.default_rng(2)
    for step in (0.0, 1e-7, 1e-4, 1e-2):
        theta = ls.theta * (1.0 + step * rng.standard_normal(6))
        err = validate.output_error(arx.ArxModel(b=theta[:3], a=theta[3:], dt=0.02), x, y)
        assert cost(theta) == float(err @ err)
    with np.errstate(all="ignore"):
        assert cost(np.array([0.1, 0.1, 0.1, 1e3, 0.0, 0.0])) == math.inf
    with pytest.raises(ValueError, match="too few samples"):
        ec._OutputCost(x[:3], y[:3])


class _ReferenceCost:
    """The descent's cost by scipy's own lfiltic and lfilter on an ArxModel (the reference)."""

    def __init__(self, x: np.ndarray, y: np.ndarray) -> None:
        self.x, self.y = x, y

    def __call__(self, theta: np.ndarray) -> float:
        num, den = arx.ArxModel(b=theta[:3], a=theta[3:], dt=0.05).filter_coefficients()
        zi = scipy.signal.lfiltic(num, den, self.y[:3][::-1], self.x[:3][::-1])
        err = self.y - np.r_[self.y[:3], scipy.signal.lfilter(num, den, self.x[3:], zi=zi)[0]]
        cost = float(err @ err)
        return cost if math.isfinite(cost) else math.inf


def test_steepest_descent_is_the_descent_on_scipys_simulation_bit_for_bit(monkeypatch) -> None:
    """The direct filter path changes no step: the same θ, iterations and fits as the
    descent whose cost goes through scipy's lfiltic and lfilter."""
    rec = ec.thesis_model_record("shoulder", samples=800)
    x, y = rec.input_codes.astype(float), rec.output_codes.astype(float)
    ls = arx.recursive_least_squares(x, y, rec.sample_interval_s, p0=100.0).model
    fast = ec.steepest_descent(ls, x, y, iterations=8)
    monkeypatch.setattr(ec, "_OutputCost", _ReferenceCost)
    ref = ec.steepest_descent(ls, x, y, iterations=8)
    assert fast.iterations == ref.iterations >= 1
    assert fast.model.theta.tobytes() == ref.model.theta.tobytes()
    assert (fast.cost_ratio, fast.fit_after_percent) == (ref.cost_ratio, ref.fit_after_percent)
