"""A saved model on any record: compare, resid, and what the pair is."""

import dataclasses
import json

import pytest

from identification import model_file
from identification.model_check import check_model
from identification.workflow import analyse_record
from tasrobot.cli import main


@pytest.fixture(scope="module")
def model(linear_record):
    return model_file.from_result(analyse_record(linear_record(600), step_test=False))


@pytest.fixture(scope="module")
def fresh(linear_record):
    """A record of the same plant the model has not seen: the second half of a longer
    one (validate starts from the record's own first outputs)."""
    rec = linear_record(1400)
    return dataclasses.replace(
        rec, input_codes=rec.input_codes[700:].copy(), output_codes=rec.output_codes[700:].copy()
    )


def test_the_estimation_record_is_named_and_a_fresh_one_fits(model, linear_record, fresh):
    same = check_model(model, linear_record(600))
    assert same.same_record and any("not a validation" in n for n in same.notes)
    other = check_model(model, fresh)
    assert not other.same_record and other.notes == []
    assert other.fit_percent > 99.0
    assert other.residuals.cross_correlation_ok


def test_another_plant_and_mismatches_are_named(model, fresh):
    named = dataclasses.replace(model, mjcf_path="/plants/a.xml")
    rec = dataclasses.replace(
        fresh, twin_parameters={**fresh.twin_parameters, "model_path": "/plants/b.xml"}
    )
    notes = check_model(named, rec).notes
    assert len(notes) == 1 and "another plant" in notes[0] and "/plants/b.xml" in notes[0]
    assert check_model(dataclasses.replace(named, mjcf_path="/plants/b.xml"), rec).notes == []
    with pytest.raises(ValueError, match="of the body, the record of the elbow"):
        check_model(model, dataclasses.replace(fresh, joint="elbow"))
    with pytest.raises(ValueError, match="sampled every"):
        check_model(dataclasses.replace(model, dt_s=0.02), fresh)


def test_validate_command(tmp_path, model, fresh, capsys):
    path = model_file.save(model, tmp_path / "m.json")
    rec = fresh.save(tmp_path / "fresh.npz")
    assert main(["validate", str(path), "--from", str(rec)]) == 0
    out = capsys.readouterr().out
    assert "fit (compare):" in out and "residual whiteness" in out
    assert main(["validate", str(path), "--from", str(rec), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["fit_percent"] > 99.0 and d["same_record"] is False
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    assert main(["validate", str(bad), "--from", str(rec)]) == 2
    assert "not a model file" in capsys.readouterr().err
