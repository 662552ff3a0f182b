"""Model files (§4.7's reported model, eq. 5.1-1's class): JSON and .mat round trips,
the record's hash, refusals of files that are not model files."""

import json

import control
import numpy as np
import pytest
import scipy.io

from identification import model_file
from identification.workflow import analyse_record
from tasrobot.cli import main


@pytest.fixture(scope="module")
def result(linear_record):
    return analyse_record(linear_record(600), step_test=False)


@pytest.fixture(scope="module")
def saved(result):
    return model_file.from_result(result, record_path="REC.npz")


def _tf_arrays(g):
    return np.asarray(g.num[0][0], dtype=float), np.asarray(g.den[0][0], dtype=float)


def test_json_round_trip_gives_the_same_numbers_and_control_objects(tmp_path, result, saved):
    path = model_file.save(saved, tmp_path / "m.json")
    back = model_file.load(path)
    assert back == saved
    num, den = _tf_arrays(back.transfer_function())
    ref_num, ref_den = _tf_arrays(result.continuous)
    assert num == pytest.approx(ref_num, rel=1e-15) and den == pytest.approx(ref_den, rel=1e-15)
    gd = back.transfer_function(discrete=True)
    assert gd.dt == pytest.approx(result.dt) and isinstance(gd, control.TransferFunction)
    ss = back.state_space()
    assert isinstance(ss, control.StateSpace)
    w = np.array([0.3, 3.0, 30.0])
    assert ss(1j * w) == pytest.approx(result.continuous(1j * w), rel=1e-9)
    assert back.state_space(discrete=True).dt == pytest.approx(result.dt)
    arx_model = back.arx()
    assert arx_model.b == pytest.approx(result.discrete.b, rel=1e-12)
    assert arx_model.a == pytest.approx(result.discrete.a, rel=1e-12)
    assert arx_model.nk == result.discrete.nk


def test_the_file_keeps_covariance_and_provenance(saved, result):
    cov = np.asarray(saved.covariance_k_lnT3_lnT4)
    assert cov.shape == (3, 3) and np.allclose(cov, cov.T)
    k_std = result.assessment.uncertainty.k.std
    assert np.sqrt(cov[0, 0]) == pytest.approx(k_std, rel=1e-12)
    assert saved.record_sha256 == model_file.record_sha256(result.record)
    assert saved.record_path == "REC.npz" and saved.settings == result.settings.to_dict()
    assert saved.format == model_file.FORMAT and saved.project_version


def test_record_hash_changes_with_one_code(linear_record):
    a = linear_record(200)
    b = linear_record(200)
    assert model_file.record_sha256(a) == model_file.record_sha256(b)
    b.output_codes[17] += 1
    assert model_file.record_sha256(a) != model_file.record_sha256(b)


def test_mat_reads_back_into_the_same_matrices(tmp_path, saved):
    path = model_file.save(saved, tmp_path / "m.mat")
    mat = scipy.io.loadmat(path)
    for key, form in (("", saved.continuous), ("d", saved.discrete)):
        for name in ("A", "B", "C", "D"):
            assert mat[name + key] == pytest.approx(np.asarray(getattr(form, name)), rel=0)
    assert mat["num"].ravel() == pytest.approx(saved.continuous.num, rel=0)
    assert mat["dend"].ravel() == pytest.approx(saved.discrete.den, rel=0)
    assert mat["Ts"].item() == saved.dt_s
    assert mat["covariance"] == pytest.approx(np.asarray(saved.covariance_k_lnT3_lnT4), rel=0)


@pytest.mark.parametrize(
    "text, field",
    [
        ("{not json", "not JSON"),
        ('{"format": "other"}', "format"),
        (None, "'discrete'"),
        ("NaN", "'continuous.den'"),
    ],
)
def test_load_refuses_what_is_not_a_model_file_naming_file_and_field(tmp_path, saved, text, field):
    d = saved.to_dict()
    if text is None:
        del d["discrete"]
        text = json.dumps(d)
    elif text == "NaN":
        d["continuous"]["den"][1] = float("nan")
        text = json.dumps(d)
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(ValueError, match=field) as err:
        model_file.load(path)
    assert str(path) in str(err.value)


def test_identify_saves_the_model_from_a_record(tmp_path, linear_record, capsys):
    rec = linear_record(600)
    rec_path = rec.save(tmp_path / "rec.npz")
    argv = ["identify", "--joint", "body", "--from", str(rec_path), "--method", "thesis"]
    out_json, out_mat = tmp_path / "m.json", tmp_path / "m.mat"
    assert main([*argv, "--save", str(out_json), "--mat", str(out_mat), "--json"]) == 0
    reported = json.loads(capsys.readouterr().out)
    model = model_file.load(out_json)
    assert model.continuous.num == pytest.approx(reported["continuous"]["num"], rel=1e-12)
    assert model.record_path == str(rec_path)
    assert scipy.io.loadmat(out_mat)["Ts"] == pytest.approx(model.dt_s)
    assert main([*argv, "--save", str(out_json)]) == 2  # exists: needs --overwrite
    assert "exists" in capsys.readouterr().err
    assert main([*argv, "--save", str(out_json), "--mat", str(out_json), "--overwrite"]) == 2
    assert "same file" in capsys.readouterr().err
