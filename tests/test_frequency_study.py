"""The three frequency responses of a joint: on a linear stand-in of the twin (every
experiment simulated from the joint's exact linear model), and on the twin (slow)."""

import dataclasses

import numpy as np
import pytest

from identification import experiment, frequency_study, prbs, refinement, validate
from identification.record_file import ExperimentRecord

DT = 0.05
#: The classes ``tasrobot structures`` fits.
SIX = ("arx", "armax", "oe", "bj", "n4sid", "thesis")


def _linear_experiment(truth, params):
    def run(_twin, settings, *, excitation=None, **_kw):
        x = (
            prbs.prbs_codes(settings.level_v, settings.samples, settings.rotation)
            if excitation is None
            else np.asarray(excitation)
        )
        y = np.round(validate.simulate(truth, x.astype(float), initial="zero")).astype(int)
        return ExperimentRecord(
            settings.joint, x, y, 25000, 2, settings.level_v,
            requested_samples=settings.samples, twin_parameters=params,
        )  # fmt: skip

    return run


@pytest.fixture(scope="module")
def study(body_params_module):
    from identification import workflow

    lin = workflow.linearised_model(body_params_module)
    truth = refinement.zoh_integrator_model(lin.k, lin.T3, lin.T4, DT)
    patch = pytest.MonkeyPatch()
    patch.setattr(experiment, "run_experiment", _linear_experiment(truth, body_params_module))
    settings = experiment.thesis_settings
    # a quarter of SYSID2's record: four segments, and N4SID's jackknife a sixteenth as dear
    patch.setattr(
        experiment,
        "thesis_settings",
        lambda joint, **kw: dataclasses.replace(settings(joint, **kw), samples=1024),
    )
    try:
        yield frequency_study.frequency_study(lambda: None, "body", lines=(3, 16, 48))
    finally:
        patch.undo()


@pytest.fixture(scope="module")
def body_params_module():
    from conftest import BODY_PARAMS

    return dict(BODY_PARAMS)


def test_on_a_linear_joint_every_sine_lies_in_both_regions(study):
    assert len(study.sines) == 3
    assert study.held_by_spectral == 3 and study.held_by_model == 3
    d = study.to_dict()
    assert d["held_by_model"] == 3 and len(d["sines"]) == 3


def test_every_class_structures_fits_has_its_band_about_the_truth(study):
    """Every class that fits is drawn, each band about its own response. (On this short
    quantised record ARMAX's C takes a root on the unit circle and is refused; the
    twin's full record fits all six.)"""
    names = {c.name for c in study.classes}
    assert {"arx", "oe", "bj", "n4sid", "thesis"} <= names <= {*SIX}
    for c in study.classes:
        band = c.band
        assert band.frequency_hz.size == study.spectral.frequency_hz.size - 1
        amp = np.abs(band.response)
        assert np.all((band.magnitude_band[:, 0] <= amp) & (amp <= band.magnitude_band[:, 1]))
        assert 50.0 < c.validation_fit_percent <= 100.0
    thesis = next(c for c in study.classes if c.name == "thesis")
    np.testing.assert_allclose(thesis.band.response, study.model_curve.response)
    d = study.to_dict()
    assert [c["name"] for c in d["classes"]] == [c.name for c in study.classes]
    assert "band" not in d["classes"][0]


def test_command(study, tmp_path, monkeypatch, capsys):
    from tasrobot.cli import main

    png = tmp_path / "f.png"
    png.write_bytes(b"old")
    monkeypatch.setattr(frequency_study, "frequency_study", lambda *a, **k: study)
    assert main(["frequency", "--joint", "body", "--png", str(png)]) == 2  # exists
    assert "exists" in capsys.readouterr().err
    assert main(["frequency", "--joint", "body", "--png", str(png), "--overwrite"]) == 0
    out = capsys.readouterr().out
    assert "stepped sines held: 3/3" in out and f"picture: {png}" in out


def test_bad_lines_are_refused(monkeypatch, body_params_module):
    from identification import workflow

    lin = workflow.linearised_model(body_params_module)
    truth = refinement.zoh_integrator_model(lin.k, lin.T3, lin.T4, DT)
    monkeypatch.setattr(experiment, "run_experiment", _linear_experiment(truth, body_params_module))
    with pytest.raises(ValueError, match="lines must lie"):
        frequency_study.frequency_study(lambda: None, "body", lines=(3, 500))


@pytest.mark.slow
def test_on_the_twin_the_spectral_region_holds_the_stepped_sines():
    from twin.system import Twin

    result = frequency_study.frequency_study(Twin, "body")
    assert result.held_by_spectral >= len(result.sines) - 1
