"""Identification on altered plants: the true linear model from the MJCF, the grey-box
within 10 %, the black-box within 10 % or warning, and the intervals' coverage.

The grey-box checks and the coverage study are slow and marked ``slow``: ``make test-slow``
(CI, after ``make test``) runs them, the study on the first `CI_ROTATIONS` of its PRBS
rotations on each plant (the full 20, by hand: ``python -m identification.coverage
--rotations 20 --workers 2 --out cov.jsonl``)."""

import re

import pytest

from identification.coverage import ALTERED_BODIES, summarise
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
    """The quantities the warnings call unreliable ("black-box k, T3 unreliable: ...")."""
    names: set[str] = set()
    for w in warnings:
        m = re.match(r"black-box ([\w, ]+?) unreliable", w)
        if m:
            names |= set(m.group(1).split(", "))
    return names


def _check(result, truth):
    """Each of the black-box's k, T3, T4 more than 10 % off the truth is named unreliable
    in a warning (k included: a split warning alone would not tell the user k is wrong)."""
    bb = result.form
    pairs = (("k", bb.k, truth.k), ("T3", bb.T3, truth.T3), ("T4", bb.T4, truth.T4))
    off = {name for name, v, t in pairs if not _within(v, t)}
    assert off <= _unreliable(result.warnings()), (bb, truth, result.warnings())


@pytest.mark.parametrize("index", [0, 1, 2, 3])
def test_black_box_on_an_altered_plant_is_within_10_percent_or_warns(plants, index):
    """Friction on, the thesis's method alone: the black-box k is low on these plants, so
    its warnings must name k (and any time constant off by 10 %) unreliable."""
    r = identify_joint(Twin(model_path=plants[index]), "body", step_test=False)
    pose = r.record.twin_parameters["joint_angles_rad"]
    truth = linear_model_fd(plants[index], "body", joint_angles_rad=pose)
    assert not _within(r.form.k, truth.k)  # the case the warning is for
    _check(r, truth)


def test_unreliable_names_are_read_from_the_warnings():
    ws = ["T3/T4 split not identifiable (...)", "black-box k, T4 unreliable: k -34 %, ..."]
    assert _unreliable(ws) == {"k", "T4"} and _unreliable(ws[:1]) == set()


@pytest.mark.slow
@pytest.mark.parametrize("index", [0, 1, 2, 3])
def test_grey_box_on_altered_plants_is_within_10_percent(plants, index):
    r = identify_joint(Twin(model_path=plants[index]), "body", step_test=False, method="both")
    pose = r.record.twin_parameters["joint_angles_rad"]
    truth = linear_model_fd(plants[index], "body", joint_angles_rad=pose)
    g = r.greybox
    assert _within(g.linear_k, truth.k) and _within(g.linear_T3, truth.T3)
    assert _within(g.linear_T4, truth.T4)
    _check(r, truth)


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


#: PRBS rotations per plant in the CI study: the first 10 of the full study's 20
#: (rotations 1 + 197·j, j < 10; a fixed, seeded subset), so that the 40 runs fit CI's
#: budget beside the other slow tests. The bound is the full study's, per plant: at 10
#: runs, ≥ 90 % allows one miss where 20 runs allow two.
CI_ROTATIONS = 10


@pytest.mark.study
def test_grey_box_intervals_cover_the_truth_in_90_percent_of_runs(plants, tmp_path):
    """`CI_ROTATIONS` PRBS rotations on each of the four plants, the truth at each
    record's pose: the grey-box's reported intervals hold k, T3+T4, T3·T4 in ≥ 90 % of all
    runs and of the unflagged ones, on every plant, and stay narrow (median half-width
    ≤ 2 %)."""
    from identification.coverage import run_study

    indices = list(range(len(plants)))
    out = tmp_path / "c.jsonl"
    runs = run_study(plants, indices, CI_ROTATIONS, greybox=True, workers=2, out=out)
    s = summarise(runs)
    blocks = [("all", s)] + [(f"plant {p}", b) for p, b in s["per_plant"].items()]
    for name, b in blocks:  # every plant, as well as overall
        for block in ("greybox", "greybox_unflagged"):
            cover = b[block]
            for key in ("k", "T3_plus_T4", "T3_times_T4"):
                assert cover[key] >= 0.90, (name, block, cover)
                assert cover[f"{key}_median_halfwidth"] <= 0.02, (name, block, cover)
    assert s["greybox"]["runs"] == CI_ROTATIONS * len(plants)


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
        ("", ["--plant-index", "4"], "--plant-index must be 0..3"),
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
