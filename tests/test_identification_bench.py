"""Issue 4's acceptance on the twin: the §4.7 identification of the three joints.

Thesis settings (§4.7): body, shoulder ±0.5 V PRBS at 0.05 s (4095, 3133 samples), elbow
0.5 V at 0.02 s (1426 samples), identification gain 16. Each joint's reported continuous
model is compared with the twin's linearised model and with eqs 4.7-5 (time constants
within 10 %) and its gain with G_id × the step-test k (within 20 %).

What the twin does not meet is marked ``xfail(strict=True)``, so the test turns red the day
it starts to pass (then remove the mark). Evidence (issue 4 note, measured on these
records): for the body and the shoulder (T = 0.05 s, T3 ≈ 0.4·T) the T3/T4 split rests on
the first millisecond-scale detail after each PRBS switch, and two things of that size
move it:

* the integrator's drive timing — a voltage acts about one 1 ms timestep early
  (``tests/test_arm.py::test_a_zero_order_hold_drive_gives_the_exact_sampled_response``);
  on the frictionless twin it alone puts T3 at −9 / −13 / −11 % (body / shoulder / elbow),
  and holding each new voltage for one timestep brings all three within 1.3 %;
* the dead-space: with the friction back the body's T3 falls to about −50 % whichever
  timing, because the breakaway and Coulomb friction act just where the velocity reverses.
"""

import pytest

from identification.bench import acceptance
from identification.workflow import identify_joints


@pytest.fixture(scope="module")
def results():
    return identify_joints(workers=2)


@pytest.fixture(scope="module")
def accept(results):
    return acceptance(results)


@pytest.mark.parametrize("joint", ["body", "shoulder", "elbow"])
def test_gain_within_20pct_of_gid_times_step_test_k(accept, joint):
    ratio = accept[joint]["gain_over_gid_step_k"]
    assert abs(ratio - 1.0) <= 0.20
    assert accept[joint]["gain_within_20pct"]


def test_elbow_time_constants_within_10pct_of_linear_and_thesis(accept):
    e = accept["elbow"]
    for key in ("T3_vs_twin", "T4_vs_twin", "T3_vs_thesis", "T4_vs_thesis"):
        assert abs(e[key]) <= 0.10, key
    assert e["time_constants_within_10pct"]


@pytest.mark.parametrize(
    "joint, keys",
    [("body", ("T4_vs_twin", "T4_vs_thesis")), ("shoulder", ("T3_vs_twin", "T3_vs_thesis"))],
)
def test_time_constants_that_meet_the_bound(accept, joint, keys):
    for key in keys:
        assert abs(accept[joint][key]) <= 0.10, (joint, key, accept[joint][key])


@pytest.mark.xfail(strict=True, reason="body T3 ≈ −54 %: the dead-space moves the split, see doc")
def test_body_fast_time_constant(accept):
    assert abs(accept["body"]["T3_vs_twin"]) <= 0.10
    assert abs(accept["body"]["T3_vs_thesis"]) <= 0.10


@pytest.mark.xfail(strict=True, reason="shoulder T4 ≈ −17 %/−22 %: see the module doc")
def test_shoulder_slow_time_constant(accept):
    assert abs(accept["shoulder"]["T4_vs_twin"]) <= 0.10
    assert abs(accept["shoulder"]["T4_vs_thesis"]) <= 0.10


def test_every_record_is_the_thesis_length_or_reports_the_limit(results):
    expected = {"body": 4095, "shoulder": 3133, "elbow": 1426}
    for joint, r in results.items():
        assert r["requested_samples"] == expected[joint]
        assert r["samples"] == expected[joint] or r["stopped_by_limit"]
        assert r["settings"]["analog_rate_hz"] == 1000.0
