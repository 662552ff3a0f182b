"""The reported model on a second experiment: MATLAB's ``compare`` (thesis §4.7)."""

import numpy as np
import pytest

from identification import fresh_validation as fv
from identification import prbs, refinement, validate
from identification.record_file import ExperimentRecord

MODEL = refinement.zoh_integrator_model(3.4, 0.023, 0.041, 0.05)


def _record(rotation, y_of):
    x = prbs.prbs_codes(0.5, 400, rotation=rotation)
    y = y_of(x.astype(float))
    return ExperimentRecord("body", x, np.round(y).astype(int), 25000, 2, 0.5, rotation=rotation)


def test_the_model_of_the_plant_fits_a_fresh_record_and_a_wrong_one_does_not():
    rec = _record(1000, lambda x: validate.simulate(MODEL, x, initial="zero"))
    got = fv.fresh_validation(MODEL, rec, None)
    assert got.rotation == 1000 and got.greybox_fit_percent is None
    y = rec.output_codes.astype(float)
    assert got.fit_percent == pytest.approx(validate.fit_percent(y, got.simulated))
    assert got.fit_percent > 99.0
    wrong = refinement.zoh_integrator_model(2.0, 0.023, 0.041, 0.05)
    assert fv.fresh_validation(wrong, rec, None).fit_percent < 90.0
    assert got.to_dict() == {"fit_percent": got.fit_percent, "rotation": 1000}
