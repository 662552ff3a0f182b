"""Tests of tasrobot.fidelity.ch4: the conversion, Fig. 4.7-1's ratio, Fig. 4.7-2's drift."""

from __future__ import annotations

import numpy as np
import pytest

import thesis
from identification.arx import ArxModel
from tasrobot.fidelity import ch4


@pytest.mark.parametrize("joint", thesis.DC_JOINTS)
def test_conversion_gives_eqs_4_7_5s_poles(joint) -> None:
    f = ch4.conversion(joint)
    plant = thesis.PLANTS[joint]
    assert sorted((f.T3, f.T4)) == pytest.approx(sorted((plant.t3_s, plant.t4_s)), rel=2e-3)


def test_variation_ratio_tells_which_side_varies_more() -> None:
    rng = np.random.default_rng(0)
    base = np.array([0.02, 0.03, 0.02, 1.4, -0.5, 0.1])
    noisy_num = base + rng.normal(0, 1, (600, 6)) * np.r_[1e-3, 1e-3, 1e-3, 1e-6, 1e-6, 1e-6]
    noisy_den = base + rng.normal(0, 1, (600, 6)) * np.r_[1e-7, 1e-7, 1e-7, 1e-3, 1e-3, 1e-3]
    assert ch4.variation_ratio(noisy_num) > 1.0
    assert ch4.variation_ratio(noisy_den) < 1.0


def test_drift_share_is_zero_for_the_true_model_and_large_for_a_biased_one() -> None:
    true = ArxModel(b=np.array([0.5]), a=np.array([1.0]), dt=0.05)  # y_k = y_{k-1} + 0.5 x_{k-1}
    x = np.sign(np.sin(np.arange(400) / 7.0))
    y = np.concatenate([[0.0], np.cumsum(0.5 * x)[:-1]])
    assert ch4.drift_share(true, x, y) == pytest.approx(0.0, abs=1e-12)
    biased = ArxModel(b=np.array([0.55]), a=np.array([1.0]), dt=0.05)
    assert ch4.drift_share(biased, x + 0.2, y) > 0.05
