"""`tasrobot control step` end to end: the bad inputs the issue names (a gain that
destabilises the loop, a period the host cannot keep) refused in one line with exit 2,
and the same gain forced: the run stopped at the joint's limit and reported, no NaN."""

from __future__ import annotations

import json
import math

import pytest

from tasrobot.cli import main

#: Each builds the PID on the identified plant (an identification of the joint first).
pytestmark = pytest.mark.slow

UNSTABLE = ["control", "step", "--law", "pid", "--joint", "elbow"]
UNSTABLE += ["--kp", "-20", "--ki", "0", "--kd", "0", "--duration", "3"]


@pytest.mark.parametrize(
    ("argv", "said"),
    [
        (UNSTABLE, "destabilises the elbow's loop on its identified plant"),
        (
            ["control", "step", "--law", "computed_torque", "--period", "0.0005"],
            "the 1987 host needs for one sample of computed_torque",
        ),
    ],
)
def test_a_destabilising_gain_or_a_period_too_short_is_one_line_and_exit_2(argv, said, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tasrobot control: error: ") and said in err[0]


def test_a_forced_unstable_run_is_stopped_at_the_limit_and_reported_without_nan(capsys):
    assert main([*UNSTABLE, "--force", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    row = out["row"]
    assert row["stopped"].startswith("elbow passed ±9.5 V at t = ")
    numbers = [v for v in row.values() if isinstance(v, float)]
    assert numbers and all(math.isfinite(v) for v in numbers)
    assert row["overshoot_pct"] is None  # no figure of a run that never settled
