"""The host's lag law against the analog board's servo channel, sample by sample."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.digital.lag_law import LagLaw
from twin.analog_board import DEFAULT_GAINS, DEFAULT_LAG_S, DEFAULT_SATURATION_V, ServoChannel


@pytest.mark.parametrize("i", [0, 1])
def test_lag_law_is_the_boards_channel_at_the_same_rate(i):
    h = 0.004
    ch = ServoChannel(DEFAULT_GAINS[i], *DEFAULT_SATURATION_V[i], *DEFAULT_LAG_S[i])
    ch.configure_rate(h)
    joint = ("body", "shoulder", "elbow")[i]
    law = LagLaw((joint,), h)
    law.reset(np.zeros(3), np.zeros(3))
    rng = np.random.default_rng(1)
    for _ in range(200):
        r, y = rng.uniform(-0.2, 0.2, 2)
        refs, pots = np.zeros(3), np.zeros(3)
        refs[i], pots[i] = r, y
        assert law.update(refs, pots)[i] == pytest.approx(ch.update(r, y, 0.0), abs=1e-12)
