"""Identification on altered plants: the true linear model from the MJCF, the grey-box
within 10 %, the black-box within 10 % or warning, and the intervals' coverage.

The grey-box checks and the coverage study (≥ 20 PRBS rotations × 3 plants) are slow and
marked ``slow`` (``.venv/bin/python -m pytest -m slow tests/test_coverage.py``)."""

import pytest

from identification.coverage import ALTERED_BODIES, coverage_run, summarise
from identification.workflow import identify_joint, thesis_reference
from twin.plant import linear_model_fd, write_altered_model
from twin.system import Twin


@pytest.fixture(scope="module")
def plants(tmp_path_factory):
    d = tmp_path_factory.mktemp("plants")
    return [str(write_altered_model(ch, d / f"p{i}.xml")) for i, ch in enumerate(ALTERED_BODIES)]


def test_each_altered_plant_moves_T3_or_T4_by_30_percent(plants):
    """The truth from finite differences of the MJCF, checked against the motor formula."""
    from identification.workflow import linearised_model
    from twin.plant import model_joint_parameters

    th = thesis_reference("body")
    for path in plants:
        lp = linear_model_fd(path, "body")
        formula = linearised_model(model_joint_parameters(path, "body").to_dict())
        assert (lp.k, lp.T3, lp.T4) == pytest.approx((formula.k, formula.T3, formula.T4), rel=1e-3)
        assert lp.T3 is not None
        moved = max(abs(lp.T3 / th["T3"] - 1), abs(lp.T4 / th["T4"] - 1))
        assert moved >= 0.30, (path, lp)


def _within(a, b, tol=0.10):
    return a is not None and abs(a / b - 1) <= tol


def _check(result, truth):
    bb = result.form
    ok = all(_within(v, t) for v, t in ((bb.k, truth.k), (bb.T3, truth.T3), (bb.T4, truth.T4)))
    warned = any("split not identifiable" in w for w in result.warnings())
    assert ok or warned, (bb, truth, result.warnings())


def test_black_box_on_an_altered_plant_is_within_10_percent_or_warns(plants):
    """R × 1.5, friction on: the black-box k is ~14 % low, so it must carry the warning."""
    truth = linear_model_fd(plants[0], "body")
    r = identify_joint(Twin(model_path=plants[0]), "body", step_test=False)
    _check(r, truth)


@pytest.mark.slow
@pytest.mark.parametrize("index", [0, 1, 2])
def test_grey_box_on_altered_plants_is_within_10_percent(plants, index):
    truth = linear_model_fd(plants[index], "body")
    r = identify_joint(Twin(model_path=plants[index]), "body", step_test=False, method="both")
    g = r.greybox
    assert _within(g.linear_k, truth.k) and _within(g.linear_T3, truth.T3)
    assert _within(g.linear_T4, truth.T4)
    _check(r, truth)


@pytest.mark.slow
def test_grey_box_intervals_cover_the_truth_in_90_percent_of_runs(plants):
    from dataclasses import asdict

    runs = [
        asdict(coverage_run(path, i, 1 + 197 * j, True))
        for i, path in enumerate(plants)
        for j in range(20)
    ]
    cover = summarise(runs)["greybox"]
    assert cover["runs"] == 60
    for key in ("k", "T3_plus_T4", "T3_times_T4"):
        assert cover[key] >= 0.90, cover
