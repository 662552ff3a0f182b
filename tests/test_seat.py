"""The digital seat: the Lab Master's DACs into the identification path, SYSID2's guard."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.digital.lag_law import LagLaw
from controllers.digital.pid import PidGains, PidLaw
from controllers.digital.seat import run_law
from twin.system import Twin


def test_a_reversed_pid_runs_away_and_is_stopped_at_the_limit_never_nan():
    law = PidLaw({"elbow": PidGains(kp=-20.0, ki=0.0, kd=0.0, tf_s=0.0)}, 0.005)
    run = run_law(Twin(), law, (0.0, 0.0, 1.0), 3.0, rest_s=0.1)
    assert "elbow passed" in run.stopped
    pots = np.asarray(run.pots_v)
    assert np.all(np.isfinite(pots)) and abs(pots[-1, 2]) > 9.5
    assert run.times_s[-1] < 3.0


def test_a_stable_run_is_not_stopped_and_leaves_the_loops_closed():
    twin = Twin()
    run = run_law(twin, LagLaw(("shoulder",), 0.005), (0.0, 1.0, 0.0), 0.5, rest_s=0.1)
    assert run.stopped == ""
    assert not twin.analog.channel(1).identification
    assert len(run.times_s) == 100 and run.sample_s > 0


def test_three_seated_joints_are_refused_two_dacs():
    law = LagLaw(("body", "shoulder", "elbow"), 0.005)
    with pytest.raises(ValueError, match="two|2 DACs"):
        run_law(Twin(), law, (0.0, 0.0, 0.0), 0.1, rest_s=0.0)
