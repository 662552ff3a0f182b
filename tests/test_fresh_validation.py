"""The reported model on a second experiment: MATLAB's ``compare`` (thesis §4.7)."""

import numpy as np
import pytest

from identification import fresh_validation as fv
from identification import prbs, refinement, validate
from identification.record_file import ExperimentRecord

MODEL = refinement.zoh_integrator_model(3.4, 0.023, 0.041, 0.05)


def _record(rotation, y_of, plant=None):
    x = prbs.prbs_codes(0.5, 400, rotation=rotation)
    y = y_of(x.astype(float))
    params = {} if plant is None else {"model_path": plant}
    return ExperimentRecord(
        "body", x, np.round(y).astype(int), 25000, 2, 0.5, rotation=rotation,
        twin_parameters=params,
    )  # fmt: skip


def _of(model):
    return lambda x: validate.simulate(model, x, initial="zero")


def test_the_model_of_the_plant_fits_a_fresh_record_and_a_wrong_one_does_not():
    own, rec = _record(0, _of(MODEL)), _record(1000, _of(MODEL))
    got = fv.fresh_validation(MODEL, rec, None, own)
    assert got.rotation == 1000 and got.greybox_fit_percent is None and got.greybox_fresh is None
    y = rec.output_codes.astype(float)
    assert got.fit_percent == pytest.approx(validate.fit_percent(y, got.simulated))
    assert got.blackbox_fresh.simulation > 99.0 and got.blackbox_fresh.prediction > 99.0
    assert got.blackbox_own.prediction > 99.0
    # the prediction fit is compare(data, m, 10)'s
    pred = validate.predict(MODEL, rec.input_codes.astype(float), y, fv.PREDICTION_HORIZON)
    assert got.blackbox_fresh.prediction == pytest.approx(validate.fit_percent(y, pred))
    wrong = refinement.zoh_integrator_model(2.0, 0.023, 0.041, 0.05)
    bad = fv.fresh_validation(wrong, rec, None, own)
    assert bad.blackbox_fresh.prediction < 90.0 and bad.blackbox_fresh.simulation < 90.0
    d = got.to_dict()
    assert list(d)[:3] == ["rotation", "fit_percent", "horizon"] and d["same_plant"] is None


def test_records_of_two_plants_are_not_the_same_plant(tmp_path):
    a, b = tmp_path / "a.xml", tmp_path / "b.xml"
    a.write_text("<mujoco/>")
    b.write_text("<mujoco><option/></mujoco>")
    own = _record(0, _of(MODEL), str(a))
    assert fv.fresh_validation(MODEL, _record(9, _of(MODEL), str(a)), None, own).same_plant
    other = fv.fresh_validation(MODEL, _record(9, _of(MODEL), str(b)), None, own)
    assert other.same_plant is False
    (tmp_path / "c.xml").write_text("<mujoco/>")  # a copy of a's bytes is a's plant
    copy = fv.fresh_validation(MODEL, _record(9, _of(MODEL), str(tmp_path / "c.xml")), None, own)
    assert copy.same_plant is True


@pytest.mark.parametrize(("angle", "reused"), [(0.0, True), (-0.35, False)])
def test_the_grey_box_own_record_fit_reuses_the_fit_simulation_only_off_the_tight_spot(
    angle, reused
):
    """Off the tight spot the fit's own simulation is the rollout fresh validation would
    make (bit for bit), so it is reused; near it the fit followed the static profile and
    the base-level plant is rolled out again."""
    from dataclasses import replace

    from identification.greybox import fit_greybox, grey_values
    from twin.labmaster import CODES_PER_VOLT
    from twin.modelling.joint_parameters import joint_parameters
    from twin.modelling.single_joint import JointPlant
    from twin.system import Twin

    p = joint_parameters(Twin(), "body")
    p = replace(p, joint_angles_rad=(angle, *p.joint_angles_rad[1:]))
    x = prbs.prbs_codes(0.5, 120)
    probe = ExperimentRecord("body", x, np.zeros(x.size, int), 25000, 2, 0.5)
    from identification.greybox import _start_angle

    own = JointPlant(p, start_angle_rad=_start_angle(probe, p)).simulate(
        [grey_values(p)], x, sample_interval_s=0.05, codes_per_volt=CODES_PER_VOLT
    )[0]
    rec = ExperimentRecord(
        "body", x, np.round(own).astype(int), 25000, 2, 0.5, twin_parameters=p.to_dict()
    )
    gb = fit_greybox(rec, p)  # the plant's own record: converged in a few evaluations
    got = fv._fit_simulation(gb, rec)
    assert (got is not None) == reused
    if reused:
        y0 = float(rec.output_codes[0])
        sim = JointPlant(gb.fitted).simulate(
            [grey_values(gb.fitted)], x, sample_interval_s=0.05, codes_per_volt=CODES_PER_VOLT
        )[0]
        np.testing.assert_array_equal(got, sim + y0)
