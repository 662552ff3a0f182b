"""The self-tuning regulator: the RST design solves the Diophantine equation; safeguards."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.compensation.plants import thesis_joint
from controllers.digital.self_tuning import SelfTuningLaw, arx_prior, design_polynomials, rst_design


def test_rst_design_solves_the_diophantine_equation():
    theta = arx_prior(thesis_joint("elbow").plant(), 0.02)
    am, ao = design_polynomials(0.02, 10.0, 0.9)
    r, s, t0, cond = rst_design(theta, am, ao)
    a = np.r_[1.0, -theta[3:]]
    b = theta[:3]
    lhs = np.polyadd(np.polymul(a, r), np.polymul(b, s))
    assert np.allclose(lhs, np.polymul(am, ao), atol=1e-10)
    assert t0 * np.sum(b) == pytest.approx(np.sum(am))
    assert cond < 1e8


def test_an_implausible_model_keeps_the_last_controller():
    prior = arx_prior(thesis_joint("body").plant(), 0.02)
    law = SelfTuningLaw("body", 0.02, prior, wn_rad_s=8.0)
    before = law.rst
    wrong = prior.copy()
    wrong[:3] *= -1.0  # the gain's sign reversed
    assert law._controller(wrong) is False
    assert law.rst is before
    assert law._controller(prior * np.r_[1.5, 1.5, 1.5, 1, 1, 1]) is True


def test_the_dead_zone_skips_updates_at_rest():
    prior = arx_prior(thesis_joint("body").plant(), 0.02)
    law = SelfTuningLaw("body", 0.02, prior, wn_rad_s=8.0)
    law.reset(np.zeros(3), np.zeros(3))
    for _ in range(20):
        law.update(np.zeros(3), np.zeros(3))
    assert law.updates == 0 and law.skipped["dead_zone"] == 20
    with pytest.raises(ValueError, match="window"):
        SelfTuningLaw("body", 0.02, prior, wn_rad_s=8.0, window=1.5)
