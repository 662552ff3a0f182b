"""Identification on altered plants: the true linear model from the MJCF, the grey-box
within 10 %, the black-box within 10 % or warning, and the intervals' coverage.

The grey-box checks are slow: ``make test-slow`` (CI, after ``make test``) runs one PRBS
rotation on one plant of each joint (`CI_PLANTS`); the coverage study over every plant of
:data:`identification.coverage.PLANTS` and `STUDY_ROTATIONS` rotations is marked ``study``
(``make test-study``, or by hand ``python -m identification.coverage --rotations 10
--workers 2 --out cov.jsonl``). docs/decisions.md#identification-coverage-subset gives the
subset's bound and its reasoning."""

import pytest

from identification.coverage import (
    ALTERED_BODIES,
    PLANTS,
    STUDY_ROTATIONS,
    named_figures,
    summarise,
    truth_of,
)
from identification.workflow import identify_joint, thesis_reference
from twin.modelling.altered import write_altered_model
from twin.modelling.true_linear import linear_model_fd
from twin.system import Twin


@pytest.fixture(scope="module")
def plants(tmp_path_factory):
    d = tmp_path_factory.mktemp("plants")
    return [str(write_altered_model(ch, d / f"p{i}.xml")) for i, ch in enumerate(ALTERED_BODIES)]


def test_each_altered_plant_moves_T3_or_T4_by_30_percent(plants):
    """The truth from finite differences of the MJCF, checked against the motor formula."""
    from identification.workflow import linearised_model
    from twin.modelling.joint_parameters import model_joint_parameters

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


def _unreliable(warnings: list[str]) -> set[str]:
    """The black-box figures the warnings name (:func:`identification.coverage.named_figures`)."""
    return named_figures(warnings)


def _check(result, truth):
    """Each of the black-box's k, T3, T4 more than 10 % off the truth is named unreliable
    in a warning (k included: a split warning alone would not tell the user k is wrong)."""
    bb = result.form
    pairs = (("k", bb.k, truth.k), ("T3", bb.T3, truth.T3), ("T4", bb.T4, truth.T4))
    off = {name for name, v, t in pairs if not _within(v, t)}
    assert off <= _unreliable(result.warnings()), (bb, truth, result.warnings())


#: The same claim on each altered body: the one with another friction (the method was not
#: tuned on it) in the default suite, the other three in ``-m slow``.
@pytest.mark.parametrize(
    "index", [pytest.param(i, marks=pytest.mark.slow) for i in (0, 1, 2)] + [3]
)
def test_black_box_on_an_altered_plant_is_within_10_percent_or_warns(plants, index):
    """Friction on, the thesis's method alone: the black-box k is low on these plants, so
    its warnings must name k (and any time constant off by 10 %) unreliable."""
    r = identify_joint(Twin(model_path=plants[index]), "body", step_test=False)
    pose = r.record.twin_parameters["joint_angles_rad"]
    truth = linear_model_fd(plants[index], "body", joint_angles_rad=pose)
    assert not _within(r.form.k, truth.k)  # the case the warning is for
    _check(r, truth)


def test_unreliable_names_are_read_from_the_warnings():
    ws = ["black-box T3, T4 not separately identifiable (...)", "black-box k, T3+T4 unreliable: k"]
    assert _unreliable(ws) == {"k", "T3_plus_T4"} and _unreliable(ws[:1]) == set()
    bias = "black-box k, T3, T4, T3+T4, T3*T4 may carry a bias its intervals do not show: ..."
    assert _unreliable([bias]) == {"k", "T3", "T4", "T3_plus_T4", "T3_times_T4"}
    assert _unreliable(["black-box k low from the clipped PRBS drive"]) == {"k"}
    assert _unreliable(["grey-box k, T3+T4, T3*T4 intervals may not hold the plant"]) == set()


@pytest.fixture(scope="module")
def study_plants(tmp_path_factory):
    d = tmp_path_factory.mktemp("study")
    return [str(write_altered_model(ch, d / f"s{i}.xml")) for i, (_, ch) in enumerate(PLANTS)]


@pytest.mark.slow
def test_each_study_plant_moves_its_joints_truth(study_plants):
    """Every plant but the drive offset's (a constant torque, no linear change) moves its
    joint's k, T3+T4 or T3·T4 by 5 % or more; the sum and product from the poles equal
    T3 + T4 and T3·T4 when the poles are real."""
    base = {j: truth_of(None, j, None) for j in ("body", "shoulder", "elbow")}
    for i, (name, ch) in enumerate(PLANTS):
        t = truth_of(study_plants[i], ch.joint, None)
        if t["T3"] is not None:
            assert t["T3_plus_T4"] == pytest.approx(t["T3"] + t["T4"], rel=1e-9)
            assert t["T3_times_T4"] == pytest.approx(t["T3"] * t["T4"], rel=1e-9)
        moved = max(abs(t[k] / base[ch.joint][k] - 1) for k in ("k", "T3_plus_T4", "T3_times_T4"))
        assert (moved >= 0.05) == (i != DRIVE_OFFSET_PLANT), (name, moved)


#: The plants of the CI subset, one per joint (indices of PLANTS): the body's other
#: friction, the shoulder's payload, the elbow's motor constant; and the drive offset.
CI_PLANTS = (1, 4, 5)
DRIVE_OFFSET_PLANT = 6
#: The subset's interval bound: at most one miss in its 9 (plant, figure) cases
#: (docs/decisions.md#identification-coverage-subset).
CI_MISSES_ALLOWED = 1


def _subset_run(study_plants, index):
    from identification.coverage import coverage_run

    return coverage_run(study_plants[index], index, 1, True, PLANTS[index][1].joint)


def _check_run(run):
    """Grey-box k, T3+T4, T3·T4 within 10 % of the truth; every black-box figure more than
    10 % off named by a warning."""
    assert run.error is None, run.error
    errors = run.greybox_error
    assert all(abs(e) <= 0.10 for e in errors.values()), (PLANTS[run.plant][0], errors)
    assert run.blackbox_off_unwarned == [], (run.blackbox_off, run.warnings)


@pytest.mark.slow
@pytest.mark.parametrize("index", CI_PLANTS)
def test_grey_box_on_one_plant_of_each_joint_is_within_10_percent_and_covers(study_plants, index):
    run = _subset_run(study_plants, index)
    _check_run(run)
    misses = sum(not held for held in (run.greybox_holds or {"-": False}).values())
    assert misses <= CI_MISSES_ALLOWED, (run.plant, run.greybox_holds)


@pytest.mark.slow
def test_grey_box_on_the_drive_offset_plant(study_plants):
    _check_run(_subset_run(study_plants, DRIVE_OFFSET_PLANT))


def _run(plant, holds, flagged, width=0.01):
    keys = ("k", "T3_plus_T4", "T3_times_T4")
    return {
        "plant": plant,
        "blackbox_holds": dict.fromkeys(keys, False),
        "blackbox_halfwidth": dict.fromkeys(keys, 0.001),
        "greybox_holds": None if holds is None else dict.fromkeys(keys, holds),
        "greybox_halfwidth": None if holds is None else dict.fromkeys(keys, width),
        "greybox_noise_only_holds": dict.fromkeys(keys, False),
        "greybox_noise_only_halfwidth": dict.fromkeys(keys, width / 3),
        "greybox_flagged": flagged,
    }


def test_summary_counts_all_runs_and_the_unflagged_ones_per_plant():
    from identification.coverage import summary_table

    runs = [_run(0, True, False, 0.01), _run(0, False, True, 0.03), _run(1, True, False, 0.02)]
    s = summarise(runs)
    assert s["greybox"]["runs"] == 3 and s["greybox"]["k"] == pytest.approx(2 / 3)
    assert s["greybox_unflagged"]["runs"] == 2 and s["greybox_unflagged"]["k"] == 1.0
    assert s["greybox"]["k_median_halfwidth"] == pytest.approx(0.02)
    assert s["per_plant"][0]["greybox"]["T3_times_T4"] == 0.5
    assert s["per_plant"][1]["greybox_unflagged"]["runs"] == 1
    assert s["blackbox"]["k"] == 0.0 and s["greybox_noise_only"]["k"] == 0.0
    table = summary_table(s)
    assert "| all | 3 |" in table and "67 / 67 / 67 (3)" in table


def test_a_run_whose_grey_box_has_no_intervals_counts_as_a_miss():
    """A grey-box fit that lands on complex poles has no k, T3+T4, T3·T4 intervals: the run
    holds nothing (it is not dropped from the count)."""
    from identification.coverage import summary_table

    runs = [_run(0, True, False), _run(0, None, True)]
    s = summarise(runs)
    assert s["greybox"]["runs"] == 2 and s["greybox"]["no_interval"] == 1
    assert s["greybox"]["k"] == 0.5 and s["greybox"]["k_median_halfwidth"] == 0.01
    assert s["greybox_unflagged"]["k"] == 1.0
    assert "50 / 50 / 50 (2, 1 without intervals)" in summary_table(s)


def test_runs_clear_of_the_tight_spot_are_summarised_apart():
    runs = [_run(0, True, False), _run(0, False, True), _run(0, True, True)]
    runs[1]["tight_spot_share"] = 0.2  # the warned record, beyond the 1 % share
    runs[2]["tight_spot_share"] = 0.005
    s = summarise(runs)
    assert s["greybox_clear_of_tight_spot"]["runs"] == 2
    assert s["greybox_clear_of_tight_spot"]["k"] == 1.0 and s["greybox"]["k"] == pytest.approx(
        2 / 3
    )


@pytest.mark.study
def test_grey_box_intervals_cover_the_truth_in_90_percent_of_cases(study_plants, tmp_path):
    """`STUDY_ROTATIONS` PRBS rotations on every plant of the three joints, the truth at
    each record's pose: the grey-box's k, T3+T4, T3·T4 within 10 % in every run, its 95 %
    intervals holding them in ≥ 90 % of the (plant, rotation, figure) cases (a run without
    intervals a miss), and every black-box figure more than 10 % off named by a warning."""
    from identification.coverage import run_study

    out = tmp_path / "c.jsonl"
    joints = [ch.joint for _, ch in PLANTS]
    plants = list(range(len(PLANTS)))
    runs = run_study(
        study_plants, plants, STUDY_ROTATIONS, greybox=True, workers=2, out=out, joints=joints
    )
    s = summarise(runs)
    assert s["greybox"]["runs"] == STUDY_ROTATIONS * len(plants)
    cases = [s["greybox"][key] for key in ("k", "T3_plus_T4", "T3_times_T4")]
    assert sum(cases) / len(cases) >= 0.90, s["greybox"]
    assert s["blackbox_off_unwarned"] == 0, s
    for run in runs:
        assert all(abs(e) <= 0.10 for e in run["greybox_error"].values()), run


def _failing_job(args):
    if args[2] == 198:
        raise RuntimeError("a run that fails")
    return {**_run(args[1], True, False), "rotation": args[2]}


def test_a_failing_run_stops_the_study_at_once_and_says_why(tmp_path, monkeypatch):
    """A job that raises ends the study with its error, instead of the pool running every
    other job first while nothing is recorded."""
    import identification.coverage as cov

    monkeypatch.setattr(cov, "_job", _failing_job)
    with pytest.raises(RuntimeError, match="a run that fails"):
        cov.run_study(["p"], [0], 40, greybox=True, workers=1, out=tmp_path / "c.jsonl")
    done = (tmp_path / "c.jsonl").read_text().splitlines()
    assert len(done) == 1  # rotation 1 recorded, 198 failed, the other 38 cancelled


def _fake_job(args):
    return {**_run(args[1], True, False), "rotation": args[2]}


def test_a_study_resumes_where_its_output_stopped(tmp_path, monkeypatch):
    import json

    import identification.coverage as cov

    out = tmp_path / "c.jsonl"
    out.write_text(json.dumps({**_run(0, True, False), "rotation": 1}) + "\n")
    monkeypatch.setattr(cov, "_job", _fake_job)
    runs = cov.run_study(["p"], [0], 3, greybox=True, workers=1, out=out)
    assert sorted(r["rotation"] for r in runs) == [1, 198, 395]
    assert len(out.read_text().splitlines()) == 3


def test_a_run_the_workflow_refuses_is_a_miss_for_both_methods():
    from dataclasses import asdict

    from identification.coverage import _failed_run

    bad = asdict(_failed_run(0, 1774, True, "no structured output-error fit has a real pre-image"))
    s = summarise([_run(0, True, False), bad])
    assert s["blackbox"]["runs"] == 2 and s["greybox"]["runs"] == 2
    assert s["greybox"]["k"] == 0.5 and s["greybox"]["no_interval"] == 1
    assert s["greybox_unflagged"]["runs"] == 1


@pytest.mark.parametrize(
    ("text", "args", "message"),
    [
        (None, [], "No such file"),
        ("not json\n", [], "study.jsonl:1: not a coverage run"),
        ('{"plant": 0}\n', [], "no plant and rotation"),
        ("", ["--plant-index", "7"], "--plant-index must be 0..6"),
        ("", ["--rotations", "0"], "at least 1"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, text, args, message):
    from identification.coverage import main

    out = tmp_path / "study.jsonl"
    if text is not None:
        out.write_text(text)
    assert main(["--summarise", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
