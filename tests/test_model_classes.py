"""Model classes side by side on the linear model of a joint, and the structures command."""

import json

import numpy as np
import pytest

from identification import model_classes
from tasrobot.cli import main
from tasrobot.commands import structures as structures_command

GRID = {"na": range(2, 4), "nb": range(2, 4), "nk": range(1, 2)}


@pytest.fixture(scope="module")
def record(linear_record):
    """A record of the body's linear model, from rest."""
    return linear_record(800)


@pytest.fixture(scope="module")
def result(record):
    return model_classes.compare_classes(record, record, grid=GRID)


def test_every_class_that_fits_follows_the_record(result, capsys):
    names = [row.name for row in result.classes]
    assert names == ["arx", "armax", "oe", "bj", "n4sid", "thesis"]
    fitted = [row for row in result.classes if row.error is None]
    assert {"oe", "thesis"} <= {row.name for row in fitted}
    for row in fitted:
        assert row.validation_fit_percent > 95.0, row
    assert result.selected in result.grid

    structures_command._print(result)
    text = capsys.readouterr().out
    assert f"selected: ARX({result.selected.na},{result.selected.nb}," in text
    assert all(name in text for name in names)


def test_records_of_two_joints_are_refused(record):
    other = type(record)(**{**record.__dict__, "joint": "elbow"})
    with pytest.raises(ValueError, match="different joints"):
        model_classes.compare_classes(record, other)


def test_structures_command_from_records(tmp_path, record, result, capsys, monkeypatch):
    """The command reads both records and the grid and prints the comparison's JSON (the
    comparison is the module's ``result``: its own test is the first above)."""
    calls = []

    def compare(estimation, validation, **kw):
        calls.append((estimation, validation, kw))
        return result

    monkeypatch.setattr(model_classes, "compare_classes", compare)
    path = record.save(tmp_path / "a.npz")
    argv = ["structures", "--joint", "body", "--from", str(path), "--validation-record",
            str(path), "--na", "2", "3", "--nb", "2", "3", "--nk", "1", "1"]  # fmt: skip
    assert main([*argv, "--json"]) == 0
    ((estimation, validation, kw),) = calls
    for read in (estimation, validation):
        np.testing.assert_array_equal(read.output_codes, record.output_codes)
    assert {k: list(v) for k, v in kw["grid"].items()} == {k: list(v) for k, v in GRID.items()}
    assert kw["criterion"] == "mdl"
    out = json.loads(capsys.readouterr().out)
    assert out["criterion"] == "mdl" and len(out["classes"]) == 6
    assert {"na", "nb", "nk", "mdl", "aic", "fpe"} <= set(out["selected"])
    assert main([*argv, "--criterion", "bic"]) == 2
    assert "--criterion" in capsys.readouterr().err
    assert main(["structures", "--joint", "body", "--from", str(path)]) == 2
    assert "--validation-record" in capsys.readouterr().err
    assert np.isfinite(out["classes"][2]["validation_fit_percent"])
    assert main([*argv, "--offset"]) == 2
    assert "--offset needs --grid oe" in capsys.readouterr().err
    assert main([*argv, "--grid", "oe", "--offset", "--json"]) == 0
    capsys.readouterr()
    assert calls[-1][2]["grid_class"] == "oe" and calls[-1][2]["offset"] is True
    assert calls[0][2]["grid_class"] == "arx" and calls[0][2]["offset"] is False
