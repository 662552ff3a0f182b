"""The fresh-fit measurement topic: compare's fits as the identification computes them."""

import numpy as np
import pytest

from identification import prbs, refinement, validate
from identification.record_file import ExperimentRecord
from tasrobot import measure_fresh_fit as topic


def test_the_fits_are_compare_s_simulation_and_predictions():
    model = refinement.zoh_integrator_model(3.4, 0.023, 0.041, 0.05)
    x = prbs.prbs_codes(0.5, 300, rotation=5)
    y = np.round(validate.simulate(model, x.astype(float), initial="zero") + 40.0)
    rec = ExperimentRecord("body", x, y.astype(int), 25000, 2, 0.5)
    got = topic._fits(model, rec)
    assert len(got) == 1 + len(topic.HORIZONS) and min(got) > 99.0
    wrong = refinement.zoh_integrator_model(2.0, 0.023, 0.041, 0.05)
    worse = topic._fits(wrong, rec)
    assert worse[0] < got[0] and worse[-1] < worse[1]  # a wrong gain shows more at 20 steps
    assert got[3] == pytest.approx(
        validate.fit_percent(y, validate.predict(model, x.astype(float), y, 10))
    )
