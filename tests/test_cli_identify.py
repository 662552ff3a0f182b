"""``tasrobot identify`` end to end: the JSON contract, --from, --model and bad input."""

import json

import pytest

from tasrobot.cli import main
from twin.modelling.altered import PlantChanges, write_altered_model

NEW_KEYS = {"uncertainty", "residuals", "validation", "greybox", "second_order", "warnings"}
OLD_KEYS = {"joint", "dt", "fit_percent", "continuous", "twin_linearised", "thesis", "gain"}


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """One short elbow run on the twin, thesis method, record saved."""
    d = tmp_path_factory.mktemp("id")
    path = d / "elbow.npz"
    out = _json(["identify", "--joint", "elbow", "--method", "thesis", "--samples", "800",
                 "--record", str(path)])  # fmt: skip
    return path, out


def _json(argv):
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main([*argv, "--json"])
    assert code == 0
    return json.loads(buf.getvalue())


def test_json_keeps_todays_keys_and_adds_exactly_the_new_ones(saved):
    _, d = saved
    assert OLD_KEYS <= set(d) and NEW_KEYS <= set(d)
    for key in ("k", "T3", "T4", "T3_plus_T4", "T3_times_T4"):
        block = d["uncertainty"][key]
        assert set(block) == {"value", "std", "ci95"}
        lo, hi = block["ci95"]
        assert lo <= block["value"] <= hi
    assert d["uncertainty"]["k"]["value"] == pytest.approx(d["continuous"]["k"])
    r = d["residuals"]
    assert isinstance(r["autocorrelation_ok"], bool) and isinstance(r["cross_correlation_ok"], bool)
    assert len(r["autocorrelation"]) == 25 and r["autocorrelation_bound"] > 0
    assert d["validation"]["rotation"] == 2048 and d["validation"]["fit_percent"] <= 100
    assert d["greybox"] is None and isinstance(d["warnings"], list)


def test_from_a_saved_record_reproduces_the_twin_run(saved):
    path, d = saved
    again = _json(["identify", "--joint", "elbow", "--from", str(path), "--method", "thesis"])
    assert again["continuous"]["k"] == pytest.approx(d["continuous"]["k"], rel=1e-9)
    assert again["validation"] is None


def test_from_a_csv_with_a_model_and_the_table(saved, tmp_path, capsys):
    from identification.record_file import ExperimentRecord

    rec = ExperimentRecord.load(saved[0])
    rows = ["time_s,input_code,output_code"]
    rows += [
        f"{t:.6f},{x},{y}"
        for t, x, y in zip(rec.times_s, rec.input_codes, rec.output_codes, strict=True)
    ]
    (tmp_path / "bench.csv").write_text("\n".join(rows) + "\n")
    code = main(["identify", "--joint", "elbow", "--from", str(tmp_path / "bench.csv"),
                 "--method", "thesis"])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0
    assert "how sure (95 % intervals)" in out and "residual tests" in out


def test_bad_input_is_exit_code_2_with_one_line(tmp_path, capsys):
    notxml = tmp_path / "m.xml"
    notxml.write_text("<mujoco><worldbody><body><joint/></body></worldbody")
    assert main(["identify", "--joint", "body", "--model", str(notxml)]) == 2
    assert "not an MJCF" in capsys.readouterr().err
    short = tmp_path / "short.csv"
    short.write_text("time_s,input_code,output_code\n" + "".join(
        f"{0.05 * i:.2f},{102 * (-1) ** i},{i}\n" for i in range(20)))  # fmt: skip
    assert main(["identify", "--joint", "body", "--from", str(short)]) == 2
    err = capsys.readouterr().err
    assert "at least" in err and "Traceback" not in err
    # a scene whose elbow motor is renamed: a joint missing from the model
    text = write_altered_model(PlantChanges(), tmp_path / "a.xml").read_text()
    assert '<general name="elbow"' in text
    (tmp_path / "noelbow.xml").write_text(
        text.replace('<general name="elbow"', '<general name="e2"')
    )
    assert main(["identify", "--joint", "elbow", "--model", str(tmp_path / "noelbow.xml")]) == 2
    assert "elbow" in capsys.readouterr().err
    assert main(["identify", "--joint", "body", "--validation-record", "x.npz"]) == 2


def test_a_record_onto_a_file_the_models_scene_includes_is_refused(tmp_path, capsys):
    import shutil

    from twin.mjcf.paths import arm_path, scene_path

    scene = tmp_path / "scene.xml"
    shutil.copyfile(scene_path(), scene)
    arm = tmp_path / arm_path().name
    shutil.copyfile(arm_path(), arm)
    before = arm.read_bytes()
    argv = ["identify", "--joint", "body", "--model", str(scene), "--overwrite"]
    assert main([*argv, "--record", str(arm)]) == 2
    err = capsys.readouterr().err
    assert f"--record file {str(arm)!r} is the file being read" in err
    assert arm.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.xml", arm.name]


def test_a_grey_box_that_fits_from_no_start_is_one_line_and_exit_2(saved, monkeypatch, capsys):
    """Both grey-box starts break down (an overflow faked in the fit): exit 2, one line
    naming both starts, no traceback."""
    from identification import greybox

    def broken(*args, **kwargs):
        raise OverflowError("math range error")

    monkeypatch.setattr(greybox, "fit_greybox", broken)
    argv = ["identify", "--joint", "elbow", "--from", str(saved[0]), "--method", "both"]
    assert main(argv) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if "[" not in line]
    assert len(err) == 1 and "grey-box fit failed" in err[0] and "model start" in err[0]


def test_json_progress_is_json_lines_on_stderr_with_the_grey_box_evaluations(saved, capsys):
    """With --json and stderr not a terminal, every progress line on stderr is a JSON
    object; the grey-box's evaluations among them with their cost and step."""
    argv = ["identify", "--joint", "elbow", "--from", str(saved[0]), "--method", "both"]
    out = _json(argv)
    assert out["greybox"]["drive_offset"]["fitted"] is True
    lines = [json.loads(line) for line in capsys.readouterr().err.splitlines()]
    evaluations = [d for d in lines if d.get("stage") == "greybox"]
    assert evaluations and all(
        {"cost", "step", "evaluation", "start"} <= set(d) for d in evaluations
    )
    assert lines[-1]["done"] == lines[-1]["total"]
    # each stage of the analysis named as it starts, in order (no validation record here)
    stages = [d["stage"] for d in lines if d.get("stage") not in (None, "greybox")]
    assert stages == ["estimation", "step test", "residual tests", "grey-box"]


def test_from_names_the_records_plant_and_warns_of_another_model(saved, tmp_path, capsys):
    """The text names the plant, pose and settings the record names; a --model that is not
    that plant is warned of, the record's own plant is not."""
    path, d = saved
    argv = ["identify", "--joint", "elbow", "--from", str(path), "--method", "thesis"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    params = d["record"]["twin_parameters"]
    plant = params["model_path"] or "the project's model"
    pose = ", ".join(f"{q:.3f}" for q in params["joint_angles_rad"])
    assert f"record: plant {plant} at pose {pose} rad" in out
    assert "PRBS level 0.5 V, rotation 0" in out and "is not the plant" not in out
    other = write_altered_model(PlantChanges(joint="elbow", gear=1.3), tmp_path / "g.xml")
    assert main([*argv, "--model", str(other)]) == 0
    out = capsys.readouterr().out
    assert f"warning: --model {other} is not the plant the record names" in out
    assert "the black-box's linear column is the record's plant" in out
