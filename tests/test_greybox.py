"""Tests of identification.greybox: the physical↔linear maps are exact inverses, and the
fit recovers a plant from a perturbed start."""

from dataclasses import dataclass, replace

import numpy as np
import pytest

from identification import greybox
from identification.experiment import run_experiment, thesis_settings
from identification.greybox import (
    MAX_EVALUATIONS,
    PARAMETER_NAMES,
    fit_greybox,
    physical_linear,
    start_from_linear,
)
from identification.record_file import ExperimentRecord
from identification.workflow import linearised_model
from twin.modelling.joint_parameters import JointParameters, joint_parameters
from twin.modelling.true_linear import linear_model_fd
from twin.system import Twin


@pytest.fixture(scope="module")
def params():
    return joint_parameters(Twin(), "body")


def test_physical_linear_is_the_motor_formula_and_start_inverts_it(params):
    k, t3, t4 = physical_linear(params)
    ref = linearised_model(params.to_dict())
    assert (k, t3, t4) == pytest.approx((ref.k, ref.T3, ref.T4), rel=1e-9)
    v = start_from_linear(params, k, t3, t4)
    assert v.inertia_kg_m2 == pytest.approx(params.inertia_kg_m2, rel=1e-9)
    assert v.damping_nms_per_rad == pytest.approx(params.damping_nms_per_rad, rel=1e-9)
    assert v.inductance_h == pytest.approx(params.inductance_h, rel=1e-9)
    assert start_from_linear(params, 1e3, t3, t4) is None  # would need b < 0


def test_fit_from_the_black_box_start_recovers_the_twin():
    """Twin body record (1200 samples), friction on: the grey-box started from the
    black-box's J, b, L (the workflow's start; the black-box k is low) gives k, T3, T4
    within 5 % of the MJCF's finite-difference truth and J, F_c close to the MJCF's."""
    from identification.workflow import analyse_record

    rec = run_experiment(Twin(), thesis_settings("body", samples=1200))
    p = JointParameters.from_dict(rec.twin_parameters)
    res = analyse_record(rec, step_test=False, method="greybox")
    g = res.greybox
    truth = linear_model_fd(None, "body")
    assert abs(res.form.k / truth.k - 1) > 0.02  # the black-box start is biased
    assert g.linear_k == pytest.approx(truth.k, rel=0.05)
    assert g.linear_T3 == pytest.approx(truth.T3, rel=0.05)
    assert g.linear_T4 == pytest.approx(truth.T4, rel=0.05)
    assert g.parameters["inertia_kg_m2"].value == pytest.approx(p.inertia_kg_m2, rel=0.05)
    assert g.parameters["coulomb_v"].value == pytest.approx(p.coulomb_v, rel=0.3)
    assert g.fit_percent > 99.0
    # the truth's poles are real, and no warning says the grey-box's are a complex pair
    # (it fires where they are: test_findings.py's inductance × 3 shoulder)
    assert truth.T3 is not None and not res.second_order["greybox"].complex_poles
    assert not any("complex pair" in w for w in res.warnings())
    # the record stays clear of the body's tight spot, and no warning says otherwise
    # (it fires where a record enters: test_findings.py's shoulder rotation 198)
    assert not g.tight_spot.entered and not any("tight spot" in w for w in res.warnings())
    d = g.to_dict()
    assert set(d) >= {"parameters", "linear", "fit_percent"}
    assert set(d["parameters"]["inductance_h"]) == {"value", "ci95"}
    assert res.to_dict()["greybox"]["linear"]["k"] == pytest.approx(g.linear_k)
    # the reported intervals hold the noise-only (sandwich) ones and say how they are made
    assert "jackknife" in d["interval_method"]
    for key in ("k", "T3", "T4", "T3_plus_T4", "T3_times_T4"):
        rep, noise = d["uncertainty"][key]["ci95"], d["uncertainty_noise_only"][key]["ci95"]
        assert rep[0] <= noise[0] <= noise[1] <= rep[1]


def test_too_short_or_wrong_joint_records_are_refused(params):
    short = ExperimentRecord("body", np.ones(10), np.zeros(10), 25000, 2, 0.5)
    with pytest.raises(ValueError, match="at least"):
        fit_greybox(short, params)
    other = ExperimentRecord("elbow", np.ones(100), np.zeros(100), 20000, 1, 0.5)
    with pytest.raises(ValueError, match="not 'elbow'"):
        fit_greybox(other, params)


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="on the committed MJCF the fit from J x 1.1, b x 1.25, L x 0.9 no longer stops in a"
    " local minimum within 20 evaluations: its residuals come out white, so this record no"
    " longer exercises the restart (a start that does is still to be found)",
)
def test_a_start_in_the_wrong_valley_is_caught_by_the_residual_tests_and_refitted():
    """From J × 1.1, b × 1.25, L × 0.9, F_c 0.2 V the fit lands in a local minimum with
    complex poles; its residual tests fail, and the refit from the model's values wins."""
    from identification.greybox import fit_greybox_restarting
    from twin.modelling.single_joint import GreyboxValues

    rec = run_experiment(Twin(), thesis_settings("body", samples=1200))
    p = JointParameters.from_dict(rec.twin_parameters)
    bad = GreyboxValues(
        p.inertia_kg_m2 * 1.1, p.damping_nms_per_rad * 1.25, p.inductance_h * 0.9, 0.2
    )
    first = fit_greybox(rec, p, start_values=bad, max_evaluations=20)
    assert not first.residuals_white
    g = fit_greybox_restarting(rec, p, start_values=bad, model_first=False)
    assert g.start_name == "model" and g.residuals_white
    truth = linear_model_fd(None, "body")
    assert g.linear_T3 == pytest.approx(truth.T3, rel=0.05)


def test_tight_spot_finds_a_record_that_enters_the_raised_static_friction(params):
    """The twin's body has its static level doubled around −1.30 rad (twin/arm.py,
    addition 3): a record drifting from 0 to −1.2 rad enters it, one staying near 0 not."""
    from identification.greybox import tight_spot
    from twin.arm import Arm
    from twin.labmaster import CODES_PER_VOLT
    from twin.modelling.joint_parameters import static_level_v

    assert len(params.static_profile) == 4
    arm = Arm()
    for q in (0.0, -1.0, -1.2, -1.4):  # the same profile as the arm applies
        assert static_level_v(params, np.array([q]))[0] == pytest.approx(
            arm.static_friction_v(0, q), rel=1e-9
        )
    per_rad = CODES_PER_VOLT * params.pot_v_per_rad
    q0 = params.joint_angles_rad[0]
    drift = np.round(np.linspace(0.0, -1.2 - q0, 400) * per_rad).astype(int)
    rec = ExperimentRecord("body", np.ones(400), drift, 25000, 2, 0.5)
    ts = tight_spot(rec, params)
    assert ts.entered and 0.05 < ts.share < 0.6
    assert ts.lo_rad == pytest.approx(-1.2, abs=2e-3) and ts.highest_v > 1.5 * ts.base_v
    still = ExperimentRecord("body", np.ones(400), np.zeros(400, int), 25000, 2, 0.5)
    assert not tight_spot(still, params).entered


def test_the_plant_follows_the_profile_only_for_a_record_near_the_tight_spot(params):
    """A record that reaches the profile's centre gets the position-dependent plant (its
    start angle); one resting far from the spot the native rollout (None), whose
    trajectory is then the same bit for bit."""
    from identification.greybox import PROFILE_MARGIN_RAD, _start_angle
    from twin.labmaster import CODES_PER_VOLT

    centre, half, flank, _ = params.static_profile
    per_rad = CODES_PER_VOLT * params.pot_v_per_rad
    q0 = params.joint_angles_rad[0]
    to_centre = np.round(np.linspace(0.0, centre - q0, 400) * per_rad).astype(int)
    near = ExperimentRecord("body", np.ones(400), to_centre, 25000, 2, 0.5)
    assert _start_angle(near, params) == pytest.approx(q0)
    still = ExperimentRecord("body", np.ones(400), np.zeros(400, int), 25000, 2, 0.5)
    away = -np.sign(centre - q0) * (half + flank + 2 * PROFILE_MARGIN_RAD)  # the other side
    spot_far = (q0 + away, *params.static_profile[1:])
    assert _start_angle(still, replace(params, static_profile=spot_far)) is None
    assert _start_angle(near, replace(params, static_profile=spot_far)) is None


def test_the_fit_starts_from_the_black_box_unless_told_or_complex(params, monkeypatch):
    """:func:`fit_greybox_from_blackbox` hands :func:`fit_greybox_restarting` the model's
    parameters (the record's, or those given) and the start inverted from the black-box's
    k, T3, T4 — none when they are complex, the caller's when given."""
    from identification import greybox

    calls = []

    def fake(record, start, *, start_values, on_iteration=None, model_first=True):
        calls.append((start, start_values))
        assert model_first == (start_values is None or len(calls) < 3)
        return "fitted"

    monkeypatch.setattr(greybox, "fit_greybox_restarting", fake)
    n = 100
    rec = ExperimentRecord(
        "body", np.zeros(n, int), np.zeros(n, int), 25000, 2, 0.5, twin_parameters=params.to_dict()
    )
    k, t3, t4 = physical_linear(params)
    assert greybox.fit_greybox_from_blackbox(rec, None, None, k=k, t3=t3, t4=t4) == "fitted"
    model, start = calls[-1]
    assert model.inertia_kg_m2 == params.inertia_kg_m2
    assert start.inertia_kg_m2 == pytest.approx(params.inertia_kg_m2, rel=1e-9)
    assert start.damping_nms_per_rad == pytest.approx(params.damping_nms_per_rad, rel=1e-9)
    greybox.fit_greybox_from_blackbox(rec, None, None, k=k, t3=None, t4=None)
    assert calls[-1][1] is None
    given = greybox.grey_values(params)
    heavier = dict(params.to_dict(), inertia_kg_m2=2 * params.inertia_kg_m2)
    greybox.fit_greybox_from_blackbox(rec, heavier, given, k=k, t3=t3, t4=t4)
    model, start = calls[-1]
    assert start is given and model.inertia_kg_m2 == 2 * params.inertia_kg_m2


# The grey-box on tiny synthetic records of its own plant: the fit's results frozen from
# the reference computation run to convergence (trf to its tolerances with no evaluation
# budget, every parameter set of an evaluation rolled out together), which the faster
# path must reproduce to 1e-6 relative.
_FROZEN = {
    "committed": (
        (1.0, 1.0, 1.0, 1.0),
        0.0,
        (
            1.6868555288220557,
            1.6915935289553443,
            0.31148973175929573,
            0.6994929731095268,
            -8.94533706139227e-05,
        ),
    ),
    "altered": (
        (1.3, 0.8, 1.2, 1.5),
        0.0,
        (
            2.197403496281325,
            1.338157714860806,
            0.37600260117603507,
            1.0526733201799223,
            -0.0001691381240135252,
        ),
    ),
    "tight_spot": (
        (1.3, 0.8, 1.2, 1.5),
        -0.35,
        (
            2.1967803488138467,
            1.3502637489463545,
            0.3745510461486041,
            1.0492774202388022,
            -1.4671090957380275e-05,
        ),
    ),
}
#: The body's parameters the frozen values were computed with (the committed MJCF's).
_FROZEN_BODY = dict(
    joint="body", resistance_ohm=20.0, inductance_h=0.310888, motor_constant_nm_per_a=0.0398368,
    gear=500.0, inertia_kg_m2=1.6900137499829557, damping_nms_per_rad=1.6900149999999998,
    pot_v_per_rad=4.244131815783875, identification_gain=16.0, saturation_v=(12.0, 12.25),
    physics_dt_s=0.001, analog_rate_hz=500.0, fixture=None,
    joint_angles_rad=(0.0, 0.0, 0.0, 1.2671090369478, 2.3561944901923),
    coulomb_v=0.7000010040967146, static_v=1.4000020081934292, lugre_stiffness=0.111543,
    lugre_damping=0.000217088, stribeck=10.0,
    static_profile=(-0.471239, 0.0942478, 0.188496, 4.099320226524219),
)  # fmt: skip


def _own_plant_record(p, factors, n=240):
    """A record of the grey-box plant itself (values ``factors`` × ``p``'s, ADC-rounded)
    under the first ``n`` codes of the 0.5 V PRBS."""
    from identification import prbs
    from twin.labmaster import CODES_PER_VOLT
    from twin.modelling.single_joint import GreyboxValues, JointPlant

    base = (p.inertia_kg_m2, p.damping_nms_per_rad, p.inductance_h, p.coulomb_v)
    true = GreyboxValues(*(f * v for f, v in zip(factors, base, strict=True)))
    x = prbs.prbs_codes(0.5, n)
    from identification.greybox import _start_angle

    probe = ExperimentRecord("body", x, np.zeros(n, int), 25000, 2, 0.5)
    plant = JointPlant(p, start_angle_rad=_start_angle(probe, p))
    sim = plant.simulate([true], x, sample_interval_s=0.05, codes_per_volt=CODES_PER_VOLT)[0]
    y = np.round(sim).astype(int)
    return ExperimentRecord(
        "body", x, y, 25000, 2, 0.5, requested_samples=n, twin_parameters=p.to_dict()
    )


def _frozen_case(name):
    factors, angle, expected = _FROZEN[name]
    p = JointParameters(**_FROZEN_BODY)
    p = replace(p, joint_angles_rad=(angle, *p.joint_angles_rad[1:]))
    rec = _own_plant_record(p, factors)
    seen = []
    g = fit_greybox(rec, p, on_iteration=seen.append)
    got = [g.parameters[k].value for k in PARAMETER_NAMES]
    np.testing.assert_allclose(got[:4], expected[:4], rtol=1e-6)
    assert got[4] == pytest.approx(expected[4], rel=1e-4, abs=1e-9)  # the offset, V
    return g, seen


@pytest.mark.parametrize("name", ["altered", pytest.param("tight_spot", marks=pytest.mark.slow)])
def test_the_fit_reproduces_the_reference_computation(name):
    """An altered plant (native rollout) and one starting near the tight spot (stepped
    with the static profile): parameters within 1e-6 of the frozen reference; every
    evaluation is reported once, numbered, with its cost and step; a trial point the
    solver rejects costs two rollouts, not a Jacobian's six."""
    g, seen = _frozen_case(name)
    assert [it.evaluation for it in seen] == list(range(1, len(seen) + 1))
    assert len(seen) == g.evaluations and seen[0].step == 0.0
    assert all(it.step > 0 for it in seen[1:])
    assert all(it.max_evaluations == MAX_EVALUATIONS for it in seen)
    best = [seen[0].cost]
    for it in seen[1:]:
        best.append(min(best[-1], it.cost))
    accepted = sum(1 for a, b in zip(best, best[1:], strict=False) if b < a) + 1
    beside = greybox._Problem.BESIDE
    assert g.rollouts == (1 + beside) * g.evaluations + (len(PARAMETER_NAMES) - beside) * accepted
    assert accepted < g.evaluations
    assert min(it.cost for it in seen) == pytest.approx(g.cost, rel=1e-12)


def test_the_fit_finds_a_drive_offset_its_model_lacks():
    """A record of the plant with a 0.05 V drive offset (a constant load torque, as the
    fixture's sag gives the shoulder), fitted from a model without one: the offset found
    within 5 %, and the other parameters where the plant has them; a record without an
    offset gives one near zero."""
    p = JointParameters(**_FROZEN_BODY)
    for offset in (0.05, 0.0):
        rec = _own_plant_record(replace(p, drive_offset_v=offset), (1.0, 1.0, 1.0, 1.0))
        g = fit_greybox(rec, p)
        assert g.drive_offset_v == pytest.approx(offset, abs=0.0025)
        assert g.parameters["inertia_kg_m2"].value == pytest.approx(p.inertia_kg_m2, rel=0.02)
        assert g.parameters["drive_offset_v"].contains(g.drive_offset_v)


@pytest.mark.slow
def test_the_fit_reproduces_the_reference_computation_on_the_committed_body():
    _frozen_case("committed")


def test_a_drive_offset_moves_the_frictionless_plant_at_its_steady_velocity():
    """With no drive, the offset V_o alone turns the (almost) frictionless joint at
    ``V_o·(NK/R)/(b + N²K²/R)`` (eq. 4.2-1 at steady state), on both of the plant's
    paths (native rollout and stepped with the static profile)."""
    from twin.labmaster import CODES_PER_VOLT
    from twin.modelling.single_joint import GreyboxValues, JointPlant

    p = replace(JointParameters(**_FROZEN_BODY), drive_offset_v=0.5, coulomb_v=1e-9,
                static_v=2e-9)  # fmt: skip
    nk_r = p.gear * p.motor_constant_nm_per_a / p.resistance_ohm
    speed = 0.5 * nk_r / (p.damping_nms_per_rad + p.gear * p.motor_constant_nm_per_a * nk_r)
    x = np.zeros(200, int)
    for angle in (None, -0.2):
        plant = JointPlant(p, start_angle_rad=angle)
        assert plant.position_dependent == (angle is not None)
        v = GreyboxValues(p.inertia_kg_m2, p.damping_nms_per_rad, p.inductance_h, p.coulomb_v)
        sim = plant.simulate([v], x, sample_interval_s=0.05,
                             codes_per_volt=CODES_PER_VOLT)[0]  # fmt: skip
        slope = (sim[-1] - sim[-21]) / (20 * 0.05) / (CODES_PER_VOLT * p.pot_v_per_rad)
        assert slope == pytest.approx(speed, rel=1e-4)


@dataclass(frozen=True)
class _FakeFit:
    start_name: str
    residuals_white: bool = True
    cost: float = 1.0
    wall_s: float = 0.0
    parameters: dict | None = None
    rollouts: int = 6
    start: object = None  # GreyboxValues; None: outside every interval


def test_a_start_whose_fit_breaks_down_falls_back_and_none_is_one_error(monkeypatch):
    """An OverflowError or an unconverged fit from the model's start: the black-box's
    start is tried and kept; both failing: one GreyboxFailure (a ValueError) naming both."""
    tried = []

    def fit(record, start, *, start_values, on_iteration, start_name, stop_inside=None):
        tried.append(start_name)
        if start_name in broken:
            raise broken[start_name]
        return _FakeFit(start_name)

    monkeypatch.setattr(greybox, "fit_greybox", fit)
    p = JointParameters(**_FROZEN_BODY)
    for error in (OverflowError("math range error"), greybox.GreyboxUnconverged("bound")):
        broken = {"model": error}
        got = greybox.fit_greybox_restarting(None, p, start_values=greybox.grey_values(p))
        assert got.start_name == "black-box" and tried[-2:] == ["model", "black-box"]
    broken = {"black-box": OverflowError("x"), "model": OverflowError("math range error")}
    with pytest.raises(greybox.GreyboxFailure, match="both starts.*model start.*black-box"):
        greybox.fit_greybox_restarting(None, p, start_values=greybox.grey_values(p))
    with pytest.raises(ValueError, match="failed .model start: OverflowError"):
        greybox.fit_greybox_restarting(None, p, start_values=None)


def test_the_second_start_ends_inside_the_first_fits_intervals(monkeypatch):
    """The model's fit with failed residual tests: the black-box start's fit is handed a
    test that holds inside the first fit's 95 % intervals of every parameter and nowhere
    else; where it holds the first fit is kept, where it never does the lower cost; white
    residuals from the model's start: no second fit."""
    from identification.uncertainty import Interval

    box = {n: Interval(1.0, 0.1, (0.9, 1.1)) for n in PARAMETER_NAMES}
    first = _FakeFit("model", residuals_white=False, cost=2.0, parameters=box)
    tried, met = [], [True]

    def fit(record, start, *, start_values, on_iteration, start_name, stop_inside=None):
        tried.append(start_name)
        if start_name == "model":
            return first
        inside, outside = np.r_[np.zeros(4), 1.0], np.r_[np.zeros(3), 0.2, 1.0]
        assert stop_inside(inside) and not stop_inside(outside)
        if met[0]:
            raise greybox._Met(3)
        return _FakeFit("black-box", residuals_white=False, cost=1.0, rollouts=4)

    monkeypatch.setattr(greybox, "fit_greybox", fit)
    monkeypatch.setattr(greybox, "_start_inside", lambda fit: False)
    p = JointParameters(**_FROZEN_BODY)
    got = greybox.fit_greybox_restarting(None, p, start_values=greybox.grey_values(p))
    assert got.start_name == "model" and tried == ["model", "black-box"]
    assert got.rollouts == first.rollouts + 3
    met[0] = False
    got = greybox.fit_greybox_restarting(None, p, start_values=greybox.grey_values(p))
    assert got.start_name == "black-box" and got.rollouts == first.rollouts + 4
    first, tried[:] = replace(first, residuals_white=True), []
    assert greybox.fit_greybox_restarting(None, p, start_values=greybox.grey_values(p)) is first
    assert tried == ["model"]


def test_a_fit_that_stays_within_its_intervals_of_its_start_needs_no_second_start(monkeypatch):
    """Failed residual tests: a first fit whose own start lies inside its 95 % interval
    of every parameter is kept without the second start; one whose start lies outside
    any one of them (here the Coulomb level, or the drive offset) gets the second."""
    from identification.uncertainty import Interval
    from twin.modelling.single_joint import GreyboxValues

    box = {n: Interval(1.0, 0.1, (0.9, 1.1)) for n in PARAMETER_NAMES}
    tried = []

    def fit(record, start, *, start_values, on_iteration, start_name, stop_inside=None):
        tried.append(start_name)
        if start_name == "model":
            return first
        return _FakeFit("black-box", residuals_white=False, cost=1.0, rollouts=4)

    monkeypatch.setattr(greybox, "fit_greybox", fit)
    p = JointParameters(**_FROZEN_BODY)
    for start, second in (
        (GreyboxValues(1.05, 0.95, 1.0, 1.0, 1.0), False),
        (GreyboxValues(1.05, 0.95, 1.0, 1.2, 1.0), True),
        (GreyboxValues(1.0, 1.0, 1.0, 1.0, 0.0), True),
    ):
        first = _FakeFit("model", residuals_white=False, cost=2.0, parameters=box, start=start)
        tried[:] = []
        got = greybox.fit_greybox_restarting(None, p, start_values=greybox.grey_values(p))
        assert tried == (["model", "black-box"] if second else ["model"])
        assert got.start_name == ("black-box" if second else "model")


@pytest.mark.slow
def test_on_the_committed_body_at_the_thesis_settings_the_model_start_alone_is_fitted():
    """The body's §4.7 record: the fit from the model's values fails its residual tests
    (the one-joint plant's discrepancy) with the model's values inside its intervals,
    so no evaluation is spent on the black-box start."""
    from identification.workflow import analyse_record

    rec = run_experiment(Twin(), thesis_settings("body"))
    form = analyse_record(rec, step_test=False).form
    seen = []
    g = greybox.fit_greybox_from_blackbox(
        rec, None, None, k=form.k, t3=form.T3, t4=form.T4, on_iteration=seen.append
    )
    assert not g.residuals_white and greybox._start_inside(g)
    assert {it.start for it in seen} == {"model"} and g.start_name == "model"
    assert len(seen) == g.evaluations


def test_a_fit_that_meets_its_bound_unconverged_fails_and_one_within_it_does_not():
    """The altered plant's record: converged within the default bound (the frozen case),
    cut at three evaluations it raises GreyboxUnconverged instead of reporting the point
    where the budget ran out."""
    p = JointParameters(**_FROZEN_BODY)
    rec = _own_plant_record(p, _FROZEN["altered"][0], n=120)
    with pytest.raises(greybox.GreyboxUnconverged, match="3 evaluations"):
        fit_greybox(rec, p, max_evaluations=3)
    assert fit_greybox(rec, p).evaluations < MAX_EVALUATIONS


def _second_order(params):
    """T3 + T4 and T3·T4 of ``(L s + R)(J s + b) + N²K²`` (eq. 4.2-1; real whatever the
    poles)."""
    p = params
    den = p.resistance_ohm * p.damping_nms_per_rad + (p.gear * p.motor_constant_nm_per_a) ** 2
    total = (p.inductance_h * p.damping_nms_per_rad + p.resistance_ohm * p.inertia_kg_m2) / den
    return total, p.inductance_h * p.inertia_kg_m2 / den


@pytest.mark.slow
@pytest.mark.parametrize("offset_v", [0.1, 0.5])
@pytest.mark.parametrize("joint", ["body", "shoulder", "elbow"])
def test_a_plant_with_a_drive_offset_is_identified_within_ten_percent(tmp_path, joint, offset_v):
    """The MJCF with ``drive_offset_v`` on every DC joint: the grey-box (offset fitted from
    the record's model's) finds the offset and gives k, T3 + T4 and T3·T4 within 10 % of
    the finite-difference truth at the record's pose."""
    import mujoco

    from identification.workflow import identify_joint
    from twin.drive_offset import NUMERIC
    from twin.mjcf.paths import scene_path

    spec = mujoco.MjSpec.from_file(str(scene_path()))
    num = spec.add_numeric()
    num.name, num.data = NUMERIC, [offset_v] * 3
    path = tmp_path / "offset.xml"
    path.write_text(spec.to_xml())
    res = identify_joint(Twin(model_path=path), joint, method="both", step_test=False,
                         settings=thesis_settings(joint, samples=800))  # fmt: skip
    g = res.greybox
    assert g.drive_offset == {"value_v": g.drive_offset_v, "fitted": True,
                              "source": g.drive_offset_source}  # fmt: skip
    assert g.drive_offset_v == pytest.approx(offset_v, abs=0.02)
    pose = res.record.twin_parameters["joint_angles_rad"]
    truth = linear_model_fd(path, joint, joint_angles_rad=pose)
    p1, p2 = truth.poles
    true_sum, true_product = float(np.real(-(p1 + p2) / (p1 * p2))), float(np.real(1 / (p1 * p2)))
    got_sum, got_product = _second_order(g.fitted)
    assert g.linear_k == pytest.approx(truth.k, rel=0.10)
    assert got_sum == pytest.approx(true_sum, rel=0.10)
    assert got_product == pytest.approx(true_product, rel=0.10)
