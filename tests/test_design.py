"""Tests for controllers.compensation.design and the `tasrobot design` command."""

import json
import math

import pytest

import thesis
from controllers.compensation.design import design
from controllers.compensation.plants import thesis_table_5_5_5


@pytest.mark.parametrize("name", ["body", "shoulder", "elbow"])
def test_design_thesis_defaults_reproduce_tables(name):
    r = design(name, run_twin=False)
    ref = thesis_table_5_5_5()[name]
    assert r.model_step.overshoot_pct == pytest.approx(ref["overshoot_pct"], abs=1.5)
    assert r.model_step.rise_time_s == pytest.approx(ref["rise_time_s"], rel=0.10)
    assert r.lag_source.startswith("thesis")
    d = r.to_dict()
    assert d["thesis"]["simulated_table_5_5_5"] == ref


def test_design_target_pm_and_given_lag():
    r = design("elbow", target_pm_deg=45.0, run_twin=False)
    assert r.exact.phase_margin_deg == pytest.approx(45.0, abs=1.0)
    g = design("elbow", lag=(r.t1_s, r.t2_s), run_twin=False)
    assert g.exact.phase_margin_deg == pytest.approx(r.exact.phase_margin_deg, abs=1e-9)
    with pytest.raises(ValueError, match="either"):
        design("elbow", lag=(1, 2), target_pm_deg=40.0, run_twin=False)


def test_design_gain_changes_margins():
    lo = design("body", gain=60.0, run_twin=False)
    hi = design("body", gain=124.0, run_twin=False)
    assert lo.exact.gain_margin_db == pytest.approx(
        hi.exact.gain_margin_db + 20 * math.log10(124 / 60), abs=1e-6
    )


@pytest.mark.parametrize(
    "kwargs", [dict(joint="wrist"), dict(joint="body", plant="guess"), dict(joint="body", gain=0)]
)
def test_bad_input(kwargs):
    with pytest.raises(ValueError):
        design(run_twin=False, **kwargs)


def _run_cli(argv, capsys):
    from tasrobot.cli import build_parser

    args = build_parser().parse_args(argv)
    rc = args.func(args)
    return rc, capsys.readouterr().out


def test_cli_json_keys(capsys):
    rc, out = _run_cli(["design", "--joint", "shoulder", "--json"], capsys)
    assert rc == 0
    d = json.loads(out)
    assert d["warnings"] == []  # the thesis's design: both margins positive
    assert d["gain"] == 70.0
    assert set(d["lag"]) >= {"T1", "T2"}
    assert set(d["margins"]) >= {
        "gain_margin_db",
        "phase_margin_deg",
        "asymptotic_gain_margin_db",
        "asymptotic_phase_margin_deg",
    }
    for key in ("model_step", "twin_step"):
        assert {"overshoot_pct", "rise_time_s"} <= set(d[key])
    assert d["margins"]["phase_margin_deg"] == pytest.approx(31.11, abs=0.05)


def test_cli_table(capsys):
    rc, out = _run_cli(
        ["design", "--joint", "body", "--target-pm", "50", "--no-twin", "--gain", "100"], capsys
    )
    assert rc == 0
    assert "designed for PM 50" in out and "phase margin" in out


def test_design_with_identified_plant():
    r = design("body", plant="identified", identification_samples=600, run_twin=False)
    assert r.joint.source.startswith("identified")
    # the twin is calibrated to the thesis: step-test k within 5 % of eq 5.2-9's
    assert r.joint.k == pytest.approx(thesis.PLANTS["body"].k, rel=0.05)
    # two stable poles (real or a complex pair) on the motor's time scale
    p, q = r.joint.quadratic()
    assert p > 0 and 0.01 < q < 0.3
    assert r.exact.phase_margin_deg > 0


def test_a_model_file_designs_as_the_in_memory_model(tmp_path, linear_record, capsys):
    import json

    from controllers.compensation.plants import joint_from_identified
    from controllers.compensation.steps_on_twin import plant_fields
    from identification import model_file
    from identification.workflow import analyse_record
    from tasrobot.cli import main

    result = analyse_record(linear_record(600), step_test=False)
    in_memory = design(
        "body", joint_data=joint_from_identified("body", **plant_fields(result)), run_twin=False
    )
    path = model_file.save(model_file.from_result(result), tmp_path / "m.json")
    from_file = design("body", plant=str(path), run_twin=False)
    for key in ("gain_margin_db", "phase_margin_deg", "gain_crossover_rad_s"):
        assert getattr(from_file.exact, key) == pytest.approx(
            getattr(in_memory.exact, key), rel=1e-12
        )
    assert from_file.plant_summary.k == pytest.approx(in_memory.plant_summary.k, rel=1e-12)
    assert main(["design", "--joint", "body", "--plant", str(path), "--no-twin", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["margins"]["phase_margin_deg"] == pytest.approx(in_memory.exact.phase_margin_deg)
    assert main(["design", "--joint", "elbow", "--plant", str(path), "--no-twin"]) == 2
    assert "model of the body, not the elbow" in capsys.readouterr().err


def test_cli_names_negative_margins_beside_the_step(capsys):
    rc, out = _run_cli(["design", "--joint", "elbow", "--gain", "3000", "--no-twin"], capsys)
    assert rc == 0
    warning = [line for line in out.splitlines() if line.startswith("warning: ")]
    assert len(warning) == 1 and "negative exact margins" in warning[0]
    d = json.loads(
        _run_cli(["design", "--joint", "elbow", "--gain", "3000", "--no-twin", "--json"], capsys)[1]
    )
    assert d["warnings"] == warning[0].removeprefix("warning: ").split("\n")
