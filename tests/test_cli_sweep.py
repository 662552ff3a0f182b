"""Tests of ``tasrobot sweep``: a bad spec is one line and exit 2 before any run; examples."""

import json
from pathlib import Path

import pytest

from sweep.spec import load_spec
from tasrobot.cli import main

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.mark.parametrize(
    ("text", "named"),
    [
        ('[sweep]\nexperiment = "identify"\n[axes]\nleval = [1.0]\n', "axes.leval"),
        ('[sweep]\nexperiment = "identify"\n[axes]\nlevel = [1.0, 50.0]\n', "level must be in"),
        ('[sweep]\nexperiment = "juggle"\n', "sweep.experiment"),
    ],
)
def test_bad_spec_is_a_one_line_error_before_any_run(tmp_path, capsys, text, named):
    spec = tmp_path / "bad.toml"
    spec.write_text(text)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and named in err[0] and "Traceback" not in err[0]
    assert not out.exists()


def test_missing_spec_file_is_a_clean_error(tmp_path, capsys):
    assert main(["sweep", str(tmp_path / "none.toml")]) == 2
    assert "none.toml" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["identified_spread", "body_inertia_step"])
def test_the_example_specs_are_valid(name):
    spec = load_spec(EXAMPLES / f"{name}.sweep.toml")
    assert spec.n_runs >= 20


def test_sweep_command_prints_a_summary_and_json(tmp_path, capsys, dask_scheduler):
    spec = tmp_path / "s.toml"
    spec.write_text(
        '[sweep]\nname = "c"\nexperiment = "design"\nfigures = ["phase_margin_deg"]\n'
        '[settings]\njoint = "shoulder"\n[axes]\ngain = [35.0, 70.0]\n'
    )
    assert (
        main(["sweep", str(spec), "--scheduler", dask_scheduler, "--out", str(tmp_path / "o")]) == 0
    )
    text = capsys.readouterr().out
    assert "2 runs: 2 computed" in text and "phase_margin_deg" in text
    assert (tmp_path / "o" / "phase_margin_deg.png").is_file()
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["n_reused"] == 2 and report["n_computed"] == 0
    by_gain = {s["value"]: s["mean"] for s in report["summary"]}
    assert by_gain[35.0] > by_gain[70.0]  # less gain, more phase margin (a lag-compensated type 1)
