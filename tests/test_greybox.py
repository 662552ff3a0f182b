"""Tests of identification.greybox: the physical↔linear maps are exact inverses, and the
fit recovers a plant from a perturbed start."""

from dataclasses import replace

import numpy as np
import pytest

from identification.experiment import run_experiment, thesis_settings
from identification.greybox import fit_greybox, physical_linear, start_from_linear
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
    g = fit_greybox_restarting(rec, p, start_values=bad)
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

    def fake(record, start, *, start_values):
        calls.append((start, start_values))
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
