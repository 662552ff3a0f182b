"""A saved experiment, ready for the analysis (thesis §4.7)."""

import numpy as np
import pytest

from identification import prbs, saved
from identification.estimation import MIN_SAMPLES
from identification.record_file import ExperimentRecord


def _record(n=200, **kw):
    x = prbs.prbs_codes(0.5, n)
    return ExperimentRecord("body", x, np.cumsum(x) // 50, 25000, 2, 0.5, **kw)


def test_record_settings_are_the_records_own():
    rec = _record(
        rotation=7,
        requested_samples=300,
        output_limit_code=1500,
        twin_parameters={"identification_gain": 8.0, "analog_rate_hz": 1000.0},
    )
    s = saved.record_settings(rec)
    assert (s.joint, s.level_v, s.clock_s, s.samples, s.rotation) == ("body", 0.5, 0.05, 300, 7)
    assert s.output_limit_code == 1500
    assert s.identification_gain == 8.0 and s.analog_rate_hz == 1000.0
    # without a requested count the record's length, within SYSID2's 1..4095
    plain = saved.record_settings(_record())
    assert plain.samples == 200 and plain.analog_rate_hz is None
    from twin.analog_board import DEFAULT_IDENTIFICATION_GAIN

    assert plain.identification_gain == DEFAULT_IDENTIFICATION_GAIN


def test_load_saved_keeps_the_records_parameters_unless_a_model_is_given(tmp_path):
    model = saved.load_saved(_record().save(tmp_path / "bare.npz"), "body").model_parameters
    params = {**model, "gear": 500.0, "inertia_kg_m2": 1.2}  # another plant's, complete
    path = _record(twin_parameters=params).save(tmp_path / "r.npz")
    second = _record(rotation=3).save(tmp_path / "v.npz")
    got = saved.load_saved(path, "body", validation_path=second)
    assert got.model_parameters is None and got.record.twin_parameters == params
    assert got.validation_record.rotation == 3
    assert saved.load_saved(path, "body").validation_record is None


def test_a_record_with_some_parameters_only_is_refused_naming_the_field(tmp_path):
    path = _record(twin_parameters={"gear": 500.0}).save(tmp_path / "part.npz")
    with pytest.raises(
        ValueError, match=r"part\.npz: meta field 'twin_parameters\.\w+' is missing"
    ):
        saved.load_saved(path, "body")


def test_a_record_without_parameters_takes_the_models(tmp_path):
    path = _record().save(tmp_path / "bare.npz")
    got = saved.load_saved(path, "body")
    assert got.model_parameters is not None
    assert got.record.twin_parameters == got.model_parameters
    assert got.model_parameters["gear"] > 0 and got.model_parameters["inertia_kg_m2"] > 0


def test_a_short_record_is_refused(tmp_path):
    path = _record(n=MIN_SAMPLES - 1).save(tmp_path / "short.npz")
    with pytest.raises(ValueError, match=f"identification needs at least {MIN_SAMPLES}"):
        saved.load_saved(path, "body")
    saved.load_saved(_record(n=MIN_SAMPLES).save(tmp_path / "ok.npz"), "body")
